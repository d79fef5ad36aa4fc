#!/usr/bin/env bash
# The whole fault matrix (tests/faults/faults.cc) against the realtime node set, RUNS runs per
# fault (default 10; about 15 s a run), written to FAULTS.md at the top of the project. Build first
# (bash deploy/test.sh or cmake --build --preset default). Extra arguments go to palm_faults
# (e.g. --only coordinator).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
table="$(mktemp)"
trap 'rm -f "$table"' EXIT
status=0
build/tests/faults/palm_faults --runs "${RUNS:-10}" --out "$table" "$@" || status=$?
{
  echo "# FAULTS: the fault matrix, measured"
  echo
  echo "\`bash tests/faults/run.sh\` (RUNS=${RUNS:-10} runs per fault) on $(nproc) cores, $(date -u +%Y-%m-%d)."
  echo "Realtime node set, scenario hold_4f (4 fingers holding the object at 200 Hz), Fast DDS"
  echo "fingers, planner and world, a Cyclone coordinator. Each run holds the object 2 s, injects"
  echo "the fault, and measures: the object within 10 mm of its pose for the hold time (2 s) from"
  echo "the fault's start; the world's summary at the end of the run (not dropped); the time from"
  echo "the fault's end until every running finger is commanded again; how many fingers logged a"
  echo "hold or a safe state. Expected: \"held\" (to the end), \"hold time\" (held through the hold"
  echo "time, released after it), \"fingers hold\" (every finger holds on its own)."
  echo
  cat "$table"
} > FAULTS.md
exit "$status"
