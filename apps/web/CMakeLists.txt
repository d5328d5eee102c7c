# The browser viewer of `vertiport view`: the npm dependencies of package-lock.json are installed
# into this build folder (`npm ci`) and esbuild bundles src/ into viewer.js beside the binary
# (build/apps/web/viewer.js), where `vertiport view` looks for it. Optional: without node and
# npm the C++ part builds and tests as before, `view` exits 2 saying the bundle is missing, and
# the browser tests report SKIPPED.
option(VP_BUILD_VIEWER "Bundle the HTML viewer (needs node and npm)" ON)
find_program(VP_NODE node)
find_program(VP_NPM npm)
set(VP_VIEWER_JS ${CMAKE_CURRENT_BINARY_DIR}/viewer.js CACHE INTERNAL "viewer bundle")
set(VP_WEB_NODE_MODULES ${CMAKE_CURRENT_BINARY_DIR}/node_modules CACHE INTERNAL "viewer npm packages")
if(NOT (VP_BUILD_VIEWER AND VP_NODE AND VP_NPM))
  message(STATUS "viewer: not bundled (VP_BUILD_VIEWER=${VP_BUILD_VIEWER}, node=${VP_NODE}, npm=${VP_NPM})")
  return()
endif()

set(stamp ${CMAKE_CURRENT_BINARY_DIR}/node_modules/.vp-installed)
add_custom_command(
  OUTPUT ${stamp}
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/package.json
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${CMAKE_CURRENT_BINARY_DIR}
  COMMAND ${VP_NPM} ci --no-audit --no-fund --progress=false --loglevel=error
  COMMAND ${CMAKE_COMMAND} -E touch ${stamp}
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  COMMENT "viewer: npm ci (three, chart.js, esbuild, puppeteer-core)")
file(GLOB web_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.js)
add_custom_command(
  OUTPUT ${VP_VIEWER_JS}
  COMMAND ${VP_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${CMAKE_CURRENT_BINARY_DIR}
  DEPENDS ${stamp} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${web_sources}
  COMMENT "viewer: esbuild bundle viewer.js")
add_custom_target(vp_viewer ALL DEPENDS ${VP_VIEWER_JS})
install(FILES ${VP_VIEWER_JS} DESTINATION share/vertiport/web)
