cmake_minimum_required(VERSION 3.25)
project(quadpips VERSION 0.1.0 LANGUAGES C CXX)

# QuadPiPS onboard stack: one CMake project, one binary (app/quadpips), one static library per
# module. See README.md for the two set-up commands and docs/architecture.md for the design.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(QUADPIPS_STATIC "Link statically everything the distribution ships as an archive" OFF)
option(QUADPIPS_TESTS "Build the unit tests" ON)
option(QUADPIPS_BENCH "Link the Google Benchmark suites into the quadpips binary" ON)
set(QUADPIPS_SANITIZE "" CACHE STRING "Sanitizers: '' | address,undefined | thread")
option(QUADPIPS_FUZZ "Build the libFuzzer targets (clang; preset fuzz)" OFF)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(QuadpipsHelpers)
include(QuadpipsDependencies)

enable_testing()

add_subdirectory(modules)
quadpips_add_room(sim_stub)
add_subdirectory(hal)
if(QUADPIPS_TESTS)
  add_subdirectory(tests)
endif()
add_subdirectory(app)
