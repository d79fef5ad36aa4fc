# palm_control_hand: the four stages of the hierarchy as message-in/message-out steps (stages.h), the
# scenario description and its YAML loader, the in-process loop and the run recorder/measures.
add_library(palm_control_hand
  src/contact_estimator.cc
  src/coordinator_stage.cc
  src/descriptor.cc
  src/finger_stage.cc
  src/hand_loop.cc
  src/planner_stage.cc
  src/recorder.cc
  src/scenario.cc
  src/world_stage.cc
)
add_library(palm::hand ALIAS palm_control_hand)
target_include_directories(palm_control_hand PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palm_control_hand
  PUBLIC palm_messages palm_sim palm_control_planner palm_control_coordinator palm_control_finger Eigen3::Eigen
  PRIVATE yaml-cpp palm_common palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_hand_test
    tests/scenario_test.cc
    tests/stages_test.cc
    tests/descriptor_test.cc
    tests/contact_estimator_test.cc
  )
  target_link_libraries(palm_hand_test PRIVATE palm_control_hand palm_policy GTest::gtest_main
                                               palm_warnings)
  target_compile_definitions(palm_hand_test PRIVATE
    PALM_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")
  gtest_discover_tests(palm_hand_test PROPERTIES LABELS unit)

  add_executable(palm_experiments_test tests/experiments_test.cc)
  target_link_libraries(palm_experiments_test PRIVATE palm_control_hand GTest::gtest_main palm_warnings)
  target_compile_definitions(palm_experiments_test PRIVATE
    PALM_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/deploy/scenarios")
  gtest_discover_tests(palm_experiments_test PROPERTIES LABELS scenario DISCOVERY_TIMEOUT 30)
endif()
