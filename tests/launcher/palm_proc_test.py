#!/usr/bin/python3
"""Unit tests of deploy/palm_proc.py with dummy children (sleep, a python child that ignores
SIGTERM, a child that prints and exits). Every child a test starts is ended by its PID in tearDown
whatever the test did.

    /usr/bin/python3 tests/launcher/palm_proc_test.py SOURCE_DIR
"""

import os
import signal
import sys
import tempfile
import time
import unittest

SOURCE_DIR = sys.argv.pop(1) if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..")
sys.path.insert(0, os.path.join(SOURCE_DIR, "deploy"))
import palm_proc  # noqa: E402

PY = sys.executable
# Ignores SIGTERM, then says so on stdout (a test signals it only after that line).
IGNORES_TERM = ("import signal, sys, time\n"
                "signal.signal(signal.SIGTERM, signal.SIG_IGN)\n"
                "print('ignoring', flush=True)\n"
                "time.sleep(60)\n")
# Prints a JSON line and a plain one on stdout, a line on stderr, and exits 3.
PRINTS_THEN_EXITS = ("import sys\n"
                     "print('{\"summary\": {\"steps\": 7}}')\n"
                     "print('plain text')\n"
                     "print('a log line', file=sys.stderr)\n"
                     "sys.exit(3)\n")


