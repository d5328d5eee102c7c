# vp::core: the scenario model, the 10 Hz simulator, observations, the controller interface,
# the edge link, batched environments, the episode runner, metrics, trajectory recording and the run
# output directory (summary.json, episodes.csv, trajectories/).
add_library(vp_core
  scenario.cc
  simulator.cc
  link.cc
  world_view.cc
  observation.cc
  vector_env.cc
  runner.cc
  controller_registry.cc
  metrics.cc
  trajectory_recorder.cc
  run_directory.cc
  demonstrations.cc)
add_library(vp::core ALIAS vp_core)
target_include_directories(vp_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_core PUBLIC vp::geometry vp::base nlohmann_json::nlohmann_json)
