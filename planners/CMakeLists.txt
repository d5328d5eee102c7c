# vp::planners: classical controllers (reactive baselines, OMPL kinodynamic planners).
# OMPL (and the Boost libraries it needs at link time) stay PRIVATE: its headers are included
# only by planners/*.cc, so nothing that includes a planners/ header compiles against OMPL.
add_library(vp_planners
  reactive.cc
  orca.cc
  controller_factory.cc
  replay_controller.cc
  ompl_config.cc
  ompl_world.cc
  ompl_planner.cc
  ompl_controller.cc
  ompl_benchmark.cc)
add_library(vp::planners ALIAS vp_planners)
target_include_directories(vp_planners PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_include_directories(vp_planners SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(vp_planners
  PUBLIC vp::core
  PRIVATE ${OMPL_LIBRARIES} Boost::filesystem Boost::serialization Boost::system)
