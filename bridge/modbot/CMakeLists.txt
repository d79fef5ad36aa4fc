# palm_bridge_modbot: palm's ModBot board protocol 1.0 (bridge/PROTOCOL.md): frames (COBS, CRC-32C),
# messages, and the host-side client ModBotLink on palm_bridge_serial. No DDS.
add_library(palm_bridge_modbot STATIC
  src/modbot_protocol.cc
  src/modbot_frame.cc
  src/modbot_link.cc
)
target_include_directories(palm_bridge_modbot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palm_bridge_modbot PUBLIC palm_bridge_serial PRIVATE palm_warnings)

# palm_modbot_emulator: a board on a pseudo-terminal (the device side; fault injection).
# The board itself is a library, so that palm_modbot_world_emulator (nodes/) runs it with
# palm_world's finger as its motors.
add_library(palm_modbot_board_emulator STATIC emulator/board_emulator.cc)
target_include_directories(palm_modbot_board_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/emulator)
target_link_libraries(palm_modbot_board_emulator PUBLIC palm_bridge_modbot PRIVATE palm_warnings)
add_executable(palm_modbot_emulator emulator/emulator_main.cc)
target_link_libraries(palm_modbot_emulator PRIVATE palm_modbot_board_emulator palm_common palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_bridge_modbot_tests
    tests/modbot_codec_test.cc
  )
  target_link_libraries(palm_bridge_modbot_tests PRIVATE palm_bridge_modbot GTest::gtest
                                                         GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_bridge_modbot_tests PROPERTIES LABELS unit)

  # ModBotLink against the emulator process over a pty.
  add_executable(palm_bridge_modbot_link_tests tests/modbot_link_test.cc)
  target_compile_definitions(palm_bridge_modbot_link_tests
                             PRIVATE PALM_MODBOT_EMULATOR="$<TARGET_FILE:palm_modbot_emulator>")
  target_link_libraries(palm_bridge_modbot_link_tests PRIVATE palm_bridge_modbot palm_test_support
                                                              GTest::gtest GTest::gtest_main
                                                              palm_warnings)
  add_dependencies(palm_bridge_modbot_link_tests palm_modbot_emulator)
  gtest_discover_tests(palm_bridge_modbot_link_tests PROPERTIES LABELS unit RUN_SERIAL TRUE)

  # Round trip of a command and its answer through the bridge, at 1 and 3 Mbaud of wire time.
  add_executable(palm_modbot_roundtrip_bench bench/roundtrip_bench.cc)
  target_include_directories(palm_modbot_roundtrip_bench PRIVATE tests)
  target_compile_definitions(palm_modbot_roundtrip_bench
                             PRIVATE PALM_MODBOT_EMULATOR="$<TARGET_FILE:palm_modbot_emulator>")
  target_link_libraries(palm_modbot_roundtrip_bench PRIVATE palm_bridge_modbot palm_test_support
                                                            palm_common palm_warnings)
  add_dependencies(palm_modbot_roundtrip_bench palm_modbot_emulator)
  add_test(NAME palm_modbot_roundtrip_bench_smoke COMMAND palm_modbot_roundtrip_bench --count 200)
  set_tests_properties(palm_modbot_roundtrip_bench_smoke PROPERTIES LABELS bench RUN_SERIAL TRUE)
endif()
