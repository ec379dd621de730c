cmake_minimum_required(VERSION 3.25)
project(neuroservo VERSION 0.1.0 LANGUAGES CXX C)

# NeuroServo: brain-inspired collision-free visual servoing of two cylinders, as DDS services.
# Layout, bottom to top (a layer includes only those below it; tests/layers checks it):
# common/<lib> (DDS-free libraries, public headers under include/neuroservo/<lib>; common/dds is the
# only Fast DDS edge) and idl/ (messages, generated at build time); sim/ (the simulated rig);
# evaluation/ (in-process loops over the simulated rig); services/<name> (one process each);
# tools/neuroservo (the CLI); tests/, bench/. See docs/ARCHITECTURE.md.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(NEUROSERVO_BUILD_TESTS "Build the tests" ON)
option(NEUROSERVO_BUILD_BENCH "Build the benchmarks" ON)
option(NEUROSERVO_FUZZ "Build the libFuzzer targets, tests/fuzz (the fuzz preset, clang)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Ceres 2.1 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FCL REQUIRED IMPORTED_TARGET fcl)  # cross-checks of common/geometry

include(cmake/NeuroservoHelpers.cmake)
include(cmake/NeuroservoInstall.cmake)
if(NEUROSERVO_FUZZ)
  include(cmake/NeuroservoFuzz.cmake)  # sanitizer flags for everything below
endif()

if(NEUROSERVO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(NEUROSERVO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# Order matters only for dependencies; each folder owns its CMakeLists.txt.
foreach(dir
    idl
    common/task common/io common/dds common/snn common/geometry common/control common/vision common/regions
    common/gateway common/loop common/mcap
    sim
    evaluation
    services/common services/rig services/gateway services/driver services/v1 services/vh services/pfc_predict
    services/pfc_summary services/pfc_plan services/cerebellum services/episode_monitor
    tools/neuroservo
    tests bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# `cmake --install build/release --prefix P`: P/bin/neuroservo and neuroservo-*, and the home
# P/share/neuroservo (cmake/NeuroservoInstall.cmake).
neuroservo_install()
