# palm_dxl_world_emulator: the DYNAMIXEL servos of a finger or of a bus of fingers on a pty, their
# motors being palm_world's simulated fingers (main.cc); the joint <-> servo mapping (servo_joint_map.h,
# library palm_apps_dxl_world_emulator).
add_library(palm_apps_dxl_world_emulator STATIC servo_joint_map.cc)
target_include_directories(palm_apps_dxl_world_emulator PUBLIC include)
target_link_libraries(palm_apps_dxl_world_emulator PUBLIC palm_bridge_dynamixel PRIVATE palm_warnings)

add_executable(palm_dxl_world_emulator main.cc)
target_link_libraries(palm_dxl_world_emulator PRIVATE palm_runtime_alloc_count palm_apps_dxl_world_emulator
                                                      palm_runtime palm_control_hand palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_dxl_world_map_tests tests/servo_joint_map_test.cc)
  target_link_libraries(palm_dxl_world_map_tests PRIVATE palm_apps_dxl_world_emulator GTest::gtest
                                                         GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_dxl_world_map_tests PROPERTIES LABELS unit)

  # Every finger of a bus coupled to its world finger: the test writes the joint states and reads
  # the actuations, a DynamixelBus drives the eight servos on the emulator's one pty.
  add_executable(palm_dxl_world_bus_tests tests/dxl_world_bus_test.cc)
  target_link_libraries(palm_dxl_world_bus_tests PRIVATE palm_plant_dynamixel palm_transport
                                                         palm_test_support GTest::gtest_main
                                                         palm_warnings)
  target_compile_definitions(palm_dxl_world_bus_tests PRIVATE
    PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PALM_DXL_WORLD_EMULATOR_EXE="$<TARGET_FILE:palm_dxl_world_emulator>")
  add_dependencies(palm_dxl_world_bus_tests palm_dxl_world_emulator)
  gtest_discover_tests(palm_dxl_world_bus_tests PROPERTIES LABELS integration RUN_SERIAL TRUE)

  # The hold scenario with finger 3 a DYNAMIXEL finger through the emulator (multi-process).
  add_executable(palm_dxl_world_hold_tests tests/dxl_world_hold_test.cc)
  target_link_libraries(palm_dxl_world_hold_tests PRIVATE palm_node_set GTest::gtest_main
                                                          palm_warnings)
  target_compile_definitions(palm_dxl_world_hold_tests PRIVATE
    PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PALM_FINGER_EXE="$<TARGET_FILE:palm_finger>"
    PALM_DXL_WORLD_EMULATOR_EXE="$<TARGET_FILE:palm_dxl_world_emulator>")
  add_dependencies(palm_dxl_world_hold_tests palm_dxl_world_emulator palm_finger)
  # One test case; add_test, since gtest_discover_tests splits a list of labels into properties.
  foreach(case ADynamixelFingerThroughTheEmulatorHelpsHoldTheObject
               ADynamixelFingerRotatesTheObjectWithTheOthers)
    add_test(NAME DxlWorldHold.${case}
             COMMAND palm_dxl_world_hold_tests --gtest_filter=DxlWorldHold.${case})
    set_tests_properties(DxlWorldHold.${case} PROPERTIES
                         LABELS "integration;realtime" TIMEOUT 240 RUN_SERIAL TRUE)
  endforeach()

  # Four fingers on one DYNAMIXEL bus (8 emulated servos, one pty) in one finger host, in the hand.
  add_executable(palm_dxl_world_bus_hold_tests tests/dxl_world_bus_hold_test.cc)
  target_link_libraries(palm_dxl_world_bus_hold_tests PRIVATE palm_node_set GTest::gtest_main
                                                              palm_warnings)
  target_compile_definitions(palm_dxl_world_bus_hold_tests PRIVATE
    PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PALM_FINGER_EXE="$<TARGET_FILE:palm_finger>"
    PALM_DXL_WORLD_EMULATOR_EXE="$<TARGET_FILE:palm_dxl_world_emulator>")
  add_dependencies(palm_dxl_world_bus_hold_tests palm_dxl_world_emulator palm_finger)
  # Its four-finger rotation is disabled (the test's header says why).
  add_test(NAME DxlWorldBusHold.TwoFingersOfOneBusInAHostHelpHoldTheObject
           COMMAND palm_dxl_world_bus_hold_tests
                   --gtest_filter=DxlWorldBusHold.TwoFingersOfOneBusInAHostHelpHoldTheObject)
  set_tests_properties(DxlWorldBusHold.TwoFingersOfOneBusInAHostHelpHoldTheObject PROPERTIES
                       LABELS "integration;realtime" TIMEOUT 240 RUN_SERIAL TRUE)
  add_test(NAME DxlWorldBusHold.FourFingersOnOneBusHoldTheObject
           COMMAND palm_dxl_world_bus_hold_tests
                   --gtest_filter=DxlWorldBusHold.FourFingersOnOneBusHoldTheObject)
  set_tests_properties(DxlWorldBusHold.FourFingersOnOneBusHoldTheObject PROPERTIES
                       LABELS "integration;realtime" TIMEOUT 240 RUN_SERIAL TRUE)
  add_test(NAME DxlWorldBusHold.OneServosFaultStopsOnlyItsFinger
           COMMAND palm_dxl_world_bus_hold_tests
                   --gtest_filter=DxlWorldBusHold.OneServosFaultStopsOnlyItsFinger)
  set_tests_properties(DxlWorldBusHold.OneServosFaultStopsOnlyItsFinger PROPERTIES
                       LABELS "integration;realtime" TIMEOUT 240 RUN_SERIAL TRUE)
  add_test(NAME DxlWorldBusHold.AFingerTheBusDoesNotHaveIsRefused
           COMMAND palm_dxl_world_bus_hold_tests
                   --gtest_filter=DxlWorldBusHold.AFingerTheBusDoesNotHaveIsRefused)
  set_tests_properties(DxlWorldBusHold.AFingerTheBusDoesNotHaveIsRefused PROPERTIES
                       LABELS integration TIMEOUT 60)
endif()
