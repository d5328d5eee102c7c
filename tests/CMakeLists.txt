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
  vp_add_test_folder(planners/safety vp::core vp::planners vp::safety)
endif()
if(TARGET vp::learning)
  # Learning tests exercise the networks directly, so they link LibTorch themselves.
  vp_add_test_folder(learning vp::core vp::planners vp::learning ${TORCH_LIBRARIES})
endif()

if(VP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
