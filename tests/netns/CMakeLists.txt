# Multi-host tests on hosts emulated by network namespaces the test creates (needs root; skipped
# with exit code 77 otherwise).
add_test(NAME netns.TwoHostsLockstepEqualsInProcess
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/two_hosts_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(netns.TwoHostsLockstepEqualsInProcess PROPERTIES
  LABELS "netns;integration" RUN_SERIAL TRUE TIMEOUT 180 SKIP_RETURN_CODE 77
  ENVIRONMENT "PALM_PYTHON3=${PALM_PYTHON3}")
add_test(NAME netns.LauncherTwoHostsRealtime
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/launcher_two_hosts_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(netns.LauncherTwoHostsRealtime PROPERTIES
  LABELS "netns;integration" RUN_SERIAL TRUE TIMEOUT 180 SKIP_RETURN_CODE 77
  ENVIRONMENT "PALM_PYTHON3=${PALM_PYTHON3}")
add_test(NAME netns.FingerHostCutOffHoldsReleasesAndRejoins
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_down_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} 3)
set_tests_properties(netns.FingerHostCutOffHoldsReleasesAndRejoins PROPERTIES
  LABELS "netns;integration;realtime" RUN_SERIAL TRUE TIMEOUT 180 SKIP_RETURN_CODE 77
  ENVIRONMENT "PALM_PYTHON3=${PALM_PYTHON3}")
# Discovery without multicast: the links' multicast off; unicast peers from the deployment file,
# Fast DDS and Cyclone mixed on both hosts (and a control: multicast discovery does not cross); a
# Fast DDS-only set through the Discovery Server, which a Cyclone node cannot join.
add_test(NAME netns.UnicastMixedHoldsWithoutMulticast
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/unicast_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(netns.UnicastMixedHoldsWithoutMulticast PROPERTIES
  LABELS "netns;integration" RUN_SERIAL TRUE TIMEOUT 240 SKIP_RETURN_CODE 77
  ENVIRONMENT "PALM_PYTHON3=${PALM_PYTHON3}")
