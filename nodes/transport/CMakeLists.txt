# The transport seam: palm's message types and one participant/reader/writer interface over Fast DDS,
# Cyclone DDS and an in-memory bus.
add_library(palm_transport STATIC
  src/participant.cc
  src/qos_profile.cc
  src/fastdds_participant.cc
  src/cyclone_participant.cc
  src/inmemory_participant.cc
  src/security.cc)
target_include_directories(palm_transport PUBLIC include PRIVATE src)
# The nodes find palm's shared files in share/palm of their prefix (FindShareDir): in the build
# tree that is build/share/palm, a link to the source's deploy/ (installed: <prefix>/share/palm).
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/share)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/deploy ${PROJECT_BINARY_DIR}/share/palm SYMBOLIC)
target_link_libraries(palm_transport
  PRIVATE palm_idl_fastdds palm_idl_cyclone tinyxml2::tinyxml2 OpenSSL::Crypto ${CMAKE_DL_LIBS} palm_warnings
  PUBLIC palm_messages Threads::Threads)

if(BUILD_TESTING)
  add_executable(palm_transport_tests
    tests/messages_test.cc
    tests/qos_profile_test.cc
    tests/inmemory_test.cc
    tests/cdr_test.cc
    tests/share_dir_test.cc)
  target_include_directories(palm_transport_tests PRIVATE src)
  target_compile_definitions(palm_transport_tests PRIVATE
    PALM_TEST_DEPLOY_DIR="${PROJECT_SOURCE_DIR}/deploy")
  target_link_libraries(palm_transport_tests PRIVATE palm_transport GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_transport_tests PROPERTIES LABELS unit)
  # Fast DDS statistics writers announced on 127.0.0.1 (a domain of the test's own).
  add_executable(palm_transport_statistics_tests tests/statistics_test.cc)
  target_link_libraries(palm_transport_statistics_tests PRIVATE palm_transport fastrtps
                        GTest::gtest_main palm_warnings)
  gtest_discover_tests(palm_transport_statistics_tests PROPERTIES LABELS integration TIMEOUT 60)
endif()
