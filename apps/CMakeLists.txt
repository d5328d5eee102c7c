# The one `vertiport` binary; every *_command.cc registers one subcommand.
add_subdirectory(ranks)
add_subdirectory(bench)
if(TARGET vp::learning)
  add_subdirectory(federated)
endif()
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_command.cc)
add_executable(vertiport main.cc controller_factory.cc version.cc ${command_sources})
target_include_directories(vertiport PRIVATE ${PROJECT_SOURCE_DIR})
# `vertiport --version`: the commit is read at every build into a generated header that only
# version.cc includes, rewritten only when it changes (cmake/VpGitVersion.cmake).
set(vp_version_header ${CMAKE_CURRENT_BINARY_DIR}/generated/vp_git_version.h)
add_custom_target(vertiport_git_version
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION}
          -DOUTPUT=${vp_version_header} -P ${PROJECT_SOURCE_DIR}/cmake/VpGitVersion.cmake
  BYPRODUCTS ${vp_version_header}
  COMMENT "git commit of the build"
  VERBATIM)
add_dependencies(vertiport vertiport_git_version)
set_source_files_properties(version.cc PROPERTIES INCLUDE_DIRECTORIES ${CMAKE_CURRENT_BINARY_DIR}/generated)
# Open MPI first on the link line: Debian's sequential MUMPS (under Ipopt) exports stub
# MPI_Init and MPI_Comm_rank, and whichever of the binary's own dependencies comes first
# provides them (the sanitized build links libdmumps_seq directly, and its stubs then won).
# A link option, since CMake's ordering puts a library after everything that depends on it.
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI COMPONENTS CXX QUIET)
if(MPI_CXX_FOUND AND MPI_mpi_LIBRARY)
  target_link_options(vertiport BEFORE PRIVATE "${MPI_mpi_LIBRARY}")
endif()
target_link_libraries(vertiport PRIVATE vp::geometry vp::geometry_exact vp::core vp::planners vp::controllers vp::bench CLI11::CLI11)
if(TARGET vp::safety)
  target_link_libraries(vertiport PRIVATE vp::safety)
endif()
if(TARGET vp::learning)
  target_link_libraries(vertiport PRIVATE vp::learning vp::federated)
  target_compile_definitions(vertiport PRIVATE VP_WITH_LEARNING=1)
endif()
install(TARGETS vertiport RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION share/vertiport/data)

# The HTML viewer's script bundle (npm + esbuild), only when node and npm are found.
add_subdirectory(web)
