# vp::controllers: the one registry of every controller family of the build (classical ones from
# planners/, learned ones from learning/ when it is built), used by the `vertiport` binary and
# the Python module alike. VP_WITH_LEARNING is defined for this library's one source only.
add_library(vp_controllers controllers.cc)
add_library(vp::controllers ALIAS vp_controllers)
target_include_directories(vp_controllers PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_controllers PUBLIC vp::core PRIVATE vp::planners)
if(TARGET vp::learning)
  target_link_libraries(vp_controllers PRIVATE vp::learning)
  target_compile_definitions(vp_controllers PRIVATE VP_WITH_LEARNING=1)
endif()
