# Style checks over the tree and the commit convention (CONTRIBUTING.md), label `style`.
add_test(NAME style.CommitMsgHook
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/commit_msg_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(style.CommitMsgHook PROPERTIES LABELS "style;unit" TIMEOUT 30)

find_program(PALM_PYFLAKES NAMES pyflakes3 pyflakes)
if(PALM_PYFLAKES)
  add_test(NAME style.Pyflakes
    COMMAND ${PALM_PYFLAKES} deploy bench tests nodes/tools
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(style.Pyflakes PROPERTIES LABELS "style;unit" TIMEOUT 60)
else()
  message(STATUS "palm style: pyflakes3 not found, style.Pyflakes not added")
endif()
