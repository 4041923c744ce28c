cmake_minimum_required(VERSION 3.22)
project(travsim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TRAVSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TRAVSIM_BUILD_BENCH "Build the Google Benchmark programs" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GDAL CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(mujoco 2.2 REQUIRED)

# Warnings live on an interface target so every travsim target gets them without global flags.
add_library(travsim_warnings INTERFACE)
target_compile_options(travsim_warnings INTERFACE -Wall -Wextra -Wpedantic)

add_subdirectory(src/terrain)
add_subdirectory(src/sim)
add_subdirectory(src/label)
add_subdirectory(src/plan)
add_subdirectory(src/service)
add_subdirectory(src/cli)

if(TRAVSIM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(TRAVSIM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
