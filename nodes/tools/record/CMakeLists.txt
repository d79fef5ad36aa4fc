# palm_tools_record: an MCAP writer (no DDS); palm_record: the node that records every palm topic of a
# domain into MCAP (omgidl schemas from idl/palm.idl, cdr messages); palm_replay: a recording
# published into a domain again.
find_package(ZLIB REQUIRED)
find_library(PALM_ZSTD_LIBRARY zstd REQUIRED)
find_path(PALM_ZSTD_INCLUDE zstd.h REQUIRED)

# The IDL text, embedded as the MCAP schemas' data (regenerated when idl/palm.idl changes).
set(PALM_IDL_TEXT_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/palm/record/idl_text.h)
add_custom_command(
  OUTPUT ${PALM_IDL_TEXT_HEADER}
  COMMAND ${CMAKE_COMMAND} -DIDL=${PROJECT_SOURCE_DIR}/idl/palm.idl -DOUT=${PALM_IDL_TEXT_HEADER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/idl/palm.idl ${CMAKE_CURRENT_SOURCE_DIR}/embed_idl.cmake
  COMMENT "Embedding idl/palm.idl for the MCAP schemas")
add_custom_target(palm_idl_text DEPENDS ${PALM_IDL_TEXT_HEADER})

# palm's version and commit, regenerated at every build (the file changes when the commit does).
set(PALM_VERSION_SOURCE ${CMAKE_CURRENT_BINARY_DIR}/generated/palm_version.cc)
add_custom_target(palm_version_source
  BYPRODUCTS ${PALM_VERSION_SOURCE}
  COMMAND ${CMAKE_COMMAND} -DVERSION=${PROJECT_VERSION} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${PALM_VERSION_SOURCE}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  COMMENT "palm's version and commit")
add_library(palm_version STATIC ${PALM_VERSION_SOURCE})
target_include_directories(palm_version PUBLIC include)
add_dependencies(palm_version palm_version_source)

add_library(palm_tools_record STATIC src/mcap_writer.cc src/mcap_reader.cc)
target_include_directories(palm_tools_record PUBLIC include ${CMAKE_CURRENT_BINARY_DIR}/generated
                           PRIVATE ${PALM_ZSTD_INCLUDE})
target_link_libraries(palm_tools_record PRIVATE ZLIB::ZLIB ${PALM_ZSTD_LIBRARY} palm_warnings)
add_dependencies(palm_tools_record palm_idl_text)

if(PALM_WITH_DDS)
  add_executable(palm_record record_node.cc)
  target_link_libraries(palm_record PRIVATE palm_tools_record palm_version palm_control_hand palm_transport
                        palm_common palm_runtime palm_warnings)
  add_executable(palm_replay replay_node.cc)
  target_link_libraries(palm_replay PRIVATE palm_tools_record palm_transport palm_common palm_warnings)
endif()

if(BUILD_TESTING)
  add_executable(palm_mcap_tests tests/mcap_writer_test.cc tests/mcap_reader_test.cc)
  target_link_libraries(palm_mcap_tests PRIVATE palm_tools_record palm_messages ZLIB::ZLIB
                        ${PALM_ZSTD_LIBRARY} GTest::gtest_main palm_warnings)
  target_include_directories(palm_mcap_tests PRIVATE ${PALM_ZSTD_INCLUDE})
  gtest_discover_tests(palm_mcap_tests PROPERTIES LABELS unit)
endif()
