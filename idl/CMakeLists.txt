# palm's topic types: palm_messages, their plain C++ mirror (messages/, no DDS), and the IDL compiled
# at build time for both DDS vendors into the build tree only.
#   palm_idl_fastdds : fastddsgen -typeobject (C++ classes, PubSubTypes, TypeObject for monitoring tools)
#   palm_idl_cyclone : idlc (C structs and topic descriptors)
add_subdirectory(messages)
if(NOT PALM_WITH_DDS)
  return()
endif()

set(PALM_IDL_FILES ${CMAKE_CURRENT_SOURCE_DIR}/palm.idl)

set(_fast_dir ${CMAKE_CURRENT_BINARY_DIR}/fastdds)
set(_fast_outputs
    ${_fast_dir}/palm.cxx ${_fast_dir}/palm.h
    ${_fast_dir}/palmPubSubTypes.cxx ${_fast_dir}/palmPubSubTypes.h
    ${_fast_dir}/palmTypeObject.cxx ${_fast_dir}/palmTypeObject.h)
add_custom_command(
  OUTPUT ${_fast_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_fast_dir}
  COMMAND ${FASTDDSGEN} -typeobject -replace -d ${_fast_dir} ${PALM_IDL_FILES}
  DEPENDS ${PALM_IDL_FILES}
  COMMENT "fastddsgen: palm.idl"
  VERBATIM)
add_library(palm_idl_fastdds STATIC ${_fast_outputs})
# Include as "fastdds/palmPubSubTypes.h" and "cyclone/palm.h": both vendors generate a palm.h.
target_include_directories(palm_idl_fastdds SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(palm_idl_fastdds PUBLIC fastrtps fastcdr)
set_target_properties(palm_idl_fastdds PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(_cyc_dir ${CMAKE_CURRENT_BINARY_DIR}/cyclone)
set(_cyc_outputs ${_cyc_dir}/palm.c ${_cyc_dir}/palm.h)
add_custom_command(
  OUTPUT ${_cyc_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${_cyc_dir}
  COMMAND ${CMAKE_COMMAND} -E chdir ${_cyc_dir} ${IDLC} ${PALM_IDL_FILES}
  DEPENDS ${PALM_IDL_FILES}
  COMMENT "idlc: palm.idl"
  VERBATIM)
add_library(palm_idl_cyclone STATIC ${_cyc_outputs})
target_include_directories(palm_idl_cyclone SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(palm_idl_cyclone PUBLIC CycloneDDS::ddsc)
set_target_properties(palm_idl_cyclone PROPERTIES POSITION_INDEPENDENT_CODE ON)
