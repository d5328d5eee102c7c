# The `vertiport` Python module (pybind11 + numpy), built into ${CMAKE_BINARY_DIR}/python so that
# `PYTHONPATH=build/python /usr/bin/python3 -c 'import vertiport'` works after scripts/build.sh.
# pybind11 headers are included by module.cc only. Optional: without pybind11 (or without
# Debian's interpreter) the rest of the project builds and the Python tests are skipped.

# The PATH's python3 may be a pyenv shim without Debian's packages: prefer /usr/bin/python3.
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Interpreter of the vertiport module")
endif()
find_package(Python 3.8 COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
set(VP_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "python: pybind11 or the Python development files not found "
                 "(apt-get install pybind11-dev python3-dev): the vertiport module is not built")
  return()
endif()
message(STATUS "python: building the vertiport module for ${Python_EXECUTABLE} into ${VP_PYTHON_DIR}")

# The module is a shared object: the static libraries it links must be position independent.
set_property(TARGET vp_base vp_geometry vp_core vp_planners vp_controllers PROPERTY POSITION_INDEPENDENT_CODE ON)
set(module_libs vp::core vp::controllers)
if(TARGET vp::safety)
  set_property(TARGET vp_safety PROPERTY POSITION_INDEPENDENT_CODE ON)
  list(APPEND module_libs vp::safety)
endif()

# NO_EXTRAS: no LTO; its serial link took ~70 s here and the benchmark was not slower without it.
pybind11_add_module(vertiport_python MODULE NO_EXTRAS module.cc env_core.cc)
target_include_directories(vertiport_python PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(vertiport_python PRIVATE ${module_libs} nlohmann_json::nlohmann_json)
target_compile_definitions(vertiport_python PRIVATE VP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET vp::learning)  # linked through vp::controllers (its learned controllers)
  set_property(TARGET vp_learning PROPERTY POSITION_INDEPENDENT_CODE ON)
endif()
set_target_properties(vertiport_python PROPERTIES
  OUTPUT_NAME _vertiport
  LIBRARY_OUTPUT_DIRECTORY ${VP_PYTHON_DIR}/vertiport)

# The pure-Python part of the package, copied next to the extension at build time.
file(GLOB package_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/vertiport/*.py)
set(package_outputs)
foreach(source ${package_sources})
  get_filename_component(name ${source} NAME)
  add_custom_command(OUTPUT ${VP_PYTHON_DIR}/vertiport/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source} ${VP_PYTHON_DIR}/vertiport/${name}
    DEPENDS ${source})
  list(APPEND package_outputs ${VP_PYTHON_DIR}/vertiport/${name})
endforeach()
add_custom_target(vertiport_python_package ALL DEPENDS ${package_outputs})
add_dependencies(vertiport_python vertiport_python_package)
set(VP_PYTHON_MODULE_BUILT ON PARENT_SCOPE)
