#!/usr/bin/env python3
"""How often this machine stops a process that only sleeps: the floor under any realtime loop.

One process, no DDS, no palm code: it sleeps until the next tick of a fixed period (absolute
deadlines, CLOCK_MONOTONIC), at SCHED_FIFO when the host grants it, and records by how much each
wake-up came late. A wake-up later than --stall (default 45 ms: what makes palm_world restart its
clock at 1 kHz, whose deadline is 50 ms) is a stall of the machine itself: every node of a node set
on it is exposed to the same.

    /usr/bin/python3 bench/stall_probe.py [--seconds 60] [--period 0.001] [--priority 40]

Prints one JSON line: wake-ups, lateness p50/p99/p99.9/max [ms], stalls over the bound and the
wall time they took.
"""
import argparse
import json
import os
import sys
import time


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seconds", type=float, default=60.0)
    p.add_argument("--period", type=float, default=0.001)
    p.add_argument("--priority", type=int, default=40, help="SCHED_FIFO priority, 0: normal scheduler")
    p.add_argument("--stall", type=float, default=0.045, help="lateness counted as a stall [s]")
    a = p.parse_args(argv)
    scheduler = "normal"
    if a.priority > 0:
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(a.priority))
            scheduler = f"SCHED_FIFO {a.priority}"
        except OSError as e:
            scheduler = f"normal (SCHED_FIFO refused: {e.strerror})"
    late = []
    stalls = []
    start = time.monotonic()
    tick = start
    end = start + a.seconds
    while True:
        tick += a.period
        if tick > end:
            break
        now = time.monotonic()
        if tick > now:
            time.sleep(tick - now)
        woke = time.monotonic()
        lateness = woke - tick
        late.append(lateness)
        if lateness > a.stall:
            stalls.append(lateness)
            tick = woke  # restart the schedule, as palm_world does
    late.sort()
    q = lambda f: late[min(len(late) - 1, int(f * len(late)))] * 1e3 if late else None
    print(json.dumps({"stall_probe": {
        "scheduler": scheduler, "seconds": a.seconds, "period_s": a.period, "wakeups": len(late),
        "late_p50_ms": q(0.5), "late_p99_ms": q(0.99), "late_p999_ms": q(0.999),
        "late_max_ms": late[-1] * 1e3 if late else None,
        "stalls_over_ms": a.stall * 1e3, "stalls": len(stalls),
        "stalled_s": round(sum(stalls), 3),
        "load": open("/proc/loadavg").read().split()[:3]}}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
