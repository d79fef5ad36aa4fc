# DDS-Security of the node set (deploy/security/, issue 16): each vendor secured on its own, the
# cross-vendor pairings as they are, refused identities; multi-process, label integration. The PKI
# is made at test time by deploy/security/make_pki.sh (openssl) into a temporary directory.
add_executable(palm_security_tests security_test.cc)
target_compile_definitions(palm_security_tests PRIVATE PALM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  PALM_RUN_EXE="$<TARGET_FILE:palm_run>")
target_link_libraries(palm_security_tests PRIVATE palm_node_set GTest::gtest_main palm_warnings)
palm_discover_tests(palm_security_tests LABELS integration security TIMEOUT 180 RUN_SERIAL)
