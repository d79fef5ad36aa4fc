# palm_policy: the nodes' policies (when to integrate, resend, leave a finger out, go safe,
# answer from cache) as classes that take timestamped events and return decisions, and the range
# checks of received samples. No DDS, no wall clock: unit-tested with a fake clock.
add_library(palm_policy STATIC
  src/world_policy.cc
  src/coordinator_policy.cc
  src/finger_policy.cc
  src/membership_policy.cc
  src/standby_policy.cc
)
target_include_directories(palm_policy PUBLIC include)
target_link_libraries(palm_policy PUBLIC palm_common palm_messages PRIVATE palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_policy_tests
    tests/world_policy_test.cc
    tests/coordinator_policy_test.cc
    tests/finger_policy_test.cc
    tests/membership_policy_test.cc
    tests/standby_policy_test.cc
    tests/ranges_test.cc
  )
  target_link_libraries(palm_policy_tests PRIVATE palm_policy GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_policy_tests PROPERTIES LABELS unit)
endif()
