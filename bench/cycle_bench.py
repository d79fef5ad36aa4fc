#!/usr/bin/python3
"""The distributed cycle: palm's node set in realtime, measured by palm_world.

For each configuration (rate x fingers x vendor mix x reliability) it runs the node set of a
hold scenario with that many fingers for a bounded time on 127.0.0.1 (a domain id of its own),
reads the world's timing line (cycle = the world's state of step k out to every live finger's
torques of step k in: four hops, planner and coordinator and fingers computing), and writes a
table into BENCHMARKS.md between the markers below (replacing the previous one).

    /usr/bin/python3 bench/cycle_bench.py [--build build] [--seconds 8] [--quick]
"""

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BEGIN, END = "<!-- cycle:begin -->", "<!-- cycle:end -->"


def scenario(count, time_step, tmp):
    with open(os.path.join(ROOT, "deploy/scenarios/hold_4f.yaml")) as f:
        text = f.read()
    text = re.sub(r"(?m)^  count: 4$", f"  count: {count}", text)
    text = re.sub(r"(?m)^time_step: 0.005$", f"time_step: {time_step}", text)
    text = re.sub(r"(?m)^name: hold_4f$", f"name: cycle_{count}f", text)
    path = os.path.join(tmp, f"cycle_{count}f_{time_step}.yaml")
    with open(path, "w") as f:
        f.write(text)
    return path


def run(build, config, count, period, mix, best_effort, seconds, domain, tmp):
    exe = lambda d, n: os.path.join(build, "nodes", d, n)
    vendor = lambda i: mix if mix != "mixed" else ("fastdds" if i % 2 == 0 else "cyclone")
    common = ["--config", config, "--domain", str(domain), "--clock", "realtime",
              "--best-effort", "yes" if best_effort else "no"]
    procs = []
    logs = []

    def start(argv, name):
        log = open(os.path.join(tmp, name + ".log"), "w")
        logs.append(log)
        procs.append(subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL))

    try:
        start([exe("planner_node", "palm_planner"), "--dds", vendor(1)] + common, "planner")
        start([exe("coordinator_node", "palm_coordinator"), "--dds", vendor(0)] + common, "coordinator")
        for i in range(count):
            start([exe("finger_node", "palm_finger"), "--id", str(i), "--dds", vendor(i)] + common, f"finger{i}")
        steps = int(round(seconds / period))
        world = subprocess.run([exe("world", "palm_world"), "--dds", vendor(0), "--steps", str(steps),
                                "--wait-fingers", str(count), "--start-timeout", "30"] + common,
                               capture_output=True, text=True, timeout=seconds * 4 + 60)
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(5)
        for log in logs:
            log.close()
    for line in world.stdout.splitlines():
        if line.startswith('{"palm_world_timing"'):
            return json.loads(line)["palm_world_timing"]
    return None


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default=os.path.join(ROOT, "build"))
    p.add_argument("--seconds", type=float, default=5.0, help="wall time of each run")
    p.add_argument("--quick", action="store_true", help="only 3 and 8 fingers, reliable")
    p.add_argument("--markdown", default=os.path.join(ROOT, "BENCHMARKS.md"))
    a = p.parse_args(argv)
    rates = [(200, 0.005), (1000, 0.001)]
    counts = [3, 8] if a.quick else [3, 8, 16]
    mixes = ["fastdds", "cyclone", "mixed"]
    profiles = [False] if a.quick else [False, True]
    rows = []
    base_domain = 100 + os.getpid() % 50
    with tempfile.TemporaryDirectory(prefix="palm_cycle_") as tmp:
        n = 0
        for hz, period in rates:
            for count in counts:
                config = scenario(count, period, tmp)
                for mix in mixes:
                    for best_effort in profiles:
                        n += 1
                        t = run(a.build, config, count, period, mix, best_effort, a.seconds,
                                base_domain + n % 80, tmp)
                        rows.append((hz, count, mix, "best-effort" if best_effort else "reliable", t))
                        print(f"{hz} Hz {count} fingers {mix} {rows[-1][3]}: "
                              + (json.dumps(t) if t else "no result"), flush=True)
    load = open("/proc/loadavg").read().split()[:3]
    lines = [BEGIN, "## The distributed cycle (realtime)", "",
             "Command: `/usr/bin/python3 bench/cycle_bench.py` (part of `bash bench/run_benchmarks.sh`). "
             f"Each run: {a.seconds:g} s of wall time, all nodes on this machine over 127.0.0.1, a hold "
             "scenario with that many fingers. Cycle = the world's state of step k out to every "
             "live finger's torques of step k in (world -> finger and planner -> coordinator -> "
             "finger -> world, with the computation of each level). `misses/min` = requested "
             "deadline misses the world counted on the actuation streams, per minute; `rate` = steps "
             f"per second actually integrated. Load average at the end: {' '.join(load)}.", "",
             "| rate | fingers | DDS | reliability | cycle p50 [ms] | p99 [ms] | max [ms] | misses/min | rate [steps/s] |",
             "| ---: | ---: | --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    for hz, count, mix, rel, t in rows:
        if not t:
            lines.append(f"| {hz} | {count} | {mix} | {rel} | – | – | – | – | no result |")
            continue
        minutes = max(t["seconds"], 1e-9) / 60.0
        lines.append(f"| {hz} | {count} | {mix} | {rel} | {t['cycle_p50_s']*1e3:.3f} | {t['cycle_p99_s']*1e3:.3f} | "
                     f"{t['cycle_max_s']*1e3:.1f} | {t['deadline_missed']/minutes:.0f} | {t['steps']/max(t['seconds'],1e-9):.0f} |")
    lines += ["", "Not measured yet: the same chain with no computation over bare DDS and UDP (the "
              "floor rows above are one round trip between two processes), and discovery/failure "
              "timings over 20 repetitions (single measurements are in the node-set tests' output).",
              END]
    section = "\n".join(lines) + "\n"
    text = open(a.markdown).read() if os.path.exists(a.markdown) else "# palm benchmarks\n"
    if BEGIN in text and END in text:
        text = text[:text.index(BEGIN)] + section + text[text.index(END) + len(END) + 1:]
    else:
        text = text.rstrip("\n") + "\n\n" + section
    with open(a.markdown, "w") as f:
        f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
