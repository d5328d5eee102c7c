# The one `vertiport` binary; every *_command.cc registers one subcommand.
add_subdirectory(bench)
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_command.cc)
add_executable(vertiport main.cc controller_factory.cc ${command_sources})
target_include_directories(vertiport PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vertiport PRIVATE vp::geometry vp::geometry_exact vp::core vp::planners vp::bench CLI11::CLI11)
if(TARGET vp::safety)
  target_link_libraries(vertiport PRIVATE vp::safety)
endif()
if(TARGET vp::learning)
  target_link_libraries(vertiport PRIVATE vp::learning)
  target_compile_definitions(vertiport PRIVATE VP_WITH_LEARNING=1)
endif()
install(TARGETS vertiport RUNTIME DESTINATION bin)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION share/vertiport/data)

# The HTML viewer's script bundle (npm + esbuild), only when node and npm are found.
add_subdirectory(web)
