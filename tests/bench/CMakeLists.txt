# Google Benchmark targets: build Release and run them by hand (README, "Performance").
# Every benchmark links every module that this build has.
find_package(benchmark REQUIRED)
set(vp_bench_libs vp::geometry vp::geometry_exact vp::core vp::planners)
foreach(lib vp::safety vp::learning)
  if(TARGET ${lib})
    list(APPEND vp_bench_libs ${lib})
  endif()
endforeach()
if(TARGET vp::learning)
  list(APPEND vp_bench_libs ${TORCH_LIBRARIES})  # learning_bench drives the networks directly
endif()
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(source ${bench_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${vp_bench_libs} benchmark::benchmark)
endforeach()
