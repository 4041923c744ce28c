cmake_minimum_required(VERSION 3.22)
project(travsim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -O2, not CMake's -O3: the simulation's hot loops are in MuJoCo's own library, and -O3 cost 38 s of
# the demo's 4 m 49 s build on 2 cores (no -ffast-math either way, so the numbers are the same).
if(CMAKE_CXX_FLAGS_RELEASE STREQUAL "-O3 -DNDEBUG")  # CMake's default; a flag given with -D stays
  set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "Flags for Release builds" FORCE)
endif()

option(TRAVSIM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TRAVSIM_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(TRAVSIM_BUILD_PYTHON "Build the Python module (pybind11) in BUILD/python/travsim" ON)
if(TRAVSIM_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the static libraries go into the Python module too
endif()
option(TRAVSIM_FUZZ "Build the libFuzzer targets in fuzz/ (clang; every target instrumented with ASan)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GDAL CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(mujoco 2.2 REQUIRED)
include(GNUInstallDirs)
# Debian splits OpenCV per module and ships the CMake config only with the full libopencv-dev; the
# four modules travsim uses are found directly instead of pulling in all of OpenCV.
find_path(TRAVSIM_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(travsim_opencv INTERFACE)
target_include_directories(travsim_opencv SYSTEM INTERFACE ${TRAVSIM_OPENCV_INCLUDE})
foreach(module core ml imgproc imgcodecs)
  find_library(TRAVSIM_OPENCV_${module} opencv_${module} REQUIRED)
  target_link_libraries(travsim_opencv INTERFACE ${TRAVSIM_OPENCV_${module}})
endforeach()

# Warnings live on an interface target so every travsim target gets them without global flags.
add_library(travsim_warnings INTERFACE)
target_compile_options(travsim_warnings INTERFACE -Wall -Wextra -Wpedantic)

if(TRAVSIM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TRAVSIM_FUZZ needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(src/common)
add_subdirectory(src/terrain)
add_subdirectory(src/sim)
add_subdirectory(src/label)
add_subdirectory(src/plan)
add_subdirectory(src/app)
add_subdirectory(src/service)
add_subdirectory(src/cli)
if(TRAVSIM_BUILD_PYTHON)
  # Debian's interpreter, for which python3-numpy and python3-pytest are installed: a python3 found
  # first on PATH (pyenv, conda) may lack them. -DPython_EXECUTABLE=... overrides.
  if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG REQUIRED)
  add_subdirectory(src/python)
endif()

if(TRAVSIM_FUZZ)
  add_subdirectory(fuzz)
endif()

# Install: the executable, its robots (found beside it: sim/robot.h modelsDir), the API description,
# the README and a man page made from the executable's own --help texts.
install(DIRECTORY models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/travsim/models)
install(FILES docs/openapi.yaml README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/travsim.1
  COMMAND ${PROJECT_SOURCE_DIR}/cmake/manpage.sh $<TARGET_FILE:travsim> ${PROJECT_VERSION} ${CMAKE_CURRENT_BINARY_DIR}/travsim.1
  DEPENDS travsim ${PROJECT_SOURCE_DIR}/cmake/manpage.sh
  COMMENT "travsim.1 from travsim --help")
add_custom_target(travsim_manpage ALL DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/travsim.1)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/travsim.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

# A .deb (cpack -G DEB in the build folder): its Depends come from the shared libraries the
# executable links, via dpkg-shlibdeps, so they name exactly the Debian packages it needs.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME travsim)
set(CPACK_PACKAGE_VENDOR "travsim developers")
set(CPACK_PACKAGE_CONTACT "travsim developers <travsim@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "robot traversal simulator and traversability labelling tool (MuJoCo)")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_STRIP_FILES ON)
include(CPack)
if(TRAVSIM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(TRAVSIM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
