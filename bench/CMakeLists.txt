# palm's benchmark suite: the transport floor (palm_floor_bench) and the runner
# (run_benchmarks.sh, report.py). The per-level benchmarks live beside their code
# (sim/bench, nodes/*/tests/*_bench.cc) and share include/palm/bench/measure.h.

# palm/bench/measure.h (one call timed at a time, its heap allocations counted): linked by the
# per-level benchmarks and allocation tests, which are built with or without DDS.
add_library(palm_bench_measure INTERFACE)
target_include_directories(palm_bench_measure INTERFACE include)
target_link_libraries(palm_bench_measure INTERFACE palm_common benchmark::benchmark)
if(NOT PALM_WITH_DDS)
  return()
endif()

add_executable(palm_floor_bench floor_bench.cc)
target_include_directories(palm_floor_bench PRIVATE include)
target_link_libraries(palm_floor_bench PRIVATE palm_transport palm_common benchmark::benchmark palm_warnings)
# Smoke: plain UDP only, 200 round trips (well under 2 s).
add_test(NAME palm_floor_bench_smoke
         COMMAND palm_floor_bench --benchmark_filter=BM_FloorUdp --round_trips=200 --max_seconds=2)
set_tests_properties(palm_floor_bench_smoke PROPERTIES LABELS bench TIMEOUT 10)

# The chain floor: the node set's chain of hops (world, planner, coordinator, N fingers as
# processes) with no computation, over UDP or bare DDS; bench/cycle_bench.py runs it beside each
# node-set configuration.
add_executable(palm_chain_floor chain_floor.cc)
target_include_directories(palm_chain_floor PRIVATE include)
target_link_libraries(palm_chain_floor PRIVATE palm_transport palm_common palm_warnings)
add_test(NAME palm_chain_floor_smoke
         COMMAND palm_chain_floor --transport udp --fingers 3 --rate 200 --seconds 0.5)
set_tests_properties(palm_chain_floor_smoke PROPERTIES LABELS bench TIMEOUT 30)

# The membership probe: bench/membership_bench.py's observer of the coordinator's commands.
add_executable(palm_membership_probe membership_probe.cc)
target_include_directories(palm_membership_probe PRIVATE include)
target_link_libraries(palm_membership_probe PRIVATE palm_transport palm_common palm_warnings)
