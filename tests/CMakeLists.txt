# One GoogleTest executable per *_test.cc, named after the file, linked with the modules of its
# folder. Benchmarks (Google Benchmark, Release builds) live in bench/.
include(GoogleTest)

function(vp_add_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  foreach(source ${sources})
    get_filename_component(name ${source} NAME_WE)
    vp_add_test(${name} SOURCES ${source} LIBS ${ARGN})
  endforeach()
endfunction()

vp_add_test_folder(geometry vp::geometry vp::geometry_exact)
vp_add_test_folder(core vp::core vp::planners)
vp_add_test_folder(planners vp::core vp::planners)
if(TARGET vp::safety)
  vp_add_test_folder(safety vp::core vp::planners vp::safety)
endif()
if(TARGET vp::learning)
  vp_add_test_folder(learning vp::core vp::planners vp::learning)
endif()

if(VP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The binary against hostile inputs, one group per class of failure (tests/cli/hostile_inputs.sh).
if(TARGET vertiport)
  add_test(NAME cli_hostile_inputs
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/hostile_inputs.sh $<TARGET_FILE:vertiport>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()
