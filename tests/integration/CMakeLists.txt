# Multi-process tests of the node set: palm_nodes_tests (label integration) and
# palm_realtime_hold_tests (labels integration and realtime: holding through finger changes under
# the wall clock), both in the default suite.
add_library(palm_node_set STATIC node_set.cc)
target_include_directories(palm_node_set PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(palm_node_set PUBLIC palm_test_support palm_transport GTest::gtest PRIVATE palm_warnings)
target_compile_definitions(palm_node_set PRIVATE
  PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PALM_WORLD_EXE="$<TARGET_FILE:palm_world>"
  PALM_PLANNER_EXE="$<TARGET_FILE:palm_planner>"
  PALM_COORDINATOR_EXE="$<TARGET_FILE:palm_coordinator>"
  PALM_FINGER_EXE="$<TARGET_FILE:palm_finger>"
  PALM_RUN_EXE="$<TARGET_FILE:palm_run>")
add_dependencies(palm_node_set palm_world palm_planner palm_coordinator palm_finger palm_run)

add_executable(palm_nodes_tests nodes_test.cc)
target_compile_definitions(palm_nodes_tests PRIVATE PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PALM_RUN_EXE="$<TARGET_FILE:palm_run>" PALM_HOLD_CLOCK="lockstep")
target_link_libraries(palm_nodes_tests PRIVATE palm_node_set GTest::gtest_main palm_warnings)
gtest_discover_tests(palm_nodes_tests PROPERTIES LABELS integration TIMEOUT 180 RUN_SERIAL TRUE)

add_executable(palm_realtime_hold_tests nodes_test.cc)
target_compile_definitions(palm_realtime_hold_tests PRIVATE PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PALM_RUN_EXE="$<TARGET_FILE:palm_run>" PALM_HOLD_CLOCK="realtime" PALM_REALTIME_HOLD_ONLY)
target_link_libraries(palm_realtime_hold_tests PRIVATE palm_node_set GTest::gtest_main palm_warnings)
palm_discover_tests(palm_realtime_hold_tests LABELS integration realtime TIMEOUT 180 RUN_SERIAL)

# The node set in one process on the in-memory transport (no DDS traffic): label integration.
add_executable(palm_inprocess_tests inprocess_test.cc)
target_compile_definitions(palm_inprocess_tests PRIVATE PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(palm_inprocess_tests PRIVATE palm_node_set palm_apps_world palm_apps_planner
  palm_apps_coordinator palm_apps_finger GTest::gtest_main palm_warnings)
gtest_discover_tests(palm_inprocess_tests PROPERTIES LABELS integration TIMEOUT 120)

# Membership (fencing of finger ids: duplicates, phantoms) and start-up (bounded config files and
# flags, SIGTERM at start-up), multi-process: label integration.
add_executable(palm_membership_tests membership_test.cc)
target_compile_definitions(palm_membership_tests PRIVATE PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(palm_membership_tests PRIVATE palm_node_set palm_control_hand GTest::gtest_main
  palm_warnings)
gtest_discover_tests(palm_membership_tests PROPERTIES LABELS integration TIMEOUT 180 RUN_SERIAL TRUE)

add_executable(palm_startup_tests startup_test.cc)
target_compile_definitions(palm_startup_tests PRIVATE
  PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PALM_WORLD_EXE="$<TARGET_FILE:palm_world>"
  PALM_PLANNER_EXE="$<TARGET_FILE:palm_planner>"
  PALM_COORDINATOR_EXE="$<TARGET_FILE:palm_coordinator>"
  PALM_FINGER_EXE="$<TARGET_FILE:palm_finger>"
  PALM_RUN_EXE="$<TARGET_FILE:palm_run>")
target_link_libraries(palm_startup_tests PRIVATE palm_test_support palm_transport GTest::gtest_main
                                                 palm_warnings)
add_dependencies(palm_startup_tests palm_world palm_planner palm_coordinator palm_finger
  palm_run)
gtest_discover_tests(palm_startup_tests PROPERTIES LABELS integration TIMEOUT 120)

# Finger hosts (several fingers in one palm_finger process) beside finger processes, lockstep:
# the run with hosts equals the in-process run; fingers added to and stopped in a running host;
# a killed host: label integration.
add_executable(palm_host_tests hosts_test.cc)
target_compile_definitions(palm_host_tests PRIVATE PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(palm_host_tests PRIVATE palm_node_set GTest::gtest_main palm_warnings)
gtest_discover_tests(palm_host_tests PROPERTIES LABELS integration TIMEOUT 180 RUN_SERIAL TRUE)
