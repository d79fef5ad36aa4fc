# palm_discover_tests(<target> [LABELS <label>...] [TIMEOUT <s>] [RUN_SERIAL])
#
# gtest_discover_tests with test properties that may be lists. gtest_discover_tests's PROPERTIES
# flattens a list value into separate arguments (LABELS "integration;realtime" becomes the label
# integration and the properties realtime=TIMEOUT, 180=RUN_SERIAL: the tests lose their timeout
# and run beside others). Here the discovered test list is kept (TEST_LIST) and a CTest script
# included after the discovery sets the properties on every test in it, lists intact.
function(palm_discover_tests target)
  cmake_parse_arguments(PARSE_ARGV 1 arg "RUN_SERIAL" "TIMEOUT" "LABELS")
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "palm_discover_tests: unknown arguments ${arg_UNPARSED_ARGUMENTS}")
  endif()
  set(list_var "${target}_discovered_tests")
  gtest_discover_tests(${target} TEST_LIST ${list_var})
  set(props "")
  if(arg_LABELS)
    list(JOIN arg_LABELS ";" labels)
    string(APPEND props " LABELS \"${labels}\"")
  endif()
  if(arg_TIMEOUT)
    string(APPEND props " TIMEOUT ${arg_TIMEOUT}")
  endif()
  if(arg_RUN_SERIAL)
    string(APPEND props " RUN_SERIAL TRUE")
  endif()
  if(props STREQUAL "")
    return()
  endif()
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${target}_properties.cmake")
  file(GENERATE OUTPUT "${script}" CONTENT
       "if(${list_var})\n  set_tests_properties(\${${list_var}} PROPERTIES${props})\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
endfunction()
