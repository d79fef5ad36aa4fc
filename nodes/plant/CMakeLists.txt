# palm_plant: the finger's plant seam (no DDS): the Plant interface and MockPlant. The hardware
# plants (ModBot, DYNAMIXEL) adapt bridge/ to it; the simulated world's finger over the node
# runtime (DDS) is palm_plant_simulated.
add_library(palm_plant STATIC src/plant.cc)
target_include_directories(palm_plant PUBLIC include)
target_link_libraries(palm_plant PUBLIC palm_messages PRIVATE palm_warnings)

if(PALM_WITH_DDS)
  add_library(palm_plant_simulated STATIC src/simulated_plant.cc)
  target_include_directories(palm_plant_simulated PUBLIC include)
  target_link_libraries(palm_plant_simulated PUBLIC palm_plant palm_runtime PRIVATE palm_warnings)
endif()

# The DYNAMIXEL plants: two X-series servos in current mode on a port of their own
# (dynamixel_plant.h), or several fingers on one bus (dynamixel_bus.h) (bridge/dynamixel).
add_library(palm_plant_dynamixel STATIC src/dynamixel_plant.cc src/dynamixel_bus.cc
                                        src/dxl_common.cc)
target_include_directories(palm_plant_dynamixel PUBLIC include)
target_link_libraries(palm_plant_dynamixel PUBLIC palm_plant palm_bridge_dynamixel palm_sim
                                           PRIVATE palm_warnings)
if(BUILD_TESTING)
  add_executable(palm_plant_dynamixel_tests tests/dynamixel_plant_test.cc)
  target_link_libraries(palm_plant_dynamixel_tests PRIVATE palm_plant_dynamixel palm_test_support
                                                           GTest::gtest GTest::gtest_main palm_warnings)
  target_compile_definitions(palm_plant_dynamixel_tests PRIVATE
    PALM_DXL_EMULATOR="$<TARGET_FILE:palm_dxl_emulator>")
  add_dependencies(palm_plant_dynamixel_tests palm_dxl_emulator)
  gtest_discover_tests(palm_plant_dynamixel_tests PROPERTIES LABELS unit RUN_SERIAL TRUE)

  # Four fingers on one bus of eight emulated servos (one pty).
  add_executable(palm_plant_dynamixel_bus_tests tests/dynamixel_bus_test.cc)
  target_link_libraries(palm_plant_dynamixel_bus_tests PRIVATE palm_plant_dynamixel
                        palm_test_support GTest::gtest GTest::gtest_main palm_warnings)
  target_compile_definitions(palm_plant_dynamixel_bus_tests PRIVATE
    PALM_DXL_EMULATOR="$<TARGET_FILE:palm_dxl_emulator>")
  add_dependencies(palm_plant_dynamixel_bus_tests palm_dxl_emulator)
  gtest_discover_tests(palm_plant_dynamixel_bus_tests PROPERTIES LABELS unit RUN_SERIAL TRUE)
endif()

# The ModBot plant: a board on palm's serial protocol (bridge/modbot, bridge/PROTOCOL.md); the
# endpoint by the linkage (palm_sim).
add_library(palm_plant_modbot STATIC src/modbot_plant.cc)
target_include_directories(palm_plant_modbot PUBLIC include)
target_link_libraries(palm_plant_modbot PUBLIC palm_plant palm_bridge_modbot palm_sim
                                        PRIVATE palm_warnings)
if(BUILD_TESTING)
  add_executable(palm_plant_modbot_tests tests/modbot_plant_test.cc)
  target_include_directories(palm_plant_modbot_tests PRIVATE ${PROJECT_SOURCE_DIR}/bridge/modbot/tests)
  target_link_libraries(palm_plant_modbot_tests PRIVATE palm_plant_modbot palm_test_support
                                                        GTest::gtest GTest::gtest_main palm_warnings)
  target_compile_definitions(palm_plant_modbot_tests PRIVATE
    PALM_MODBOT_EMULATOR="$<TARGET_FILE:palm_modbot_emulator>")
  add_dependencies(palm_plant_modbot_tests palm_modbot_emulator)
  gtest_discover_tests(palm_plant_modbot_tests PROPERTIES LABELS unit RUN_SERIAL TRUE)
endif()
