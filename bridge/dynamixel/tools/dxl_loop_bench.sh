#!/usr/bin/env bash
# Loop time of one sync write + sync read for two servos (the DYNAMIXEL finger's cycle) against
# palm_dxl_emulator at 1, 2 and 4 Mbaud of modelled wire time: N cycles back to back per baud;
# prints the modelled wire time and the loop time (median, p99, max) and what palm adds beyond it.
#   bash bridge/dynamixel/tools/dxl_loop_bench.sh [BUILD_DIR] [N]
set -euo pipefail
build=${1:-build}
n=${2:-3000}
emu=$build/bin/palm_dxl_emulator
probe=$build/bin/palm_dxl_probe
work=$(mktemp -d)
for baud in 1000000 2000000 4000000; do
  "$emu" --ids 1,2 --baud "$baud" > "$work/emu.out" 2> "$work/emu.err" &
  pid=$!
  for _ in $(seq 100); do grep -q '^PTY ' "$work/emu.out" && break; sleep 0.05; done
  pty=$(awk '/^PTY /{print $2}' "$work/emu.out")
  line=$("$probe" --port "$pty" --baud "$baud" --margin-us 20000 --bench "$n" 2> "$work/probe.err" || true)
  kill "$pid"; wait "$pid" 2>/dev/null || true
  echo "$line" | awk '{ printf "%8d baud: wire %6.1f us  loop median %7.1f us (palm adds %6.1f)  p99 %7.1f us (adds %7.1f)  max %8.1f us  misses %s of %s\n", $2, $6, $8, $8-$6, $10, $10-$6, $12, $14, $4 }'
done
rm -rf "$work"
