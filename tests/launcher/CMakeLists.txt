# The launcher and the bench scripts' process control (deploy/palm_proc.py, deploy/palm_launch.py),
# tested with Debian's python3 (PALM_PYTHON3): palm_proc with dummy children (unit), and the
# launcher interrupted by SIGINT during a realtime run of the built node executables (integration,
# realtime).
add_test(NAME launcher.PalmProc
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/palm_proc_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(launcher.PalmProc PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME launcher.SigintStopsWorldFirst
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/launcher_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          LauncherTest)
set_tests_properties(launcher.SigintStopsWorldFirst PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 180)
# --network shm: two runs on one domain, a finger SIGKILLed in each: nothing left in /dev/shm.
add_test(NAME launcher.SharedMemoryKilledNodeLeavesNothing
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/launcher_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          SharedMemoryTest)
set_tests_properties(launcher.SharedMemoryKilledNodeLeavesNothing PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 180)
# The realtime rotation with every finger on an emulated ModBot board (palm_launch.py --hil).
add_test(NAME launcher.HilRotation
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/hil_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(launcher.HilRotation PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 300)
# palm_monitor (Cyclone) on a realtime node set (Fast DDS): every stream, every finger's partition,
# the owners of the hot-standby streams, the fingers and the nodes' health.
add_test(NAME launcher.MonitorReportsStreamsFingersAndOwners
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/monitor_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          Monitor)
set_tests_properties(launcher.MonitorReportsStreamsFingersAndOwners PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 180)
# palm_monitor --json on the same node set: each finger's latency and rate per stream, and a finger
# stopped mid-run marked gone with no owner of its commands listed.
add_test(NAME launcher.MonitorJsonLatencyAndGone
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/monitor_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          MonitorJson)
set_tests_properties(launcher.MonitorJsonLatencyAndGone PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 240)
# Each finger's streams at the nodes that read them: Fast DDS's statistics latencies of nodes run
# with --statistics beside the nodes' own reports (NodeDiagnostics.stream_*); the same reports from
# Cyclone nodes.
add_test(NAME launcher.MonitorStatisticsAndNodeReports
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/monitor_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          MonitorStatistics)
set_tests_properties(launcher.MonitorStatisticsAndNodeReports PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 420)
# The demo's scenario through the launcher: a run that went well prints no error line and draws its
# figures; a Ctrl-C (SIGINT to the launcher's group) exits 0 after a clean stop and still draws them.
add_test(NAME launcher.CleanRunAndCtrlC
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/clean_run_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(launcher.CleanRunAndCtrlC PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 300)
