#!/usr/bin/python3
"""palm_monitor on a running node set: hold_4f.yaml in realtime (nodes on Fast DDS), the monitor on
Cyclone DDS (the other vendor). `--count 600` must end it with status 0, within its bound, once
every per-cycle topic carried 600 samples (3 s of the slowest at 200 Hz); its last report must
show every stream, the per-finger streams of all four fingers (their partitions are read with the
pattern palm_finger_*: four fingers' samples a step), the owner of each finger's command stream and of the wrench (the
replica's ownership strength), the four fingers with their host and kind, and each node's health.
The launcher is then stopped (SIGINT) and no process of the run is left.

    /usr/bin/python3 tests/launcher/monitor_test.py BUILD_DIR SOURCE_DIR
"""

import os
import re
import signal
import subprocess
import sys
import tempfile
import unittest

BUILD_DIR, SOURCE_DIR = (sys.argv.pop(1), sys.argv.pop(1)) if len(sys.argv) > 2 else (None, None)
if SOURCE_DIR is None:
    sys.exit("usage: monitor_test.py BUILD_DIR SOURCE_DIR")
sys.path.insert(0, os.path.join(SOURCE_DIR, "deploy"))
import palm_proc  # noqa: E402

DOMAIN = 100 + (os.getpid() + 61) % 101  # a domain of its own, 100..200
SCENARIO = os.path.join(SOURCE_DIR, "deploy/scenarios/hold_4f.yaml")
MONITOR_BOUND_S = 60.0  # start-up of the node set and 600 steps at 200 Hz, on a loaded machine
STOP_BOUND_S = 20.0


class Monitor(unittest.TestCase):
    def test_reports_every_stream_every_finger_and_the_owners(self):
        with tempfile.TemporaryDirectory(prefix="palm_monitor_") as logs:
            launcher = subprocess.Popen(
                ["/usr/bin/python3", os.path.join(SOURCE_DIR, "deploy/palm_launch.py"), "--scenario",
                 SCENARIO, "--clock", "realtime", "--domain", str(DOMAIN), "--build", BUILD_DIR,
                 "--logs", logs, "--timeout", str(MONITOR_BOUND_S + 30)],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            try:
                mon = subprocess.run(
                    [os.path.join(BUILD_DIR, "nodes/monitor/palm_monitor"), "--domain", str(DOMAIN),
                     "--count", "600"],
                    capture_output=True, text=True, timeout=MONITOR_BOUND_S)
            finally:
                launcher.send_signal(signal.SIGINT)  # by its PID; it stops its nodes
                try:
                    out, _ = launcher.communicate(timeout=STOP_BOUND_S)
                except subprocess.TimeoutExpired:
                    launcher.kill()
                    out, _ = launcher.communicate()
            self.assertEqual(palm_proc.domain_pids(DOMAIN), [], "processes of the run left behind")
            self.assertEqual(mon.returncode, 0, mon.stdout + mon.stderr + out)
            report = mon.stdout.rsplit("--- palm_monitor", 1)[-1]
            print("--- palm_monitor" + report)
            rows = {m.group(1): (float(m.group(2)), int(m.group(3))) for m in
                    re.finditer(r"^\s+(palm/\S+)\s+([0-9.]+) Hz\s+step \d+\s+total (\d+)", report, re.M)}
            totals = {topic: total for topic, (_, total) in rows.items()}
            for topic in ("palm/object/state", "palm/object/wrench", "palm/finger/command",
                          "palm/finger/state", "palm/finger/actuation", "palm/finger/joint_state"):
                self.assertGreaterEqual(totals.get(topic, 0), 600, f"{topic}: {totals}")
            # The per-finger streams carry the four fingers' samples (every partition read): four
            # per step of the stream beside them. Compared as rates, which the monitor counts over
            # one window for every topic; the totals count from each reader's own match, which
            # came up to a second apart between streams on a loaded machine. The last report's
            # window ends when the count is reached (20 ms to 1 s): the newest report whose window
            # is at least half a second is the one compared.
            windows = [(float(m.group(1)), m.start()) for m in
                       re.finditer(r"^--- palm_monitor .*rates over the last ([0-9.]+) s$", mon.stdout, re.M)]
            long_enough = [start for seconds, start in windows if seconds >= 0.5]
            self.assertTrue(long_enough, mon.stdout)
            full = mon.stdout[long_enough[-1]:].split("\n--- palm_monitor", 1)[0]
            rates = {m.group(1): float(m.group(2)) for m in
                     re.finditer(r"^\s+(palm/\S+)\s+([0-9.]+) Hz", full, re.M)}
            self.assertGreater(rates["palm/object/wrench"], 0.0, rates)
            self.assertGreater(rates["palm/object/state"], 0.0, rates)
            self.assertGreaterEqual(rates["palm/finger/command"] / rates["palm/object/wrench"], 3.5, rates)
            self.assertGreaterEqual(rates["palm/finger/joint_state"] / rates["palm/object/state"], 3.5,
                                    rates)
            owners = re.search(r"owners \(replica = ownership strength\):(.*)$", report, re.M)
            self.assertIsNotNone(owners, report)
            for fid in range(4):
                self.assertIn(f"command {fid}: ", owners.group(1))
            self.assertIn("wrench: ", owners.group(1))
            self.assertRegex(report, r"fingers: 4")
            for fid in range(4):
                self.assertRegex(report, rf"finger {fid} on \S+ sim")
            for node in ("palm_world", "palm_planner", "palm_coordinator", "palm_finger_0"):
                self.assertRegex(report, rf"{node}\s+cycles \d+\s+deadline misses \d+")


if __name__ == "__main__":
    unittest.main(verbosity=2)
