# palm_runtime: what every node executable shares: command line, logging, stop signals, timing,
# diagnostics, membership. It links no control library (the descriptor check is the node's).
add_library(palm_runtime STATIC src/node.cc src/realtime.cc src/runtime.cc src/id_claim.cc)
target_include_directories(palm_runtime PUBLIC include)
target_link_libraries(palm_runtime PUBLIC palm_transport palm_messages palm_policy PRIVATE palm_warnings)

# The node executables' counting allocator (palm/common/counting_allocator.h): linked into each node
# executable only (an object library, so that its allocation functions are always in), it lets
# node::Runtime count the allocations of every cycle. Test binaries that link palm_runtime alone
# report no count.
add_library(palm_runtime_alloc_count OBJECT src/alloc_count.cc)
target_link_libraries(palm_runtime_alloc_count PRIVATE palm_common palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_runtime_tests tests/finger_inbox_test.cc tests/realtime_test.cc
                                    tests/runtime_wake_test.cc tests/stream_stats_test.cc)
  target_link_libraries(palm_runtime_tests PRIVATE palm_runtime GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_runtime_tests PROPERTIES LABELS unit)
endif()
