# vp::planners: classical controllers (reactive baselines, OMPL kinodynamic planners).
add_library(vp_planners reactive.cc controller_factory.cc)
add_library(vp::planners ALIAS vp_planners)
target_include_directories(vp_planners PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_planners PUBLIC vp::core)
