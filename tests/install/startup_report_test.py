#!/usr/bin/python3
"""A node set that does not come up says what is missing: palm_world with hold_4f.yaml in lockstep
and only finger 0 started, of the other vendor (a Cyclone world and a Fast DDS finger, then the
reverse), no planner and no coordinator, 127.0.0.1 only,
a domain of this run, --start-timeout 6. The world must end with status 1 and print, on stdout,
a {"palm_world_start": ...} JSON line at 5 s (still waiting) and one at the time-out, each naming
fingers 1, 2 and 3, the planner and the coordinator as missing, finger 0 as seen, the finger's
participant by name with its vendor (Fast DDS, discovered by a Cyclone world), the domain, and
what to check. Every process it started is ended by PID.

    /usr/bin/python3 tests/install/startup_report_test.py BUILD_DIR SOURCE_DIR
"""

import json
import os
import subprocess
import sys
import unittest

BUILD_DIR, SOURCE_DIR = (sys.argv.pop(1), sys.argv.pop(1)) if len(sys.argv) > 2 else (None, None)
if SOURCE_DIR is None:
    sys.exit("usage: startup_report_test.py BUILD_DIR SOURCE_DIR")
sys.path.insert(0, os.path.join(SOURCE_DIR, "deploy"))
import palm_proc  # noqa: E402 (executable(): where the build's executables are)

DOMAIN = 20 + (os.getpid() + 17) % 80  # a domain of its own, 20..99
SCENARIO = os.path.join(SOURCE_DIR, "deploy/scenarios/hold_4f.yaml")
COMMON = ["--config", SCENARIO, "--clock", "lockstep", "--domain", str(DOMAIN), "--network", "loopback"]
WORLD_BOUND_S = 40.0  # 6 s of waiting and the world's start and end, on a loaded machine


class StartupReport(unittest.TestCase):
    def test_cyclone_world_names_what_it_waits_for_and_sees_a_fast_dds_finger(self):
        self.check("cyclone", "fastdds")

    def test_fast_dds_world_names_what_it_waits_for_and_sees_a_cyclone_finger(self):
        self.check("fastdds", "cyclone")

    def check(self, world_dds, finger_dds):
        finger = subprocess.Popen([palm_proc.executable("palm_finger", BUILD_DIR), "--id", "0",
                                   "--dds", finger_dds] + COMMON,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        try:
            world = subprocess.run([palm_proc.executable("palm_world", BUILD_DIR), "--dds", world_dds,
                                    "--start-timeout", "6"] + COMMON,
                                   capture_output=True, text=True, timeout=WORLD_BOUND_S)
        finally:
            finger.terminate()  # by its PID
            try:
                finger.communicate(timeout=10)
            except subprocess.TimeoutExpired:
                finger.kill()
                finger.communicate()
        self.assertEqual(world.returncode, 1, world.stderr)
        reports = [json.loads(line)["palm_world_start"] for line in world.stdout.splitlines()
                   if line.startswith('{"palm_world_start"')]
        self.assertEqual([r["timed_out"] for r in reports], [False, True], world.stdout + world.stderr)
        print(json.dumps(reports[-1], indent=1))
        for r in reports:
            self.assertEqual(r["domain"], DOMAIN)
            self.assertEqual(r["dds"], world_dds)
            self.assertEqual(r["network"], "loopback")
            self.assertEqual(r["waiting_for"]["fingers"], [1, 2, 3])
            self.assertEqual(r["waiting_for"]["fingers_needed"], 3)
            self.assertTrue(r["waiting_for"]["planner"])
            self.assertTrue(r["waiting_for"]["coordinator"])
            self.assertEqual(r["waiting_for"]["joint_state_readers"], [])
            self.assertEqual(r["seen"]["fingers"], [0])
            names = {p["name"]: p["vendor"] for p in r["seen"]["participants"]}
            self.assertEqual(names, {"palm_finger_0": finger_dds}, r["seen"])
            self.assertTrue(any("--domain" in c for c in r["check"]), r["check"])
            self.assertTrue(any("--network loopback" in c for c in r["check"]), r["check"])
        self.assertGreaterEqual(reports[0]["waited_s"], 5.0)
        self.assertGreaterEqual(reports[1]["waited_s"], 6.0)


if __name__ == "__main__":
    unittest.main()
