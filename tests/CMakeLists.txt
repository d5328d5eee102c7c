# One GoogleTest executable per *_test.cc, named after the file, linked with the modules of its
# folder. Benchmarks (Google Benchmark, Release builds) live in bench/.
include(GoogleTest)

# Tests that also fly a learned policy; left out when learning/ is not built.
set(vp_tests_with_learning closed_loop_test)

function(vp_add_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  foreach(source ${sources})
    get_filename_component(name ${source} NAME_WE)
    if(name IN_LIST vp_tests_with_learning AND NOT TARGET vp::learning)
      continue()
    endif()
    vp_add_test(${name} SOURCES ${source} LIBS ${ARGN})
  endforeach()
endfunction()

vp_add_test_folder(base vp::base)
vp_add_test_folder(geometry vp::geometry vp::geometry_exact)
vp_add_test_folder(core vp::core vp::planners)
vp_add_test_folder(planners vp::core vp::planners)
if(TARGET vp::safety)
  vp_add_test_folder(safety vp::core vp::planners vp::safety)
  if(TARGET vp::learning)
    target_link_libraries(closed_loop_test PRIVATE vp::learning)
  endif()
endif()
if(TARGET vp::bench)
  vp_add_test_folder(apps/bench vp::bench vp::planners)
endif()
if(TARGET vp::federated)
  vp_add_test_folder(apps/federated vp::federated)
endif()
if(TARGET vp::learning)
  # Learning tests exercise the networks directly, so they link LibTorch themselves.
  vp_add_test_folder(learning vp::core vp::planners vp::learning ${TORCH_LIBRARIES})
endif()

if(VP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# Python tests (pytest from Debian, tests/python/), one CTest entry per file. Without the
# module (no pybind11 at configure time) they report "vertiport Python module not built" and
# CTest lists them as skipped.
if(VP_BUILD_PYTHON AND Python_EXECUTABLE)
  set(vp_python_env "VP_PYTHON_DIR=${CMAKE_BINARY_DIR}/python;VP_VERTIPORT_BIN=$<TARGET_FILE:vertiport>;PYTHONDONTWRITEBYTECODE=1")
  if(VP_SANITIZE)
    # The module is ASan-built, Debian's interpreter is not: the ASan runtime must be loaded
    # first, so it is preloaded (the module's own binding code stays checked), with libstdc++,
    # which the interpreter does not link: without it ASan cannot intercept __cxa_throw and
    # aborts at the first C++ exception. Leak checking is off here, since the interpreter keeps
    # its objects until exit by design; the C++ tests check our code for leaks.
    foreach(lib libasan.so libstdc++.so.6)
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=${lib}
                      OUTPUT_VARIABLE path OUTPUT_STRIP_TRAILING_WHITESPACE)
      list(APPEND vp_preload ${path})
    endforeach()
    list(JOIN vp_preload " " vp_preload)
    list(APPEND vp_python_env "LD_PRELOAD=${vp_preload}"
         "ASAN_OPTIONS=halt_on_error=1:detect_leaks=0:detect_stack_use_after_return=0")
  endif()
  file(GLOB python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(test_file ${python_tests})
    get_filename_component(name ${test_file} NAME_WE)
    add_test(NAME python_${name}
      COMMAND ${Python_EXECUTABLE} -m pytest -q -rs -p no:cacheprovider ${test_file}
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(python_${name} PROPERTIES
      ENVIRONMENT "${vp_python_env}"
      SKIP_REGULAR_EXPRESSION "vertiport Python module not built")
  endforeach()
endif()

# `vertiport view`: its error handling without node (always), and the browser tests (node,
# puppeteer-core and Debian's chromium), reported SKIPPED when those are missing.
add_test(NAME view_errors_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/view_errors_test.sh $<TARGET_FILE:vertiport> ${PROJECT_SOURCE_DIR})
add_test(NAME viewer_browser_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/web/run_viewer_test.sh $<TARGET_FILE:vertiport>
                 ${VP_WEB_NODE_MODULES} ${VP_VIEWER_JS} ${PROJECT_SOURCE_DIR})
set_tests_properties(viewer_browser_test PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)

# The binary end to end: a script tests/<script> given the binary (and `mpi <mpirun>` for the
# same script under 2 MPI ranks, which must write what one process writes).
find_package(MPI COMPONENTS CXX QUIET)
function(vp_add_cli_test name script)
  add_test(NAME ${name}_cli_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} $<TARGET_FILE:vertiport>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name}_cli_test PROPERTIES TIMEOUT 600)
  if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)  # Open MPI from Debian; skipped without it
    add_test(NAME ${name}_mpi_test
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${script} $<TARGET_FILE:vertiport> mpi ${MPIEXEC_EXECUTABLE}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(${name}_mpi_test PROPERTIES RUN_SERIAL TRUE TIMEOUT 600)
    if(VP_SANITIZE)
      # Open MPI's runtime keeps what MPI_Init allocates (in its dlopen'ed components, whose
      # frames LSan cannot name after unloading) until exit, so leak checking is off for the
      # ranks; the same code runs leak-checked in one process in the _cli_test.
      set_tests_properties(${name}_mpi_test PROPERTIES ENVIRONMENT
        "ASAN_OPTIONS=halt_on_error=1:detect_leaks=0:detect_stack_use_after_return=0")
    endif()
  endif()
endfunction()

if(TARGET vertiport)
  vp_add_cli_test(bench apps/bench/bench_cli_test.sh)
  if(TARGET vp::federated)
    # FedAvg: a lost client left out, resume after a stop and a kill, bad files.
    vp_add_cli_test(federated apps/federated/federated_cli_test.sh)
  endif()
  # The docs' parameter tables are what `vertiport params --markdown` prints today.
  add_test(NAME docs_param_tables
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/docs-tables.py --check --bin $<TARGET_FILE:vertiport>)
  # `vertiport --version`: the project version and the commit of the build; CITATION.cff's version.
  add_test(NAME version_cli_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/version_test.sh $<TARGET_FILE:vertiport> ${PROJECT_VERSION}
                   ${PROJECT_SOURCE_DIR}/CITATION.cff)
  # Hostile inputs, one group per class of failure.
  add_test(NAME cli_hostile_inputs
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/hostile_inputs.sh $<TARGET_FILE:vertiport>
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
endif()
