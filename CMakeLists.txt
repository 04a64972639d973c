cmake_minimum_required(VERSION 3.25)
project(Mien VERSION 0.1.0 LANGUAGES CXX)

# Mien: constraint-based facial animation for Blender.
#   native/      libmien (C++20 engine behind a C ABI), mien-check, native tests and benchmarks
#   addon/       the Blender add-on (Python, loads libmien with ctypes)
#   expressions/ the expression library; examples/ demo scenes and requirement sets
#   tests/       headless-Blender and real-window tests

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(MIEN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MIEN_BUILD_BENCHMARKS "Build the Google Benchmark suite" ON)
option(MIEN_BUILD_BLENDER_TESTS "Register the Blender test suites with ctest" ON)
option(MIEN_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
# Set by the cross toolchains of cmake/toolchains/ (built by tools/build-release.sh):
# header-only dependencies, and only the engine, mien-check and the native tests.
option(MIEN_PORTABLE_BUILD "Self-contained release build of libmien for another platform" OFF)

enable_testing()
add_subdirectory(native)
if(NOT MIEN_PORTABLE_BUILD)
  include(cmake/ReleaseBuilds.cmake)
endif()
if(MIEN_BUILD_BLENDER_TESTS AND NOT MIEN_PORTABLE_BUILD AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
if(NOT MIEN_PORTABLE_BUILD AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/addon/CMakeLists.txt)
  add_subdirectory(addon)
endif()
# Checks of the release builds and the extension zips, and the add-on's pure-Python tests (the
# sanitizer build runs only the native tests).
if(NOT MIEN_PORTABLE_BUILD AND NOT MIEN_SANITIZE)
  add_subdirectory(tests/packaging)
  add_subdirectory(tests/addon)
endif()
