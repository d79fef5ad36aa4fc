# A project outside palm that uses its installed level libraries (tests/install: configured with
# CMAKE_PREFIX_PATH at an install prefix of palm).
cmake_minimum_required(VERSION 3.25)
project(palm_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(palm 0.1 REQUIRED)
add_executable(palm_consumer main.cc)
target_link_libraries(palm_consumer PRIVATE palm::coordinator palm::planner palm::finger_control
                      palm::sim)
