# palm_run: the in-process runner (flags, wiring, the loop): one process runs world, planner,
# coordinator and fingers of a scenario file, records the run and prints its measures.
add_executable(palm_run main.cc)
target_link_libraries(palm_run PRIVATE palm_control_hand palm_common palm_warnings)

if(BUILD_TESTING)
  add_test(NAME palm_run_help COMMAND palm_run --help)
  add_test(NAME palm_run_bad_scenario COMMAND palm_run --scenario /nonexistent.yaml)
  set_tests_properties(palm_run_bad_scenario PROPERTIES WILL_FAIL TRUE)
  set_tests_properties(palm_run_help palm_run_bad_scenario PROPERTIES LABELS unit)
endif()
