# vp::bench: suites, the sweep runner, paired statistics, and the MPI split of `vertiport bench`.
# mpi.h is included by ranks_mpi.cc only; without MPI, ranks_serial.cc runs one process.
set(MPI_CXX_SKIP_MPICXX ON)  # the C API only: no deprecated C++ bindings
find_package(MPI COMPONENTS CXX)
if(MPI_CXX_FOUND)
  set(vp_bench_ranks ranks_mpi.cc)
else()
  message(STATUS "vertiport bench: no MPI found, one process only (apt install libopenmpi-dev)")
  set(vp_bench_ranks ranks_serial.cc)
endif()
add_library(vp_bench suite.cc scenario_axes.cc paired_stats.cc bench.cc ranks_common.cc ${vp_bench_ranks})
add_library(vp::bench ALIAS vp_bench)
target_include_directories(vp_bench PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_bench PUBLIC vp::core vp::base nlohmann_json::nlohmann_json)
if(MPI_CXX_FOUND)
  target_link_libraries(vp_bench PRIVATE MPI::MPI_CXX)
endif()
set(VP_BENCH_MPI ${MPI_CXX_FOUND} PARENT_SCOPE)
set(VP_MPIEXEC ${MPIEXEC_EXECUTABLE} PARENT_SCOPE)
