# palm_sim: physical models (object shape, ModBot linkage) and the simulated world. No DDS; it
# knows palm's message types only to read a finger descriptor's linkage (linkage_of_descriptor.h).
add_library(palm_sim STATIC
  src/periodic_spline.cc
  src/object_shape.cc
  src/linkage.cc
  src/world.cc
)
target_include_directories(palm_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(palm_sim PUBLIC Eigen3::Eigen palm_messages PRIVATE palm_warnings)

if(BUILD_TESTING)
  add_executable(palm_sim_tests
    tests/object_shape_test.cc
    tests/linkage_test.cc
    tests/world_test.cc
    tests/world_alloc_test.cc
  )
  # palm/bench/measure.h replaces the allocation functions of this binary to count them.
  target_link_libraries(palm_sim_tests PRIVATE palm_bench_measure)
  target_link_libraries(palm_sim_tests PRIVATE palm_sim GTest::gtest GTest::gtest_main benchmark::benchmark
    palm_common palm_warnings)
  gtest_discover_tests(palm_sim_tests PROPERTIES LABELS unit)

  add_executable(palm_sim_bench bench/world_bench.cc)
  target_link_libraries(palm_sim_bench PRIVATE palm_bench_measure)
  target_include_directories(palm_sim_bench PRIVATE tests)
  target_link_libraries(palm_sim_bench PRIVATE palm_sim benchmark::benchmark palm_common palm_warnings)
  add_test(NAME palm_sim_bench_smoke COMMAND palm_sim_bench --benchmark_min_time=0.01)
  set_tests_properties(palm_sim_bench_smoke PROPERTIES LABELS bench)
endif()
