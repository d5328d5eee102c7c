# libFuzzer targets (clang only: scripts/run-fuzz.sh configures a clang build with -DVP_FUZZ=ON).
# The libraries they link are built with the same ASan/UBSan flags and coverage feedback.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "VP_FUZZ=ON needs clang (CMAKE_CXX_COMPILER=clang++)")
endif()
add_compile_options(-fsanitize=fuzzer-no-link)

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
  vp_add_fuzzer(fuzz_policy SOURCES fuzz_policy.cc LIBS vp::learning)
endif()
