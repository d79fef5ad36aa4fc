#!/usr/bin/python3
"""deploy/palm_launch.py --hil: every finger on an emulated ModBot board over a pty
(palm_modbot_world_emulator between palm_world and palm_finger --plant modbot), in realtime.

- The rotation (hil_rotation.yaml: four fingers rotate the object at 3 rad/s, finger 4 joins at
  2.5 s, finger 1 leaves at 4.5 s). Asserted: the world ran the scenario to its summary, every
  board was commanded and sent the world actuations, the join and the leave went through, the
  fingers on boards report contact (estimated from the object's pose) and regrasp (at least four
  regrasps: a finger without contact never breaks one); every process the launcher started is
  gone by the end; and the rotation is held within the bounds of the scenario tests
  (nodes/control/hand/tests/experiments_test.cc, ExpectContinuousRotation: at least two turns, the mean
  angular velocity within 10 % of the reference's, the centre within 1 cm), its measures printed
  beside the simulated run of the same scenario. The drops of earlier sessions under a stall of
  the host (the world at 163-193 steps/s) came from the coordinator sharing the wrench among the
  first fingers to answer after every finger's state deadline passed at once; it now waits for a
  finger just stale during a grace (core::StaleGraceSeconds).
- The hold (hold_4f.yaml) with board 2 unplugged at 3 s and plugged in again at 4 s: held;
  finger 2 goes safe with the reason, is out of the force distribution within a few periods of
  the unplug, and is used again within a second of the replug (asserted from the nodes' logs).

    /usr/bin/python3 tests/launcher/hil_test.py BUILD_DIR SOURCE_DIR
"""

import os
import subprocess
import sys
import tempfile
import unittest

BUILD_DIR, SOURCE_DIR = (sys.argv.pop(1), sys.argv.pop(1)) if len(sys.argv) > 2 else (None, None)
if SOURCE_DIR is None:
    sys.exit("usage: hil_test.py BUILD_DIR SOURCE_DIR")
sys.path.insert(0, os.path.join(SOURCE_DIR, "deploy"))
import palm_proc  # noqa: E402

DOMAIN = 100 + (os.getpid() + 37) % 101  # a domain of its own, 100..200
ROTATION = os.path.join(SOURCE_DIR, "deploy/scenarios/hil_rotation.yaml")
HOLD = os.path.join(SOURCE_DIR, "deploy/scenarios/hold_4f.yaml")
RUN_BOUND_S = 120.0  # the 7 s scenario, the launch and the stop, on a loaded machine


def launch(extra, logs, scenario=ROTATION):
    """Runs the launcher to the end (bounded); returns (returncode, its stdout, the summary)."""
    argv = [sys.executable, os.path.join(SOURCE_DIR, "deploy/palm_launch.py"), "--scenario", scenario,
            "--clock", "realtime", "--domain", str(DOMAIN), "--build", BUILD_DIR, "--logs", logs,
            "--timeout", str(RUN_BOUND_S - 30)] + extra
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        out, _ = p.communicate(timeout=RUN_BOUND_S)
    except subprocess.TimeoutExpired:
        p.kill()  # by its PID; its nodes are checked below
        out, _ = p.communicate()
    measures = palm_proc.json_lines(palm_proc.read_text(os.path.join(logs, "world.out")), "dropped")
    return p.returncode, out, (measures[-1] if measures else None)


def steps_per_s(logs):
    """(steps/s, nominal) from the world's realtime line, (0, 1) without one."""
    for line in palm_proc.read_text(os.path.join(logs, "world.log")).splitlines():
        if "realtime:" in line and "steps/s of" in line:
            words = line.split("steps/s of")
            return float(words[0].split()[-1]), float(words[1].split()[0])
    return 0.0, 1.0


def stamped(path, text):
    """The time stamps (s) of a log's lines that contain `text`."""
    out = []
    for line in palm_proc.read_text(path).splitlines():
        if text in line:
            try:
                out.append(float(line.split()[0]))
            except (ValueError, IndexError):
                pass
    return out


def brief(m):
    cd = m.get("centre_deviation")
    if isinstance(cd, dict):
        cd = {k: cd.get(k) for k in ("median", "p99", "max") if k in cd}
    return {k: m.get(k) for k in ("dropped", "turns", "mean_angular_velocity",
                                  "mean_reference_angular_velocity", "regrasps", "contact_breaks")} | {
        "centre_deviation": cd}


