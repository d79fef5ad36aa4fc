#!/usr/bin/python3
"""What a user sees of a run that went well, and of a Ctrl-C.

1. The demo's scenario (demo_rotation: realtime, 7 s, finger 3 joins and finger 1 leaves) through
   palm_launch.py with --record CSV and --plot: exit 0, the three figures drawn, and no line of its
   output (launcher, world summary, figures) reports an error: no Fast DDS "Error" entry, no
   "not measured" line, no traceback; the measures named "... error" (force-sum, tracking) are the
   run's results, not errors.
2. The same launcher stopped as a terminal's Ctrl-C does (SIGINT to its process group, 3 s into
   the run): exit 0 after a clean stop, the world's report printed and the figures still drawn.

  clean_run_test.py BUILD_DIR SOURCE_DIR
"""
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

BUILD, SRC = sys.argv[1], sys.argv[2]
DOMAIN = 140 + os.getpid() % 60
LAUNCH = os.path.join(SRC, "deploy/palm_launch.py")
MEASURE = re.compile(r"^\s+(force-sum error|world contact-force sum error|tracking error)")
failures = []


def expect(ok, what):
    if not ok:
        failures.append(what)
        print(f"clean_run_test: FAILED: {what}", flush=True)


def error_lines(text):
    bad = []
    for line in text.splitlines():
        if line.startswith("{") or MEASURE.match(line):
            continue  # JSON summaries (counts named *_errors) and the run's measures
        if re.search(r"\berror\b|not measured|traceback|warning", line, re.I):
            bad.append(line)
    return bad


def launch(tmp, name, domain):
    prefix = os.path.join(tmp, name)
    return prefix, subprocess.Popen(
        [sys.executable, LAUNCH, "--scenario", os.path.join(SRC, "deploy/scenarios/demo_rotation.yaml"),
         "--build", BUILD, "--clock", "realtime", "--domain", str(domain), "--logs", prefix + "_logs",
         "--record", prefix + ".csv", "--plot", prefix, "--timeout", "90"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)


def figures(prefix):
    return [os.path.exists(f"{prefix}_{f}.png") and os.path.getsize(f"{prefix}_{f}.png") > 10000
            for f in ("forces", "tracking", "paths")]


def main():
    tmp = tempfile.mkdtemp(prefix="palm_clean_run_")
    try:
        prefix, p = launch(tmp, "full", DOMAIN)
        out, _ = p.communicate(timeout=150)
        expect(p.returncode == 0, f"the run ended with {p.returncode}:\n{out[-3000:]}")
        expect(all(figures(prefix)), f"figures drawn {figures(prefix)}")
        bad = error_lines(out)
        expect(not bad, f"{len(bad)} error lines in a run that went well: {bad[:5]}")
        print(f"clean_run_test: full run: {len(out.splitlines())} lines, none an error", flush=True)

        prefix, p = launch(tmp, "ctrl_c", DOMAIN + 1)
        world_log = prefix + "_logs/world.log"
        end = time.monotonic() + 30
        while time.monotonic() < end and p.poll() is None and not (
                os.path.exists(prefix + ".csv") and os.path.getsize(prefix + ".csv") > 20000):
            time.sleep(0.1)  # the world has recorded a few hundred steps
        expect(p.poll() is None, "the launcher ended before the Ctrl-C")
        os.killpg(p.pid, signal.SIGINT)  # what a terminal's Ctrl-C sends: the launcher's group
        out, _ = p.communicate(timeout=60)
        expect(p.returncode == 0, f"after Ctrl-C the launcher ended with {p.returncode}:\n{out[-3000:]}")
        expect("SIGINT: stopping every node" in out and "palm_launch: world:" in out,
               f"the stop and the world's report: {out[-1500:]}")
        expect(all(figures(prefix)), f"figures after Ctrl-C {figures(prefix)} (world log {world_log})")
        bad = error_lines(out)
        expect(not bad, f"{len(bad)} error lines after a clean Ctrl-C: {bad[:5]}")
        print("clean_run_test: Ctrl-C: exit 0, the world's report and the figures", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return int(bool(failures))


if __name__ == "__main__":
    sys.exit(main())
