cmake_minimum_required(VERSION 3.25)
project(palm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

include(CTest)
include(cmake/palm_fuzz.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

# The DDS layers (idl/, the transport seam and every node that talks DDS) can be left out to build and
# test the algorithms alone.
option(PALM_WITH_DDS "Build the DDS transport, the IDL types and the nodes" ON)
if(PALM_WITH_DDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
  find_package(CycloneDDS REQUIRED)
  find_package(tinyxml2 REQUIRED)
  find_package(OpenSSL 3 REQUIRED)  # palm's check of DDS-Security files (nodes/transport)
  find_program(FASTDDSGEN fastddsgen REQUIRED)
  find_program(IDLC idlc REQUIRED)
endif()
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  include(GoogleTest)
  include(cmake/palm_gtest.cmake)
endif()

# Every executable of the build (nodes, tools, emulators, tests, benchmarks) in one folder, build/bin,
# as the installed ones are in <prefix>/bin. Scripts find them there (deploy/palm_proc.py executable()).
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

find_program(PALM_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)

# Warnings for palm's own code (never for generated code).
add_library(palm_warnings INTERFACE)
target_compile_options(palm_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                               -Wno-missing-field-initializers
                                               -Werror=return-type -Werror=unused-result)

add_subdirectory(common)
add_subdirectory(idl)
add_subdirectory(sim)
add_subdirectory(bridge)
add_subdirectory(nodes)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(BUILD_TESTING)
  add_subdirectory(bench)  # its DDS benchmarks only with PALM_WITH_DDS
endif()

include(cmake/palm_install.cmake)
include(cmake/palm_package.cmake)