def alive(pid):
    """True while `pid` exists and is not a zombie."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


class ProcTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="palm_proc_test_")
        self.pids = []  # every child started, for tearDown
        self.handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    def tearDown(self):
        for s, h in self.handlers.items():
            signal.signal(s, h)
        for pid in self.pids:
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except (ProcessLookupError, ChildProcessError):
                pass
        self.tmp.cleanup()

    def path(self, name):
        return os.path.join(self.tmp.name, name)

    def start(self, group, name, argv, **kw):
        c = group.start(name, argv, self.path(name + ".log"), **kw)
        self.pids.append(c.pid)
        return c

    def start_ignoring(self, group, name):
        c = self.start(group, name, [PY, "-c", IGNORES_TERM], out=self.path(name + ".out"))
        self.assertIsNotNone(palm_proc.wait_line(c.out_path, "ignoring", 10, child=c),
                             f"{name} did not start")
        return c

    def test_group_stop_ends_every_child_at_once_by_pid(self):
        g = palm_proc.Group()
        sleeps = [self.start(g, f"sleep{i}", ["sleep", "60"]) for i in range(4)]
        stubborn = [self.start_ignoring(g, f"stubborn{i}") for i in range(3)]
        t0 = time.monotonic()
        left = g.stop(grace=1.0, kill_wait=2.0)
        took = time.monotonic() - t0
        self.assertEqual(left, [])
        # One bound for all: three children that each use the whole grace take it once (1 s),
        # not once each (3 s).
        self.assertGreaterEqual(took, 1.0)
        self.assertLess(took, 2.0)
        for c in sleeps:
            self.assertEqual(c.returncode, -signal.SIGTERM, c.name)
            self.assertFalse(alive(c.pid), c.name)
        for c in stubborn:
            self.assertEqual(c.returncode, -signal.SIGKILL, c.name)
            self.assertFalse(alive(c.pid), c.name)

    def test_stop_kills_a_child_that_ignores_sigterm(self):
        c = self.start_ignoring(palm_proc.Group(), "stubborn")
        t0 = time.monotonic()
        self.assertEqual(palm_proc.stop(c, grace=0.3), -signal.SIGKILL)
        self.assertLess(time.monotonic() - t0, 1.5)
        self.assertFalse(alive(c.pid))

    def test_world_first_then_the_others(self):
        g = palm_proc.Group()
        world = self.start(g, "world", ["sleep", "60"])
        other = self.start_ignoring(g, "other")
        # The first one alone: it ends on SIGTERM while the other has not been signalled yet.
        g.stop(first=[world], first_grace=2.0, grace=0.3)
        self.assertEqual(world.returncode, -signal.SIGTERM)
        self.assertEqual(other.returncode, -signal.SIGKILL)

    def test_terminate_does_not_wait_and_reap_kills_after_the_grace(self):
        g = palm_proc.Group()
        c = self.start_ignoring(g, "leaving")
        t0 = time.monotonic()
        g.terminate(c, grace=0.3)
        self.assertLess(time.monotonic() - t0, 0.1)
        self.assertTrue(c.running())
        end = time.monotonic() + 3
        while c.running() and time.monotonic() < end:
            g.reap()
            time.sleep(0.01)
        self.assertEqual(c.returncode, -signal.SIGKILL)
        self.assertGreaterEqual(time.monotonic() - t0, 0.3)

    def test_output_and_log_apart_and_json_found_by_key(self):
        g = palm_proc.Group()
        c = self.start(g, "printer", [PY, "-c", PRINTS_THEN_EXITS], out=self.path("printer.out"))
        self.assertEqual(c.wait(10), 3)
        g.stop()
        out = palm_proc.read_text(c.out_path)
        self.assertNotIn("a log line", out)
        self.assertIn("a log line", palm_proc.read_text(c.log_path))
        self.assertEqual(palm_proc.json_lines(out, "summary"), [{"summary": {"steps": 7}}])
        self.assertEqual(palm_proc.json_lines(out, "other"), [])

    def test_a_child_starts_at_the_fifo_priority_asked_for_from_its_first_instruction(self):
        # What the child runs first is already SCHED_FIFO (set between fork and exec): a node that
        # joins a running realtime set is not starved while it loads.
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        except OSError:
            self.skipTest("this host grants no SCHED_FIFO")
        report = "import os; print(os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)"
        g = palm_proc.Group()
        fifo = self.start(g, "fifo", [PY, "-c", report], out=self.path("fifo.out"), rt_priority=7)
        plain = self.start(g, "plain", [PY, "-c", report], out=self.path("plain.out"))
        self.assertEqual(fifo.wait(10), 0)
        self.assertEqual(plain.wait(10), 0)
        g.stop()
        self.assertEqual(palm_proc.read_text(fifo.out_path).split(), [str(os.SCHED_FIFO), "7"])
        self.assertEqual(palm_proc.read_text(plain.out_path).split(), [str(os.SCHED_OTHER), "0"])

    def test_wait_line_returns_early_when_the_child_ends_without_it(self):
        g = palm_proc.Group()
        c = self.start(g, "printer", [PY, "-c", PRINTS_THEN_EXITS], out=self.path("printer.out"))
        t0 = time.monotonic()
        self.assertIsNone(palm_proc.wait_line(c.out_path, "never printed", 10, child=c))
        self.assertLess(time.monotonic() - t0, 5)
        self.assertEqual(palm_proc.wait_line(c.out_path, "plain", 1), "plain text")
        g.stop()

    def test_stop_flag_records_the_signal_and_raises_nothing(self):
        flag = palm_proc.StopFlag().install()
        self.assertFalse(flag)
        os.kill(os.getpid(), signal.SIGINT)  # no KeyboardInterrupt
        end = time.monotonic() + 2
        while not flag and time.monotonic() < end:
            time.sleep(0.001)
        self.assertTrue(flag)
        self.assertEqual(flag.name, "SIGINT")
        os.kill(os.getpid(), signal.SIGTERM)
        while flag.count < 2 and time.monotonic() < end:
            time.sleep(0.001)
        self.assertEqual((flag.name, flag.count), ("SIGINT", 2))
        # A wait given the flag returns at once.
        c = self.start(palm_proc.Group(), "sleep", ["sleep", "60"])
        t0 = time.monotonic()
        self.assertIsNone(c.wait(10, flag=flag))
        self.assertLess(time.monotonic() - t0, 1)
        palm_proc.stop(c)

    def signal_inside_start(self, group):
        """Starts a child while SIGTERM reaches this process right after the child was created and
        before the start returned (the window in which a raising handler orphaned it). Returns
        the PID that was created, and the exception the start raised, if any."""
        real = palm_proc.subprocess.Popen
        created = []

        def popen_then_signal(*args, **kw):
            p = real(*args, **kw)
            created.append(p.pid)
            self.pids.append(p.pid)
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):  # the handler runs between two bytecodes of this loop
                pass
            return p

        palm_proc.subprocess.Popen = popen_then_signal
        try:
            self.start(group, "child", ["sleep", "60"])
            return created[0], None
        except Exception as e:  # the raising handler's exception
            return created[0], e
        finally:
            palm_proc.subprocess.Popen = real

    def test_a_signal_during_start_does_not_orphan_the_child(self):
        flag = palm_proc.StopFlag().install((signal.SIGTERM,))
        g = palm_proc.Group()
        pid, error = self.signal_inside_start(g)
        self.assertIsNone(error)
        self.assertTrue(flag)
        self.assertEqual([c.pid for c in g.children], [pid])  # recorded
        self.assertEqual(g.stop(grace=1.0), [])
        self.assertFalse(alive(pid))

    def test_a_raising_handler_would_orphan_it(self):
        # What the flag prevents: the same signal with a handler that raises leaves a live child
        # that the group never recorded (tearDown kills it by the PID seen at its creation).
        class Stopped(Exception):
            pass

        def raise_stopped(signum, frame):
            raise Stopped()

        signal.signal(signal.SIGTERM, raise_stopped)
        g = palm_proc.Group()
        pid, error = self.signal_inside_start(g)
        self.assertIsInstance(error, Stopped)
        self.assertEqual(g.children, [])
        self.assertTrue(alive(pid))


if __name__ == "__main__":
    unittest.main()
