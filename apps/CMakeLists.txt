# The one `vertiport` binary with its subcommands.
add_executable(vertiport
  main.cc
  geometry_distances_command.cc
  validate_geometry_command.cc
  export_octomap_command.cc
  run_command.cc
  controller_factory.cc)
target_include_directories(vertiport PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vertiport PRIVATE vp::geometry vp::geometry_exact vp::core vp::planners CLI11::CLI11)
install(TARGETS vertiport RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION share/vertiport/data)
