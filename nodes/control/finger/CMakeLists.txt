# palm_control_finger: the low level (endpoint force -> joint torques by a bounded Newton method,
# then joint PD). Independent of sim/: the Jacobian is an input.
add_library(palm_control_finger
  src/bounded_newton.cc
  src/finger_controller.cc
  src/joint_pd.cc
)
add_library(palm::finger_control ALIAS palm_control_finger)
target_include_directories(palm_control_finger PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palm_control_finger PUBLIC Eigen3::Eigen PRIVATE palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_finger_control_test
    tests/bounded_newton_test.cc
    tests/finger_controller_test.cc
  )
  target_link_libraries(palm_finger_control_test PRIVATE palm_control_finger GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_finger_control_test PROPERTIES LABELS unit)

  add_executable(palm_finger_bench tests/finger_bench.cc)
  target_link_libraries(palm_finger_bench PRIVATE palm_bench_measure)
  target_link_libraries(palm_finger_bench PRIVATE palm_control_finger benchmark::benchmark palm_common palm_warnings)
  add_test(NAME palm_finger_bench_smoke COMMAND palm_finger_bench --benchmark_min_time=0.01)
  set_tests_properties(palm_finger_bench_smoke PROPERTIES LABELS bench)
endif()
