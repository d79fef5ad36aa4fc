# palm_control_planner: the high level (PD, eq. 12, and iLQG MPC on the planar object model).
add_library(palm_control_planner
  src/ilqg_planner.cc
  src/object_model.cc
  src/pd_planner.cc
  src/types.cc
)
add_library(palm::planner ALIAS palm_control_planner)
target_include_directories(palm_control_planner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palm_control_planner PUBLIC Eigen3::Eigen PRIVATE palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_planner_test
    tests/ilqg_test.cc
    tests/object_model_test.cc
    tests/pd_planner_test.cc
    tests/ilqg_planner_test.cc
  )
  # palm/bench/measure.h replaces the allocation functions of this binary to count them.
  target_link_libraries(palm_planner_test PRIVATE palm_bench_measure)
  target_link_libraries(palm_planner_test PRIVATE palm_control_planner GTest::gtest_main benchmark::benchmark
    palm_common palm_warnings)
  gtest_discover_tests(palm_planner_test PROPERTIES LABELS unit)

  add_executable(palm_planner_bench tests/planner_bench.cc)
  target_link_libraries(palm_planner_bench PRIVATE palm_bench_measure)
  target_link_libraries(palm_planner_bench PRIVATE palm_control_planner benchmark::benchmark palm_common palm_warnings)
  add_test(NAME palm_planner_bench_smoke COMMAND palm_planner_bench --benchmark_min_time=0.01)
  set_tests_properties(palm_planner_bench_smoke PROPERTIES LABELS bench)
endif()
