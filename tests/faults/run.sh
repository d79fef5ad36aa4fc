#!/usr/bin/env bash
# The whole fault matrix (tests/faults/faults.cc) against the realtime node set, RUNS runs per
# fault (default 10; about 15 s a run), written to FAULTS.md at the top of the project. Build first
# (bash deploy/test.sh or cmake --build --preset default). Extra arguments go to palm_faults
# (e.g. --only coordinator).
set -euo pipefail
python="${PALM_PYTHON3:-/usr/bin/python3}"  # Debian's interpreter, as the tests' (CMake's PALM_PYTHON3)
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
table="$(mktemp)"
trap 'rm -f "$table"' EXIT
status=0
build/bin/palm_faults --runs "${RUNS:-10}" --out "$table" "$@" || status=$?

# A finger host's link down (tests/netns/link_down_test.sh: two network namespaces, finger 3 on
# rig-b on Cyclone, the rest on rig-a on Fast DDS), RUNS runs per duration; needs root. "Held to
# the end" counts runs whose every check passed (the finger held while cut off, released after
# the hold time when the cut was longer, was commanded again within 1 s, the object held);
# the recovery column is the time from the link's return to finger 3's first command. LINK_DOWN=0
# leaves them out.
if [ "${LINK_DOWN:-1}" = 1 ] && [ "$(id -u)" -eq 0 ] && command -v ip > /dev/null; then
  for down in 0.5 3; do
    held=0 holding=0 rejoins=()
    for _ in $(seq "${RUNS:-10}"); do
      log="$(mktemp)"
      if bash tests/netns/link_down_test.sh build . "$down" > "$log" 2>&1; then
        held=$((held + 1))
      else
        status=1
      fi
      grep -q "finger 3 holding" "$log" && holding=$((holding + 1))
      r=$(sed -n 's/.*commanded again \([0-9.]*\) s after.*/\1/p' "$log" | head -n 1)
      [ -n "$r" ] && rejoins+=("$r")
      echo "link down $down s: $(grep -E 'holding|commanded again|held to the end|rejoined after' "$log" | tr '\n' ' ')"
      rm -f "$log"
    done
    recovery="—"
    if [ "${#rejoins[@]}" -gt 0 ]; then
      recovery=$(printf '%s\n' "${rejoins[@]}" | sort -g |
        awk '{ v[NR] = $1 } END { printf "%.2f / %.2f", v[int(NR / 2) + 1], v[NR] }')
    fi
    printf '| finger 3'"'"'s host link down %s s (netns, Cyclone finger) | held | %s | — | %s | %s | %s | 0.0 |\n' \
      "$down" "${RUNS:-10}" "$held" "$recovery" \
      "$(awk -v h="$holding" -v n="${RUNS:-10}" 'BEGIN { printf "%.1f", h / n }')" >> "$table"
  done
fi
# The README demo (demo_rotation: realtime, 3 fingers rotating the object, a fourth joining and
# one leaving) with two CPU-bound programs beside it, DEMO_RUNS runs (default 20). The hogs run on
# the normal scheduler and are ended by PID after each run.
demo_held=0
demo_runs="${DEMO_RUNS:-20}"
if [ "$demo_runs" -gt 0 ]; then
  for i in $(seq "$demo_runs"); do
    hogs=()
    for _ in 1 2; do
      sh -c 'while :; do :; done' & hogs+=($!)
    done
    log="$(mktemp)"
    "$python" deploy/palm_launch.py --scenario deploy/scenarios/demo_rotation.yaml \
      --clock realtime --domain $((150 + i % 50)) --timeout 120 > "$log" 2>&1 || true
    kill -KILL "${hogs[@]}" 2> /dev/null || true
    wait "${hogs[@]}" 2> /dev/null || true
    if grep -q '"dropped":false' "$log"; then demo_held=$((demo_held + 1)); else status=1; fi
    echo "demo with two CPU hogs, run $i: $(grep -o '"dropped":[a-z]*' "$log" | tail -n 1)"
    rm -f "$log"
  done
  printf '| the README demo with two CPU hogs beside it | held | %s | — | %s | — | — | — |\n' \
    "$demo_runs" "$demo_held" >> "$table"
fi
{
  echo "# FAULTS: the fault matrix, measured"
  echo
  commit="$(git -C "$root" rev-parse --short HEAD 2> /dev/null || echo unknown)"
  echo "\`bash tests/faults/run.sh\` (RUNS=${RUNS:-10} runs per fault) on $(nproc) cores, $(date -u +%Y-%m-%d), commit $commit."
  echo "Realtime node set, scenario hold_4f (4 fingers holding the object at 200 Hz), Fast DDS"
  echo "fingers, planner and world, a Cyclone coordinator. Each run holds the object 2 s, injects"
  echo "the fault, and measures: the object within 10 mm of its pose for the hold time (2 s) from"
  echo "the fault's start; the world's summary at the end of the run (not dropped); the time from"
  echo "the fault's end until every running finger is commanded again; how many fingers logged a"
  echo "hold or a safe state. Expected: \"held\" (to the end), \"hold time\" (held through the hold"
  echo "time, released after it), \"fingers hold\" (every finger holds on its own). The link-down"
  echo "rows come from tests/netns/link_down_test.sh (see tests/faults/run.sh): their recovery is the"
  echo "time from the link's return to the cut-off finger's first command, and their holding column"
  echo "counts the cut-off finger alone. The host rows run hold_6f (6 fingers): fingers 1, 3 and 5 in"
  echo "one finger host process (palm_finger --id 1,3,5), fingers 0, 2 and 4 in processes of their own."
  echo
  cat "$table"
} > FAULTS.md
exit "$status"
