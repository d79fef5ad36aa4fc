# palm_node_core: the nodes' policies (when to integrate, resend, leave a finger out, go safe,
# answer from cache) as classes that take timestamped events and return decisions. No DDS, no wall
# clock: unit-tested with a fake clock.
add_library(palm_node_core STATIC
  src/config_file.cc
  src/flags.cc
  src/world_policy.cc
  src/coordinator_policy.cc
  src/finger_policy.cc
  src/membership_policy.cc
  src/standby_policy.cc
)
target_include_directories(palm_node_core PUBLIC include)
target_link_libraries(palm_node_core PUBLIC palm_messages PRIVATE palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_node_core_tests
    tests/world_policy_test.cc
    tests/coordinator_policy_test.cc
    tests/finger_policy_test.cc
    tests/membership_policy_test.cc
    tests/config_file_test.cc
    tests/standby_policy_test.cc
    tests/flags_test.cc
    tests/json_test.cc
    tests/ranges_test.cc
  )
  target_link_libraries(palm_node_core_tests PRIVATE palm_node_core GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_node_core_tests PROPERTIES LABELS unit)
endif()
