# Multi-process tests of the node set (label integration).
add_executable(palm_nodes_tests nodes_test.cc node_set.cc)
target_include_directories(palm_nodes_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(palm_nodes_tests PRIVATE
  PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PALM_WORLD_EXE="$<TARGET_FILE:palm_world>"
  PALM_PLANNER_EXE="$<TARGET_FILE:palm_planner_node>"
  PALM_COORDINATOR_EXE="$<TARGET_FILE:palm_coordinator_node>"
  PALM_FINGER_EXE="$<TARGET_FILE:palm_finger>"
  PALM_RUN_EXE="$<TARGET_FILE:palm_run>")
target_link_libraries(palm_nodes_tests PRIVATE
  palm_test_support palm_transport GTest::gtest_main palm_warnings)
add_dependencies(palm_nodes_tests palm_world palm_planner_node palm_coordinator_node palm_finger palm_run)
gtest_discover_tests(palm_nodes_tests PROPERTIES LABELS integration TIMEOUT 180 RUN_SERIAL TRUE)
