# libFuzzer targets (clang only: scripts/run-fuzz.sh configures a clang build with -DVP_FUZZ=ON).
# The top-level CMakeLists.txt builds every project library with the same ASan/UBSan flags and
# libFuzzer's coverage feedback (-fsanitize=fuzzer-no-link); prebuilt libraries (LibTorch,
# yaml-cpp, ...) are linked uninstrumented. That includes the torch-including learning/ sources:
# LibTorch 1.13's headers compile under clang 14 with these flags, and its inline code compiled
# into them gave no sanitizer report in the runs (README, Hardening); libtorch itself is
# Debian's GCC build, uninstrumented, so ASan checks our code's accesses, not its.
function(vp_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

vp_add_fuzzer(fuzz_scenario_yaml SOURCES fuzz_scenario_yaml.cc LIBS vp::core)
vp_add_fuzzer(fuzz_vertiport_yaml SOURCES fuzz_vertiport_yaml.cc LIBS vp::geometry)
vp_add_fuzzer(fuzz_point_line SOURCES fuzz_point_line.cc LIBS vp::base)
vp_add_fuzzer(fuzz_demonstrations SOURCES fuzz_demonstrations.cc LIBS vp::core)
if(TARGET vp::learning)
  # vp::learning's sources but learned_controller.cc, which neither target needs: every
  # torch-including file costs 35-70 s under clang with ASan + UBSan + coverage here (CI builds
  # these). The list comes from vp_learning, so a file added there is compiled here too.
  get_target_property(learning_dir vp_learning SOURCE_DIR)
  get_target_property(learning_sources vp_learning SOURCES)
  list(FILTER learning_sources EXCLUDE REGEX "learned_controller\\.cc$")
  list(TRANSFORM learning_sources PREPEND "${learning_dir}/")
  get_target_property(learning_libs vp_learning LINK_LIBRARIES)
  find_package(ZLIB REQUIRED)  # in learning_libs; imported targets are per directory
  find_package(BLAS REQUIRED)  # likewise (PolicyInference's sgemm)
  add_library(vp_fuzz_learning STATIC ${learning_sources})
  target_include_directories(vp_fuzz_learning PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(vp_fuzz_learning PUBLIC ${learning_libs})
  vp_add_fuzzer(fuzz_train_yaml SOURCES fuzz_train_yaml.cc LIBS vp_fuzz_learning)
  vp_add_fuzzer(fuzz_policy SOURCES fuzz_policy.cc LIBS vp_fuzz_learning)
  # Writes the seed corpus of fuzz_policy (not a fuzzer; see the file).
  add_executable(make_policy_corpus make_policy_corpus.cc)
  target_link_libraries(make_policy_corpus PRIVATE vp_fuzz_learning)
endif()
