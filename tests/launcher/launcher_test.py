#!/usr/bin/python3
"""deploy/palm_launch.py interrupted (LauncherTest): SIGINT to the launcher (what Ctrl-C at the terminal sends it;
its nodes run in process groups of their own) during a realtime run of hold_4f.yaml on 127.0.0.1,
once the fingers hold the object. The launcher must stop the world first (it ends before any
other node), print the world's summary (the object held, since the fingers were still there when
the world ended), stop every node it started within its bounds and leave none behind.
SharedMemoryTest: --network shm with a finger SIGKILLed leaves nothing in /dev/shm (its docstring).

    /usr/bin/python3 tests/launcher/launcher_test.py BUILD_DIR SOURCE_DIR [LauncherTest|SharedMemoryTest]
"""

import csv
import io
import os
import signal
import sys
import tempfile
import time
import unittest

BUILD_DIR, SOURCE_DIR = (sys.argv.pop(1), sys.argv.pop(1)) if len(sys.argv) > 2 else (None, None)
if SOURCE_DIR is None:
    sys.exit("usage: launcher_test.py BUILD_DIR SOURCE_DIR")
sys.path.insert(0, os.path.join(SOURCE_DIR, "deploy"))
import palm_proc  # noqa: E402

DOMAIN = 100 + os.getpid() % 101  # a domain of its own, 100..200
HELD_FOR_S = 2.0                  # simulated time the object is held before the SIGINT [s]
# The launcher's bounds (world 5 s, the others 3 s, SIGKILL 2 s) and some slack.
STOP_BOUND_S = 15.0


def state(pid):
    """The state letter of `pid` in /proc ("Z" for a zombie), None once it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):  # gone before the open, or between open and read
        return None


def children_of(pid):
    """PID -> command name of the processes whose parent is `pid`."""
    found = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        name = stat[stat.index("(") + 1:stat.rindex(")")]
        if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            found[int(entry)] = name
    return found


def held_since(record_path):
    """Simulated time [s] since the grasp in the recording so far (rows with the object off its
    support and at least two contacts, from the first such row to the last complete row), or -1."""
    text = palm_proc.read_text(record_path)
    text = text[:text.rfind("\n") + 1]  # complete rows only
    first = last = -1.0
    for row in csv.DictReader(io.StringIO(text)):
        try:
            t, supported, contacts = float(row["t"]), int(row["supported"]), int(row["contacts"])
        except (KeyError, TypeError, ValueError):
            continue
        if supported == 0 and contacts >= 2:
            if first < 0:
                first = t
            last = t
    return last - first if first >= 0 else -1.0


class LauncherCase(unittest.TestCase):
    """A launcher run of the test and the nodes it started, stopped by PID whatever happens."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="palm_launcher_test_")
        self.launcher = None
        self.nodes = {}

    def tearDown(self):
        # Whatever happened: the launcher is stopped by PID within its own bounds, and then every
        # node it started (seen now or before) that is still there is killed by PID.
        if self.launcher is not None:
            if self.launcher.running():
                self.nodes.update(children_of(self.launcher.pid))
            palm_proc.stop(self.launcher, grace=STOP_BOUND_S)
        for pid in self.nodes:
            if state(pid) not in (None, "Z"):
                os.kill(pid, signal.SIGKILL)
        self.tmp.cleanup()

    def dump(self):
        """The last lines of the launcher's output and of every node's log, on a failure."""
        for top, _, files in os.walk(self.tmp.name):
            for name in sorted(f for f in files if not f.endswith(".csv")):
                path = os.path.join(top, name)
                tail = "".join(palm_proc.read_text(path).splitlines(True)[-15:])
                print(f"---- {os.path.relpath(path, self.tmp.name)} (last lines)\n{tail}", file=sys.stderr)


