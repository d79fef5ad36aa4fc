# Helpers for multi-process tests: start a process, wait on it with a bound, end it by PID; a DDS
# domain id of the run's own; a check that no shared-memory segment is left behind; a JSON reader
# for what nodes write for machines.
add_library(palm_test_support STATIC process.cc json.cc)
target_include_directories(palm_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(palm_test_support PRIVATE palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_test_support_tests process_test.cc json_test.cc)
  target_link_libraries(palm_test_support_tests PRIVATE palm_test_support GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_test_support_tests PROPERTIES LABELS unit)
endif()
