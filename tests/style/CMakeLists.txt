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

# Every relative link of README.md, CONTRIBUTING.md, FAULTS.md, BENCHMARKS.md and docs/ resolves.
if(PALM_PYTHON3)
  add_test(NAME style.DocLinks
    COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_links.py ${PROJECT_SOURCE_DIR})
  set_tests_properties(style.DocLinks PROPERTIES LABELS "style;unit" TIMEOUT 30)
  # The check itself: a fixture with one broken link among good ones, links in code, an anchor.
  add_test(NAME style.DocLinksFindsABrokenLink
    COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_links.py
            ${CMAKE_CURRENT_SOURCE_DIR}/links_fixture)
  set_tests_properties(style.DocLinksFindsABrokenLink PROPERTIES LABELS "style;unit" TIMEOUT 30
    PASS_REGULAR_EXPRESSION "README.md:4: missing.md#part\ncheck_links: 2 documents, 1 broken links")
endif()

# The README shows the live views: the page's picture, palm_monitor's excerpt (in docs/monitor.txt),
# the Foxglove layout and how to open it.
if(PALM_PYTHON3)
  add_test(NAME style.ReadmeShowsTheLiveViews
    COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_live_views.py ${PROJECT_SOURCE_DIR})
  set_tests_properties(style.ReadmeShowsTheLiveViews PROPERTIES LABELS "style;unit" TIMEOUT 30)
endif()

add_test(NAME style.NoRunCountsInTheDocs
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_no_run_counts.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(style.NoRunCountsInTheDocs PROPERTIES LABELS "style;unit" TIMEOUT 30)


# Every C++ file is formatted as .clang-format says (clang-format-14, from deploy/install-deps.sh).
find_program(PALM_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(PALM_CLANG_FORMAT)
  add_test(NAME style.ClangFormat
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR} ${PALM_CLANG_FORMAT})
  set_tests_properties(style.ClangFormat PROPERTIES LABELS "style;unit" TIMEOUT 120)
  # The check itself: a fixture with one unformatted file beside a formatted one.
  add_test(NAME style.ClangFormatFindsAnUnformattedFile
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh
            ${CMAKE_CURRENT_SOURCE_DIR}/format_fixture ${PALM_CLANG_FORMAT})
  set_tests_properties(style.ClangFormatFindsAnUnformattedFile PROPERTIES LABELS "style;unit"
    TIMEOUT 30 PASS_REGULAR_EXPRESSION "^./bad.cc\ncheck_format: 2 files, 1 not formatted")
else()
  message(STATUS "palm style: clang-format not found, style.ClangFormat not added")
endif()
