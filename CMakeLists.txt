cmake_minimum_required(VERSION 3.22)
project(canopy VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(CANOPY_BUILD_TESTS "Build the GoogleTest suites" ON)
option(CANOPY_BUILD_BENCH "Build canopy_bench (Google Benchmark)" ON)
option(CANOPY_WERROR "Treat warnings as errors" OFF)
option(CANOPY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CANOPY_BUILD_PYTHON "Build the canopy Python package (pybind11)" ON)

if(CANOPY_SANITIZE)
  # Every UB report is an error (no recovery), so a test that trips one fails.
  # GCC 12 reports maybe-uninitialized falsely inside std::regex and std::function once the
  # sanitizers instrument them; those warnings stay errors in the normal build.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CanopyHelpers)
include(CanopyDependencies)

if(CANOPY_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(common)
add_subdirectory(world_gen)
add_subdirectory(physics)
add_subdirectory(vehicles)
add_subdirectory(planner)
add_subdirectory(render)
if(CANOPY_BUILD_TESTS OR CANOPY_BUILD_BENCH)
  add_subdirectory(test_support)
endif()
add_subdirectory(experiments)
if(CANOPY_BUILD_PYTHON AND NOT CANOPY_SANITIZE)  # python3 would need the ASan runtime preloaded
  add_subdirectory(python)
endif()

if(CANOPY_BUILD_TESTS)
  add_subdirectory(tests)
endif()
