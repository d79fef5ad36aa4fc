add_executable(palm_interop_peer interop_peer.cc)
target_include_directories(palm_interop_peer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(palm_interop_peer PRIVATE palm_transport palm_common palm_warnings)

add_executable(palm_interop_tests interop_test.cc)
target_compile_definitions(palm_interop_tests PRIVATE
  PALM_INTEROP_PEER="$<TARGET_FILE:palm_interop_peer>")
target_link_libraries(palm_interop_tests PRIVATE palm_test_support GTest::gtest_main palm_warnings)
add_dependencies(palm_interop_tests palm_interop_peer)
gtest_discover_tests(palm_interop_tests PROPERTIES LABELS interop TIMEOUT 60)
