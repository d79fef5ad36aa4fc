# palm_record's MCAP files read by the official MCAP library (Node.js, @mcap/core installed by
# deploy/install-deps.sh with npm ci in this folder): a recorded realtime run, and a recorder killed
# mid-run.
add_test(NAME mcap.RecordedRunReadsWithTheOfficialReader
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/record_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(mcap.RecordedRunReadsWithTheOfficialReader PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 300 SKIP_RETURN_CODE 77)

# A lockstep recording's coordinator inputs stepped by palm_replay into a live coordinator: its
# commands equal the recorded ones bit for bit (stamp aside), checked by palm_replay and by the
# official reader; a coordinator with other gains differs.
add_test(NAME mcap.LockstepReplayReproducesCommands
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/lockstep_replay_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(mcap.LockstepReplayReproducesCommands PROPERTIES
  LABELS "integration" RUN_SERIAL TRUE TIMEOUT 400 SKIP_RETURN_CODE 77)

# palm_foxglove during a realtime run (palm_launch.py --foxglove 0), seen by @foxglove/ws-protocol's
# client: the channels and schemas, status errors for bad requests, object states and scenes equal
# to the world's CSV, unsubscribe, bad handshakes and frames refused.
add_test(NAME mcap.FoxgloveLiveViewMatchesTheRun
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/foxglove_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(mcap.FoxgloveLiveViewMatchesTheRun PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 300 SKIP_RETURN_CODE 77)

# palm_plot.py from an MCAP recording and from the world's CSV of the same lockstep run: the same
# series, the figures drawn from both.
add_test(NAME mcap.PlotFromMcapEqualsCsv
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(mcap.PlotFromMcapEqualsCsv PROPERTIES
  LABELS "integration" RUN_SERIAL TRUE TIMEOUT 300 SKIP_RETURN_CODE 77)

# A Foxglove client that subscribes late (@foxglove/ws-protocol): the latched descriptors and
# diagnostics come first (a departed finger's forgotten), the "time" capability follows the world's
# clock in a live run and the recording's in a replay (palm_launch.py --replay --foxglove).
add_test(NAME mcap.FoxgloveLateClientGetsLatchedAndTime
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/foxglove_late_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(mcap.FoxgloveLateClientGetsLatchedAndTime PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 300 SKIP_RETURN_CODE 77)

# A recording's origin (MCAP metadata: version, commit, scenario attached, each node's flags, host
# and vendor, the fingers seen), read by nodes/tools/plot/palm_mcap.py with every message decoded, by
# palm_replay --info and palm_plot.py; a copy cut short keeps its metadata.
add_test(NAME mcap.RecordingStatesItsOrigin
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/origin_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(mcap.RecordingStatesItsOrigin PROPERTIES
  LABELS "integration" RUN_SERIAL TRUE TIMEOUT 300 SKIP_RETURN_CODE 77)

# palm's page (palm_foxglove's GET /) in headless Chromium (Debian's chromium, playwright-core), the
# run driven by what the page shows: plain HTTP answers, the page connects, draws the fingers, adds
# one that joins; a screenshot has each finger's mode colour at its projected endpoint; a frozen
# finger's misses and deadline alarm; one that leaves marked gone.
add_test(NAME mcap.PageDrawsTheHandLive
  COMMAND ${PALM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/page_test.py ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(mcap.PageDrawsTheHandLive PROPERTIES
  LABELS "integration;realtime" RUN_SERIAL TRUE TIMEOUT 300 SKIP_RETURN_CODE 77)
