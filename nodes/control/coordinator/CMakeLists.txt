# palm_control_coordinator: the mid level (contact-force QP, eq. 13; Force-Cost field, eqs. 14-17;
# contact-point choice, Fig. 5; the per-step Coordinator).
add_library(palm_control_coordinator
  src/contact_force_active_set.cc
  src/contact_force_qp.cc
  src/contact_point.cc
  src/coordinator.cc
  src/force_field.cc
  src/workspace.cc
)
add_library(palm::coordinator ALIAS palm_control_coordinator)
target_include_directories(palm_control_coordinator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palm_control_coordinator PUBLIC Eigen3::Eigen NLopt::nlopt palm_sim PRIVATE palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_coordinator_test
    tests/contact_force_qp_test.cc
    tests/coordinator_test.cc
    tests/force_field_test.cc
  )
  target_link_libraries(palm_coordinator_test PRIVATE palm_control_coordinator GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_coordinator_test PROPERTIES LABELS unit)

  # Own binary: it replaces the allocation functions (palm/bench/measure.h) to count them.
  add_executable(palm_coordinator_alloc_test tests/contact_force_qp_alloc_test.cc)
  target_link_libraries(palm_coordinator_alloc_test PRIVATE palm_bench_measure)
  target_link_libraries(palm_coordinator_alloc_test
    PRIVATE palm_control_coordinator benchmark::benchmark GTest::gtest_main palm_common palm_warnings)
  gtest_discover_tests(palm_coordinator_alloc_test PROPERTIES LABELS unit)

  add_executable(palm_coordinator_bench tests/coordinator_bench.cc)
  target_link_libraries(palm_coordinator_bench PRIVATE palm_bench_measure)
  target_link_libraries(palm_coordinator_bench PRIVATE palm_control_coordinator benchmark::benchmark palm_common palm_warnings)
  add_test(NAME palm_coordinator_bench_smoke COMMAND palm_coordinator_bench --benchmark_min_time=0.01)
  set_tests_properties(palm_coordinator_bench_smoke PROPERTIES LABELS bench)
endif()
