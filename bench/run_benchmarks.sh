#!/usr/bin/env bash
# Runs palm's benchmark suite and writes BENCHMARKS.md (table) and a plot.
#   bash bench/run_benchmarks.sh [BUILD_DIR] [OUT_DIR]
# BUILD_DIR defaults to build/, OUT_DIR to out/bench/ (the JSON of each binary); the plot goes to docs/benchmarks.png.
# Bounded time: each level benchmark runs >= MIN_TIME s (default 0.5) per case, the floor 5000
# round trips per transport (at most 30 s each), the distributed cycle 36 runs of 5 s worth of
# steps (at most 9.5 s of wall time from the first step) each followed by its two chain floors
# (palm_chain_floor per-finger and keyed, 2 s each), and the membership timings (3 cases of 20
# SIGTERM + 20 SIGKILL repetitions, at most 75 s each); the whole suite takes about 17 minutes. CYCLE=0 / MEMBERSHIP=0
# skip the last two.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
out="${2:-$root/out/bench}"
min_time="${MIN_TIME:-0.5}"
mkdir -p "$out"

cmake --build "$build" -j2 --target palm_sim_bench palm_planner_bench palm_coordinator_bench \
  palm_finger_bench palm_floor_bench

run() {  # name binary [args...]
  local name="$1" bin="$2"
  shift 2
  echo "== $name" >&2
  timeout 300 "$bin" --benchmark_format=json --benchmark_out_format=json \
    --benchmark_out="$out/$name.json" "$@" >/dev/null
}
run sim "$build/bin/palm_sim_bench" --benchmark_min_time="$min_time"
run planner "$build/bin/palm_planner_bench" --benchmark_min_time="$min_time"
run coordinator "$build/bin/palm_coordinator_bench" --benchmark_min_time="$min_time"
run finger "$build/bin/palm_finger_bench" --benchmark_min_time="$min_time"
run floor "$build/bin/palm_floor_bench" --round_trips=5000 --max_seconds=30

python="${PALM_PYTHON3:-/usr/bin/python3}"  # Debian's interpreter, as the tests' (CMake's PALM_PYTHON3)
[ -x "$python" ] || python=python3
"$python" "$root/bench/report.py" --json-dir "$out" --markdown "$root/BENCHMARKS.md" \
  --plot "$root/docs/benchmarks.png" --command "bash bench/run_benchmarks.sh"

if [ "${CYCLE:-1}" != "0" ] || [ "${MEMBERSHIP:-1}" != "0" ]; then
  cmake --build "$build" -j2 --target palm_world palm_planner palm_coordinator palm_finger \
    palm_chain_floor palm_membership_probe
fi
# The distributed cycle (the node set in realtime, 36 configurations, each beside its chain floors;
# about 11 minutes); CYCLE=0 skips it.
if [ "${CYCLE:-1}" != "0" ]; then
  "$python" "$root/bench/cycle_bench.py" --build "$build" --markdown "$root/BENCHMARKS.md"
fi
# Discovery and failure timings (join, SIGTERM, SIGKILL; about 3 minutes); MEMBERSHIP=0 skips it.
if [ "${MEMBERSHIP:-1}" != "0" ]; then
  "$python" "$root/bench/membership_bench.py" --build "$build" --markdown "$root/BENCHMARKS.md" \
    --json "$out/membership.json"
fi