class HilRotation(unittest.TestCase):
    def test_rotation_on_emulated_boards(self):
        with tempfile.TemporaryDirectory(prefix="palm_hil_") as hil_logs, \
                tempfile.TemporaryDirectory(prefix="palm_sim_") as sim_logs:
            rc, out, hil = launch(["--hil"], hil_logs)
            print(out)
            self.assertEqual(palm_proc.domain_pids(DOMAIN), [], "nodes left behind by the --hil run")
            self.assertIsNotNone(hil, f"no summary from the world (logs: {os.listdir(hil_logs)})")
            self.assertEqual(rc, 0, out)
            # Every finger ran on its board: five boards, each answered commands.
            for fid in range(5):
                log = palm_proc.read_text(os.path.join(hil_logs, f"modbot{fid}.log"))
                self.assertIn("done:", log, f"board {fid} did not report")
                done = [l for l in log.splitlines() if "done:" in l][-1]
                print(f"board {fid}: {done.split('done: ', 1)[1]}")
                self.assertNotIn(" 0 commands", done, f"board {fid} was never commanded")
                self.assertNotIn(" 0 actuations out", done, f"board {fid} sent the world nothing")
                flog = palm_proc.read_text(os.path.join(hil_logs, f"finger{fid}.log"))
                self.assertIn("contact estimated from palm/object/state", flog)
            self.assertIn("finger 1 leaves", out)
            self.assertIn("finger 4 joins", out)
            # Fingers on boards report contact (estimated), so the coordinator shares the wrench
            # among them and they regrasp: without contact no finger ever breaks one.
            self.assertGreaterEqual(hil.get("regrasps", 0), 4, brief(hil))
            rc_sim, out_sim, sim = launch([], sim_logs)
            self.assertEqual(palm_proc.domain_pids(DOMAIN), [], "nodes left behind by the simulated run")
            rate_hil, rate_sim = steps_per_s(hil_logs), steps_per_s(sim_logs)
            print(f"measures --hil:      {brief(hil)}; world {rate_hil[0]} steps/s of {rate_hil[1]}")
            print(f"measures simulated:  {brief(sim) if sim else None} (launcher status {rc_sim}); "
                  f"world {rate_sim[0]} steps/s of {rate_sim[1]}")
            ref = hil.get("mean_reference_angular_velocity", 0)
            self.assertFalse(hil["dropped"], brief(hil))
            self.assertGreaterEqual(hil.get("turns", 0), 2.0, brief(hil))
            self.assertLess(abs(hil.get("mean_angular_velocity", 0) - ref), 0.1 * abs(ref), brief(hil))
            self.assertLess(hil.get("centre_deviation", 1.0), 0.01, brief(hil))

    def test_unplugged_board_goes_safe_and_is_used_again(self):
        with tempfile.TemporaryDirectory(prefix="palm_hil_unplug_") as logs:
            rc, out, m = launch(["--hil", "--hil-fault", "2=--unplug-after 3 --replug-after 4"], logs,
                                scenario=HOLD)
            print(out)
            self.assertEqual(palm_proc.domain_pids(DOMAIN), [], "nodes left behind")
            self.assertIsNotNone(m, f"no summary from the world (logs: {os.listdir(logs)})")
            self.assertEqual(rc, 0, out)
            board, finger = os.path.join(logs, "modbot2.log"), os.path.join(logs, "finger2.log")
            coord = os.path.join(logs, "coordinator.log")
            unplugged = stamped(board, "board unplugged")
            replugged = stamped(board, "board plugged in again")
            self.assertEqual(len(unplugged), 1, palm_proc.read_text(board))
            self.assertEqual(len(replugged), 1, palm_proc.read_text(board))
            safe = [t for t in stamped(finger, "going safe (plant fault: device gone") if t >= unplugged[0] - 0.01]
            self.assertTrue(safe, palm_proc.read_text(finger))
            out_at = [t for t in stamped(coord, "finger 2 stale") + stamped(coord, "finger 2 out")
                      if t >= unplugged[0] - 0.01]
            self.assertTrue(out_at, palm_proc.read_text(coord))
            back = [t for t in stamped(coord, "finger 2 back in") + stamped(coord, "finger 2 in (")
                    if t >= replugged[0] - 0.01]
            self.assertTrue(back, palm_proc.read_text(coord))
            print(f"unplug: finger 2 safe after {safe[0] - unplugged[0]:.3f} s, out of the distribution "
                  f"after {out_at[0] - unplugged[0]:.3f} s; replug: used again after {back[0] - replugged[0]:.3f} s; "
                  f"{brief(m)}")
            # "Within a few periods": the 50 ms state deadline of the realtime profile is 10 periods.
            self.assertLess(out_at[0] - unplugged[0], 0.25)
            self.assertLess(back[0] - replugged[0], 1.0)
            self.assertFalse(m["dropped"], brief(m))


if __name__ == "__main__":
    unittest.main(verbosity=2)
