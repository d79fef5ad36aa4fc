# palm_faults: the fault matrix against a realtime node set (FAULTS.md); its short subset runs in
# the default suite (labels integration and realtime), the whole matrix with tests/faults/run.sh.
add_executable(palm_faults faults.cc)
target_compile_definitions(palm_faults PRIVATE PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(palm_faults PRIVATE palm_node_set palm_common palm_warnings)
add_test(NAME faults.ShortSubset COMMAND palm_faults --runs 1 --subset short)
set_tests_properties(faults.ShortSubset PROPERTIES LABELS "integration;realtime;faults" TIMEOUT 300
  RUN_SERIAL TRUE)
