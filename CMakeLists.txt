cmake_minimum_required(VERSION 3.22)
project(vertiport VERSION 0.1.0 LANGUAGES CXX)

# OctoMap 1.9.7's OcTreeBase does not compile as C++20 with g++ 12.
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(VP_BUILD_BENCHMARKS "Build the Google Benchmark targets" ON)
option(VP_BUILD_LEARNING "Build the LibTorch policies (learning/)" ON)
option(VP_BUILD_PYTHON "Build the vertiport Python module (python/, needs pybind11-dev)" ON)

option(VP_SANITIZE "Build everything with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(VP_FUZZ "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(VP_SANITIZE OR VP_FUZZ)
  # Any UB report fails the test that triggered it (no recovery); line tables for the reports.
  # -O1 (after the build type's -O3, so it wins): ASan's recommended level, and it halves the
  # compile time of the instrumented build (trainer.cc: 237 s -> 127 s here), which dominates
  # CI's sanitized stage.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g1 -O1)
  add_link_options(-fsanitize=address,undefined)
endif()
if(VP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "VP_FUZZ=ON needs clang (CMAKE_CXX_COMPILER=clang++)")
  endif()
  # libFuzzer's coverage feedback from every project source the fuzz targets link, not only
  # from their own files; tests/fuzz links the libFuzzer runtime (-fsanitize=fuzzer).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Every dependency is a Debian 12 package (scripts/install-deps.sh).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fcl REQUIRED)
find_package(octomap REQUIRED)
find_package(CGAL REQUIRED)
find_package(ompl REQUIRED)
find_package(Boost REQUIRED COMPONENTS filesystem serialization system)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
if(VP_BUILD_LEARNING)
  # Imported torch targets must be visible to every directory that links vp::learning.
  find_package(Torch REQUIRED)
endif()

include(cmake/VpTargets.cmake)

add_subdirectory(base)
add_subdirectory(geometry)
add_subdirectory(core)
add_subdirectory(planners)
add_subdirectory(safety)
if(VP_BUILD_LEARNING)
  add_subdirectory(learning)
endif()
add_subdirectory(controllers)
add_subdirectory(apps)
if(VP_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(VP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(VP_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
