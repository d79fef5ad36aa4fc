# Installation and operation: `cmake --install` into a fresh prefix (the installed node set holds
# outside the source tree, find_package(palm), systemd-analyze verify), the Debian package built by
# CPack and unpacked into a scratch root (its node set holds), and the start-up report of a node
# set that does not come up.
add_test(NAME install.PrefixHoldsConsumerAndUnits
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install.PrefixHoldsConsumerAndUnits PROPERTIES
  LABELS "install;integration" RUN_SERIAL TRUE TIMEOUT 300
  ENVIRONMENT "PALM_PYTHON3=${PALM_PYTHON3}")
add_test(NAME install.DebianPackageHolds
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install.DebianPackageHolds PROPERTIES
  LABELS "install;integration" RUN_SERIAL TRUE TIMEOUT 300
  ENVIRONMENT "PALM_PYTHON3=${PALM_PYTHON3}")
add_test(NAME install.StartupReportNamesWhatIsMissing
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/startup_report_test.py ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR})
set_tests_properties(install.StartupReportNamesWhatIsMissing PROPERTIES
  LABELS "install;integration" TIMEOUT 120)
# --help of every installed executable (cmake --install --component runtime into a fresh prefix):
# exit 0 within a bound, a usage line naming the program, every flag listed with a description.
add_test(NAME install.EveryExecutableAnswersHelp
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/help_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install.EveryExecutableAnswersHelp PROPERTIES LABELS "install;integration" TIMEOUT 300)
# --help of every executable of build/bin (tests, benchmarks, fuzzers and test helpers too): exit 0
# within a bound, GoogleTest's or Google Benchmark's help from those named so, palm's usage from
# every other one.
add_test(NAME install.EveryBuiltExecutableAnswersHelp
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/help_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} --built)
set_tests_properties(install.EveryBuiltExecutableAnswersHelp PROPERTIES LABELS "integration" TIMEOUT 600)
