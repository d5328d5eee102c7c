# vp::ranks: the processes of one run under `mpirun` (Open MPI from Debian), or one process.
# mpi.h is included by ranks_mpi.cc only; without MPI, ranks_serial.cc runs one process.
set(MPI_CXX_SKIP_MPICXX ON)  # the C API only: no deprecated C++ bindings
find_package(MPI COMPONENTS CXX)
if(MPI_CXX_FOUND)
  set(vp_ranks_impl ranks_mpi.cc)
else()
  message(STATUS "vertiport bench / train --federated: no MPI found, one process only (apt install libopenmpi-dev)")
  set(vp_ranks_impl ranks_serial.cc)
endif()
add_library(vp_ranks ranks_common.cc ${vp_ranks_impl})
add_library(vp::ranks ALIAS vp_ranks)
target_include_directories(vp_ranks PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
if(MPI_CXX_FOUND)
  target_link_libraries(vp_ranks PRIVATE MPI::MPI_CXX)
endif()
