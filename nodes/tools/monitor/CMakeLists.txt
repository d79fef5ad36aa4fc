# palm_monitor: a live view of a running palm system, on either DDS vendor.
#   palm_tools_monitor : its bookkeeping (rates, latencies, ages, gone), the JSON and text views;
#                       no DDS, the clock injected
add_library(palm_tools_monitor STATIC src/book.cc)
target_include_directories(palm_tools_monitor PUBLIC include)
target_link_libraries(palm_tools_monitor PRIVATE palm_common palm_warnings)

add_executable(palm_monitor monitor.cc)
target_link_libraries(palm_monitor PRIVATE palm_tools_monitor palm_transport palm_common palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_tools_monitor_tests tests/book_test.cc)
  target_link_libraries(palm_tools_monitor_tests PRIVATE palm_tools_monitor palm_common GTest::gtest_main
                        palm_warnings)
  gtest_discover_tests(palm_tools_monitor_tests PROPERTIES LABELS unit)
endif()