class LauncherTest(LauncherCase):
    def test_sigint_stops_the_world_first_and_prints_its_summary(self):
        for exe in ("palm_world", "palm_planner", "palm_coordinator", "palm_finger"):
            palm_proc.executable(exe, BUILD_DIR)  # raises FileNotFoundError when it is not built
        logs = os.path.join(self.tmp.name, "logs")
        record = os.path.join(self.tmp.name, "record.csv")
        out = os.path.join(self.tmp.name, "launcher.out")
        self.launcher = palm_proc.Child(
            "launcher", [sys.executable, os.path.join(SOURCE_DIR, "deploy", "palm_launch.py"),
                         "--scenario", os.path.join(SOURCE_DIR, "deploy", "scenarios", "hold_4f.yaml"),
                         "--clock", "realtime", "--network", "loopback", "--domain", str(DOMAIN),
                         "--build", BUILD_DIR, "--logs", logs, "--record", record, "--timeout", "120"],
            os.path.join(self.tmp.name, "launcher.err"), out=out)
        try:
            self.run_and_interrupt(logs, record, out)
        except BaseException:
            self.dump()
            raise

    def run_and_interrupt(self, logs, record, out):
        world_log = os.path.join(logs, "world.log")
        self.assertIsNotNone(palm_proc.wait_line(world_log, "starting:", 60, child=self.launcher),
                             "the world did not start stepping within 60 s")
        end = time.monotonic() + 60
        while held_since(record) < HELD_FOR_S:
            self.assertTrue(self.launcher.running(), "the launcher ended before the SIGINT")
            self.assertLess(time.monotonic(), end, f"the object was not held for {HELD_FOR_S} s within 60 s")
            time.sleep(0.05)
        self.nodes = children_of(self.launcher.pid)
        names = sorted(self.nodes.values())
        self.assertEqual(names, sorted(["palm_world", "palm_planner", "palm_coordinato"] + ["palm_finger"] * 4),
                         names)  # /proc truncates names to 15 characters
        world = next(pid for pid, n in self.nodes.items() if n == "palm_world")

        t0 = time.monotonic()
        os.kill(self.launcher.pid, signal.SIGINT)
        # When each node ended (a zombie until the launcher reaps it), seen by one sweep after
        # another over the node PIDs, the world's first in each sweep.
        order = sorted(self.nodes, key=lambda pid: pid != world)
        ended = {}
        sweep = 0
        while len(ended) < len(order) and time.monotonic() - t0 < STOP_BOUND_S:
            sweep += 1
            for pid in order:
                if pid not in ended and state(pid) in (None, "Z"):
                    ended[pid] = sweep
            time.sleep(0.002)
        # Every node stopped within its grace and the world reported: a clean stop, exit 0.
        self.assertEqual(self.launcher.wait(STOP_BOUND_S), 0, "the launcher's status after a clean SIGINT stop")
        took = time.monotonic() - t0
        self.assertEqual(sorted(ended), sorted(self.nodes), f"nodes still running {STOP_BOUND_S} s after SIGINT")
        for pid, name in self.nodes.items():
            self.assertIsNone(state(pid), f"{name} (pid {pid}) left behind")
            if pid != world:
                self.assertGreater(ended[pid], ended[world], f"{name} ended before the world (sweeps {ended})")

        text = palm_proc.read_text(out)
        self.assertIn("palm_launch: SIGINT: stopping every node", text)
        measures = palm_proc.json_lines(text, "dropped")
        self.assertEqual(len(measures), 1, "the world's summary line, printed once by the launcher")
        self.assertEqual(measures[0]["name"], "hold_4f")
        self.assertFalse(measures[0]["dropped"], "held when the world ended, before the fingers")
        timing = palm_proc.json_lines(text, "palm_world_timing")
        self.assertEqual(len(timing), 1)
        self.assertGreater(timing[0]["palm_world_timing"]["steps"], 0)
        self.assertIn("object held", text)
        print(f"launcher_test: stopped {len(self.nodes)} nodes {took:.2f} s after SIGINT, world first; "
              f"{timing[0]['palm_world_timing']['steps']} steps, object held", file=sys.stderr)


def shm_files(domain):
    """The files of /dev/shm that belong to `domain`'s Fast DDS ports, and every participant
    segment (and its lock)."""
    ports = palm_proc.domain_ports(domain)
    return {name for name in os.listdir(palm_proc.SHM_DIR)
            if palm_proc.shm_port(name) in ports
            or palm_proc.SHM_SEGMENT.fullmatch(name.removesuffix("_el"))}


class SharedMemoryTest(LauncherCase):
    """--network shm: Fast DDS's nodes share memory. A finger SIGKILLed mid-run leaves its ports and
    their semaphores in /dev/shm (Fast DDS 2.9 removes them only for a participant that ends
    cleanly); the launcher removes its domain's at the end. Two runs on one domain, a finger killed
    in each: nothing of either run is left, and the second (the node set restarted) runs."""

    def test_a_killed_node_leaves_nothing_in_dev_shm(self):
        before = shm_files(DOMAIN)
        for run in (1, 2):
            logs = os.path.join(self.tmp.name, f"logs{run}")
            self.launcher = palm_proc.Child(
                "launcher", [sys.executable, os.path.join(SOURCE_DIR, "deploy", "palm_launch.py"),
                             "--scenario", os.path.join(SOURCE_DIR, "deploy", "scenarios", "exp1_grab_sine_angle.yaml"),
                             "--clock", "realtime", "--network", "shm", "--dds", "fastdds",
                             "--domain", str(DOMAIN), "--build", BUILD_DIR, "--logs", logs, "--timeout", "60"],
                os.path.join(self.tmp.name, f"launcher{run}.err"), out=os.path.join(self.tmp.name, f"launcher{run}.out"))
            try:
                self.assertIsNotNone(palm_proc.wait_line(os.path.join(logs, "world.log"), "starting:", 60,
                                                         child=self.launcher), "the world did not start")
                # The shared-memory transport is in use: the domain has port files while it runs.
                self.assertTrue(shm_files(DOMAIN) - before, "no shared-memory file while the run goes on")
                self.nodes = children_of(self.launcher.pid)
                finger = next(pid for pid, n in self.nodes.items() if n == "palm_finger")
                os.kill(finger, signal.SIGKILL)
                self.assertEqual(self.launcher.wait(90), 0, "the launcher's status")
                text = palm_proc.read_text(os.path.join(self.tmp.name, f"launcher{run}.out"))
                self.assertIn("removed", text, "the launcher removed no file of the killed finger")
                self.assertEqual(palm_proc.domain_pids(DOMAIN), [], "nodes left behind")
                left = shm_files(DOMAIN) - before
                self.assertEqual(left, set(), f"run {run} left shared-memory files")
                print(f"launcher_test: shm run {run}: a finger SIGKILLed, "
                      f"{text.split('removed ', 1)[1].split(' ', 1)[0]} file(s) removed, none left",
                      file=sys.stderr)
            except BaseException:
                self.dump()
                raise
            self.launcher = None


if __name__ == "__main__":
    unittest.main()
