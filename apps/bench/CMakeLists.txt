# vp::bench: suites, the sweep runner and paired statistics of `vertiport bench` (its ranks:
# apps/ranks).
add_library(vp_bench suite.cc scenario_axes.cc paired_stats.cc aggregate_stats.cc bench.cc)
add_library(vp::bench ALIAS vp_bench)
target_include_directories(vp_bench PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_bench PUBLIC vp::core vp::base vp::ranks nlohmann_json::nlohmann_json)
