# palm_add_fuzzer(): libFuzzer targets built with clang (Debian's clang-14 and libclang-rt-14-dev),
# next to a main build that may use g++.
#
#   palm_add_fuzzer(NAME <name>
#                   SOURCES <files...>      # the fuzz target (LLVMFuzzerTestOneInput) and the
#                                           # library sources it needs, compiled together
#                   INCLUDES <dirs...>      # include directories
#                   CORPUS <dir>            # seed corpus (committed, read-only)
#                   [DEPENDS <files...>])   # headers to rebuild on (optional)
#
# Builds build/bin/<name> (with tests/fuzz/fuzz_help.cc: `--help` prints a usage text and exits 0)
# with -fsanitize=fuzzer,address,undefined (one clang++
# command via add_custom_command, in the ALL target) and adds a ctest <name> (label `fuzz`) that
# copies the corpus to a scratch directory and runs the fuzzer for PALM_FUZZ_SECONDS (default 20).
# With no clang++ (or no libFuzzer runtime) it prints a message once and adds nothing.

set(PALM_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz ctest runs (-max_total_time)")

function(_palm_fuzz_probe)
  if(DEFINED PALM_FUZZ_CLANGXX_OK)
    return()
  endif()
  find_program(PALM_FUZZ_CLANGXX NAMES clang++-14 clang++)
  set(ok FALSE)
  if(PALM_FUZZ_CLANGXX)
    set(dir ${CMAKE_BINARY_DIR}/palm_fuzz_probe)
    file(MAKE_DIRECTORY ${dir})
    file(WRITE ${dir}/probe.cc
         "#include <cstddef>\n#include <cstdint>\n"
         "extern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n")
    execute_process(COMMAND ${PALM_FUZZ_CLANGXX} -fsanitize=fuzzer,address,undefined
                            ${dir}/probe.cc -o ${dir}/probe
                    RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
    if(rc EQUAL 0)
      set(ok TRUE)
    endif()
  endif()
  if(ok)
    message(STATUS "palm fuzzers: ${PALM_FUZZ_CLANGXX} with libFuzzer")
  else()
    message(STATUS "palm fuzzers: skipped (no clang++ with libFuzzer: install clang-14 "
                   "libclang-rt-14-dev)")
  endif()
  set(PALM_FUZZ_CLANGXX_OK ${ok} CACHE INTERNAL "clang++ builds libFuzzer targets")
endfunction()

function(palm_add_fuzzer)
  cmake_parse_arguments(FZ "" "NAME;CORPUS" "SOURCES;INCLUDES;DEPENDS" ${ARGN})
  if(NOT FZ_NAME OR NOT FZ_SOURCES OR NOT FZ_CORPUS)
    message(FATAL_ERROR "palm_add_fuzzer: NAME, SOURCES and CORPUS are required")
  endif()
  _palm_fuzz_probe()
  if(NOT PALM_FUZZ_CLANGXX_OK)
    return()
  endif()
  # Every target answers --help (tests/fuzz/fuzz_help.cc).
  set(sources ${PROJECT_SOURCE_DIR}/tests/fuzz/fuzz_help.cc)
  foreach(s IN LISTS FZ_SOURCES)
    get_filename_component(abs ${s} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    list(APPEND sources ${abs})
  endforeach()
  set(includes)
  foreach(d IN LISTS FZ_INCLUDES)
    get_filename_component(abs ${d} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
    list(APPEND includes -I${abs})
  endforeach()
  get_filename_component(corpus ${FZ_CORPUS} ABSOLUTE BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR})
  set(out ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${FZ_NAME})  # build/bin, with every other executable
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${PALM_FUZZ_CLANGXX} -std=c++20 -O1 -g -fno-omit-frame-pointer
            -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
            ${includes} ${sources} -o ${out}
    DEPENDS ${sources} ${FZ_DEPENDS}
    COMMENT "Building libFuzzer target ${FZ_NAME} with ${PALM_FUZZ_CLANGXX}"
    VERBATIM)
  add_custom_target(${FZ_NAME}_build ALL DEPENDS ${out})
  add_test(NAME ${FZ_NAME}
           COMMAND ${CMAKE_COMMAND} -DFUZZER=${out} -DCORPUS=${corpus}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/${FZ_NAME}_work
                   -DSECONDS=${PALM_FUZZ_SECONDS} -P ${PALM_FUZZ_RUNNER})
  set_tests_properties(${FZ_NAME} PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

set(PALM_FUZZ_RUNNER ${CMAKE_CURRENT_LIST_DIR}/palm_fuzz_run.cmake)
