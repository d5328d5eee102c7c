# libFuzzer targets (clang only: scripts/run-fuzz.sh configures a clang build with -DVP_FUZZ=ON).
# The top-level CMakeLists.txt builds every project library with the same ASan/UBSan flags and
# libFuzzer's coverage feedback (-fsanitize=fuzzer-no-link); prebuilt libraries (LibTorch,
# yaml-cpp, ...) are linked uninstrumented.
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
  vp_add_fuzzer(fuzz_train_yaml SOURCES fuzz_train_yaml.cc LIBS vp::learning)
  # Includes policy_net.h, hence torch: LibTorch's headers and libraries directly.
  vp_add_fuzzer(fuzz_policy SOURCES fuzz_policy.cc LIBS vp::learning ${TORCH_LIBRARIES})
  # Writes the seed corpus of fuzz_policy (not a fuzzer; see the file).
  add_executable(make_policy_corpus make_policy_corpus.cc)
  target_link_libraries(make_policy_corpus PRIVATE vp::learning ${TORCH_LIBRARIES})
endif()
