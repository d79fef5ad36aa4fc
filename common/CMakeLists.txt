# palm_common: what every layer may use and that knows neither DDS nor the hand: command-line flags,
# JSON writing, quantiles, the strict config-file check and YAML mapping reader, the clock types, a
# counting allocator and a latest-value cell. bridge/ and bench/ may link it as well as the nodes.
add_library(palm_common STATIC src/config_file.cc src/flags.cc src/yaml_map.cc)
target_include_directories(palm_common PUBLIC include)
target_link_libraries(palm_common PUBLIC yaml-cpp PRIVATE palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_common_tests tests/config_file_test.cc tests/flags_test.cc tests/json_test.cc
                                 tests/yaml_map_test.cc)
  target_link_libraries(palm_common_tests PRIVATE palm_common GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_common_tests PROPERTIES LABELS unit)
endif()
