# palm_finger: the node as a library (palm_apps_finger, also run in one process by tests) and its main.
add_library(palm_apps_finger STATIC finger_node.cc finger_cycle.cc finger_membership.cc
                                    finger_host.cc)
target_include_directories(palm_apps_finger PUBLIC include)
target_link_libraries(palm_apps_finger PUBLIC palm_runtime palm_control_hand palm_plant
                                       palm_plant_simulated PRIVATE palm_common palm_warnings)
add_executable(palm_finger main.cc)
target_link_libraries(palm_finger PRIVATE palm_runtime_alloc_count palm_apps_finger palm_plant_modbot
                                          palm_plant_dynamixel palm_warnings)

if(BUILD_TESTING)
  # The node class on the in-memory transport with a MockPlant or the simulated plant: no DDS,
  # milliseconds (label unit).
  add_executable(palm_finger_node_tests tests/finger_node_test.cc)
  target_compile_definitions(palm_finger_node_tests PRIVATE PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(palm_finger_node_tests PRIVATE palm_apps_finger palm_test_support
                                                       GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_finger_node_tests PROPERTIES LABELS unit TIMEOUT 60)
  # The finger host on the in-memory transport: fingers joining and leaving a running host, each
  # its own participant (label unit).
  add_executable(palm_finger_host_tests tests/finger_host_test.cc)
  target_compile_definitions(palm_finger_host_tests PRIVATE PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(palm_finger_host_tests PRIVATE palm_apps_finger palm_test_support
                                                       GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_finger_host_tests PROPERTIES LABELS unit TIMEOUT 60)
endif()
