#!/usr/bin/python3
"""palm_monitor on a running node set: hold_4f.yaml in realtime (nodes on Fast DDS), the monitor on
Cyclone DDS (the other vendor). `--count 600` must end it with status 0, within its bound, once
every per-cycle topic carried 600 samples (3 s of the slowest at 200 Hz); its last report must
show every stream, the per-finger streams of all four fingers (their partitions are read with the
pattern palm_finger_*: four fingers' samples a step), the owner of each finger's command stream and of the wrench (the
replica's ownership strength), the four fingers with their host and kind, and each node's health.
The launcher is then stopped (SIGINT) and no process of the run is left.

MonitorJson: `palm_monitor --json` on the same node set. Its objects (one a line, read with a JSON
parser) must show, for each of the four fingers, the rate and the latency of its command, state,
actuation and joint state streams, and the owner of its commands; finger 1 is then stopped
(SIGTERM, by its PID) mid-run and must be marked gone, with no owner of its commands listed, while
the other three stay, and its node palm_finger_1 gone while the others stay; before that, finger 2
frozen for a second (SIGSTOP, SIGCONT) must show deadline misses on its own state stream; finger 1,
its streams and its node are then dropped from the view (--drop-after 4); and on nodes offering a
longer DEADLINE than the monitor asks for, its readers are made again without one and still read
every finger; palm_world's loop figure is named as its period.

MonitorStatistics: each finger's streams at the nodes that read them. Fast DDS nodes run with
--statistics: the monitor (Fast DDS) shows, for each of the four fingers, Fast DDS's history latency
of its state at palm_coordinator, its actuation at palm_world and its command and joint state at
its own palm_finger_N, beside the rate and latency those nodes report in their diagnostics; Cyclone
nodes (a Cyclone monitor): the nodes' reports, and no Fast DDS statistics.

    /usr/bin/python3 tests/launcher/monitor_test.py BUILD_DIR SOURCE_DIR
"""

import json
import os
import queue
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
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
STATISTICS_RUN_S = 90  # MonitorStatistics' run: start-up and every stream's figures, loaded host


class Monitor(unittest.TestCase):
    def test_reports_every_stream_every_finger_and_the_owners(self):
        with tempfile.TemporaryDirectory(prefix="palm_monitor_") as logs:
            launcher = subprocess.Popen(
                [sys.executable, os.path.join(SOURCE_DIR, "deploy/palm_launch.py"), "--scenario",
                 SCENARIO, "--clock", "realtime", "--domain", str(DOMAIN), "--build", BUILD_DIR,
                 "--logs", logs, "--timeout", str(MONITOR_BOUND_S + 30)],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            try:
                mon = subprocess.run(
                    [palm_proc.executable("palm_monitor", BUILD_DIR), "--dds", "cyclone", "--domain", str(DOMAIN),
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
                self.assertRegex(report, rf"finger {fid} on \S+ in palm_finger_{fid} sim")
            for node in ("palm_world", "palm_planner", "palm_coordinator", "palm_finger_0"):
                self.assertRegex(report, rf"{node}\s+cycles \d+\s+deadline misses \d+")


class MonitorJson(unittest.TestCase):
    STREAMS = ("command", "state", "actuation", "joint_state")

    def start(self, logs):
        self.launcher = subprocess.Popen(
            [sys.executable, os.path.join(SOURCE_DIR, "deploy/palm_launch.py"), "--scenario",
             SCENARIO, "--clock", "realtime", "--domain", str(DOMAIN), "--build", BUILD_DIR,
             "--logs", logs, "--timeout", "120"],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.monitor = subprocess.Popen(
            [palm_proc.executable("palm_monitor", BUILD_DIR), "--dds", "cyclone", "--domain", str(DOMAIN), "--json",
             "--gone-after", "1.5", "--drop-after", "4", "--duration", "110"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines = queue.Queue()
        threading.Thread(target=lambda: [self.lines.put(l) for l in self.monitor.stdout], daemon=True).start()

    def stop(self):
        for child in (self.monitor, self.launcher):  # by PID; the launcher stops its nodes
            if child.poll() is None:
                child.send_signal(signal.SIGINT)
            try:
                child.communicate(timeout=STOP_BOUND_S)
            except subprocess.TimeoutExpired:
                child.kill()
                child.communicate()

    def wait_for(self, what, condition, bound):
        """The first JSON object of the monitor for which condition(obj) holds, within `bound` s."""
        end = time.monotonic() + bound
        last = None
        while time.monotonic() < end:
            try:
                line = self.lines.get(timeout=max(0.05, end - time.monotonic()))
            except queue.Empty:
                break
            last = json.loads(line)  # every line is one JSON object
            if condition(last):
                return last
        self.fail(f"{what} not seen within {bound} s; the last object: {json.dumps(last)[:4000]}")

    def test_latency_and_rate_per_finger_and_a_stopped_finger_gone(self):
        with tempfile.TemporaryDirectory(prefix="palm_monitor_json_") as logs:
            self.start(logs)
            try:
                def every_finger_measured(obj):
                    fingers = {f["id"]: f for f in obj["fingers"]}
                    return all(i in fingers and not fingers[i]["gone"] and
                               all(s in fingers[i]["streams"] and
                                   fingers[i]["streams"][s]["latency"]["samples"] > 0 and
                                   fingers[i]["streams"][s]["rate_hz"] > 0 for s in self.STREAMS)
                               and fingers[i]["owner"] is not None for i in range(4)) and \
                        any(n["node"] == "palm_world" for n in obj["nodes"])  # its diagnostics: 1 Hz
                obj = self.wait_for("four fingers' latency and rate", every_finger_measured, MONITOR_BOUND_S)
                for f in obj["fingers"]:
                    for name in self.STREAMS:
                        s = f["streams"][name]
                        self.assertEqual(s["finger"], f["id"])
                        self.assertGreater(s["latency"]["p50_ms"], -2.0, s)  # one host, one clock
                        self.assertLess(s["latency"]["p50_ms"], 1000.0, s)
                        self.assertLessEqual(s["latency"]["p50_ms"], s["latency"]["p99_ms"], s)
                        self.assertIsNotNone(s["age_ms"], s)
                        self.assertGreaterEqual(s["deadline_missed"], 0, s)
                    print(f"monitor_test: finger {f['id']}: " + ", ".join(
                        f"{n} {f['streams'][n]['rate_hz']:.0f} Hz p99 {f['streams'][n]['latency']['p99_ms']:.2f} ms"
                        for n in self.STREAMS))
                commands = {s["finger"]: s for s in obj["streams"] if s["topic"] == "palm/finger/command"}
                self.assertEqual(sorted(commands), [0, 1, 2, 3])
                self.assertTrue(all(c["owner"] is not None for c in commands.values()), commands)
                nodes = {n["node"]: n for n in obj["nodes"]}
                self.assertEqual(nodes["palm_world"]["loop_measures"], "period")
                # Finger 2 frozen (SIGSTOP) for 1 s, four of the monitor's 0.25 s deadlines: its state
                # stream's reader counts misses for finger 2's instance.
                frozen = palm_proc.finger_pid(DOMAIN, 2)
                self.assertIsNotNone(frozen, "finger 2's process")
                os.kill(frozen, signal.SIGSTOP)
                try:
                    time.sleep(1.0)  # the stimulus: the length of the freeze
                finally:
                    os.kill(frozen, signal.SIGCONT)

                def finger_2_missed(obj):
                    fingers = {f["id"]: f for f in obj["fingers"]}
                    return 2 in fingers and fingers[2]["streams"]["state"]["deadline_missed"] >= 1
                obj = self.wait_for("finger 2's deadline misses", finger_2_missed, 10.0)
                print("monitor_test: state deadline misses per finger after finger 2 froze: " + ", ".join(
                    f"{f['id']}: {f['streams']['state']['deadline_missed']}" for f in obj["fingers"]))
                pid = palm_proc.finger_pid(DOMAIN, 1)
                self.assertIsNotNone(pid, "finger 1's process")
                os.kill(pid, signal.SIGTERM)

                def finger_1_gone(obj):
                    fingers = {f["id"]: f for f in obj["fingers"]}
                    return 1 in fingers and fingers[1]["gone"]
                obj = self.wait_for("finger 1 gone", finger_1_gone, 20.0)
                fingers = {f["id"]: f for f in obj["fingers"]}
                print(f"monitor_test: finger 1 gone: {fingers[1]['gone_reason']}")
                self.assertIsNone(fingers[1]["owner"])
                self.assertTrue(all(s["gone"] and s["owner"] is None for s in obj["streams"]
                                    if s["finger"] == 1), [s for s in obj["streams"] if s["finger"] == 1])
                for fid in (0, 2, 3):
                    self.assertFalse(fingers[fid]["gone"], fingers[fid])
                    self.assertIsNotNone(fingers[fid]["owner"], fingers[fid])
                # Its node, from its diagnostics (once a second): gone too, the others not.
                def node_gone(obj):
                    return any(n["node"] == "palm_finger_1" and n["gone"] for n in obj["nodes"])
                obj = self.wait_for("node palm_finger_1 gone", node_gone, 10.0)
                nodes = {n["node"]: n for n in obj["nodes"]}
                print(f"monitor_test: node palm_finger_1 gone: {nodes['palm_finger_1']['gone_reason']}")
                for name in ("palm_world", "palm_coordinator", "palm_finger_0"):
                    self.assertFalse(nodes[name]["gone"], nodes[name])
                # Dropped from the view --drop-after (4 s) after it went: the finger, its streams, its node.
                def dropped(obj):
                    return all(f["id"] != 1 for f in obj["fingers"]) and \
                        all(s["finger"] != 1 for s in obj["streams"]) and \
                        all(n["node"] != "palm_finger_1" for n in obj["nodes"])
                obj = self.wait_for("finger 1 dropped", dropped, 15.0)
                self.assertEqual(sorted(f["id"] for f in obj["fingers"]), [0, 2, 3])
                self.assertEqual(self.monitor.poll(), None, "the monitor ended early")
            finally:
                self.stop()
            self.assertEqual(palm_proc.domain_pids(DOMAIN), [], "processes of the run left behind")

    def test_a_longer_offered_deadline_still_matches(self):
        # Nodes offering a DEADLINE of 100 periods (0.5 s), longer than the monitor's 0.25 s: its
        # per-cycle readers are made again without a deadline and every finger is still read.
        with tempfile.TemporaryDirectory(prefix="palm_monitor_deadline_") as logs:
            launcher = subprocess.Popen(
                [sys.executable, os.path.join(SOURCE_DIR, "deploy/palm_launch.py"), "--scenario",
                 SCENARIO, "--clock", "realtime", "--domain", str(DOMAIN), "--build", BUILD_DIR,
                 "--logs", logs, "--timeout", str(MONITOR_BOUND_S + 30), "--deadline-periods", "100"],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            try:
                mon = subprocess.run(
                    [palm_proc.executable("palm_monitor", BUILD_DIR), "--dds", "cyclone", "--domain", str(DOMAIN),
                     "--json", "--count", "400"], capture_output=True, text=True, timeout=MONITOR_BOUND_S)
            finally:
                launcher.send_signal(signal.SIGINT)  # by its PID; it stops its nodes
                try:
                    launcher.communicate(timeout=STOP_BOUND_S)
                except subprocess.TimeoutExpired:
                    launcher.kill()
                    launcher.communicate()
            self.assertEqual(palm_proc.domain_pids(DOMAIN), [], "processes of the run left behind")
            self.assertEqual(mon.returncode, 0, mon.stdout[-4000:] + mon.stderr)
            last = json.loads(mon.stdout.strip().splitlines()[-1])
            per_cycle = [s for s in last["streams"] if s["topic"] in (
                "palm/finger/command", "palm/finger/state", "palm/finger/actuation", "palm/finger/joint_state")]
            self.assertEqual(sorted({s["finger"] for s in per_cycle}), [0, 1, 2, 3])
            self.assertTrue(all(not s["deadline_watched"] and s["samples"] > 0 for s in per_cycle), per_cycle)
            self.assertIn("without a deadline", mon.stderr)


class MonitorStatistics(unittest.TestCase):
    """Each finger's streams at the nodes that read them: on Fast DDS nodes run with --statistics, the
    monitor (Fast DDS) shows Fast DDS's history-to-history latency of each finger's state at the
    coordinator, actuation at the world and commands at the finger itself, beside the latency and
    rate those nodes report in their diagnostics; on Cyclone nodes (a Cyclone monitor) the nodes'
    own reports say the same, and there are no Fast DDS statistics."""

    READERS = {"state": "palm_coordinator", "actuation": "palm_world", "command": "palm_finger_{}",
               "joint_state": "palm_finger_{}"}

    def watch(self, dds, statistics, wanted, what):
        """Runs the set on `dds` (with --statistics when `statistics`) and a monitor of the same
        vendor; returns {(finger, stream, kind): value} once every key of `wanted` was seen, each
        in some object of the monitor, where wanted[key](stream object, finger, name) gives the
        value or None."""
        with tempfile.TemporaryDirectory(prefix="palm_monitor_statistics_") as logs:
            # hold_4f run for STATISTICS_RUN_S: every stream's figures within it, on a loaded host too
            scenario = os.path.join(logs, "hold.yaml")
            with open(SCENARIO) as f, open(scenario, "w") as out:
                out.write(re.sub(r"(?m)^duration: .*$", f"duration: {STATISTICS_RUN_S}", f.read()))
            launcher = subprocess.Popen(
                [sys.executable, os.path.join(SOURCE_DIR, "deploy/palm_launch.py"), "--scenario",
                 scenario, "--clock", "realtime", "--domain", str(DOMAIN), "--build", BUILD_DIR,
                 "--logs", logs, "--timeout", str(STATISTICS_RUN_S + 60), "--dds", dds] +
                (["--statistics"] if statistics else []),
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            monitor = subprocess.Popen(
                [palm_proc.executable("palm_monitor", BUILD_DIR), "--dds", dds, "--domain", str(DOMAIN),
                 "--json", "--duration", str(STATISTICS_RUN_S + 50)],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            lines = queue.Queue()
            threading.Thread(target=lambda: [lines.put(l) for l in monitor.stdout], daemon=True).start()
            seen, last = {}, None
            try:
                end = time.monotonic() + STATISTICS_RUN_S + 30
                while len(seen) < len(wanted) and time.monotonic() < end:
                    try:
                        last = json.loads(lines.get(timeout=max(0.05, end - time.monotonic())))
                    except queue.Empty:
                        break
                    fingers = {f["id"]: f for f in last["fingers"]}
                    for (fid, name, kind), value_of in wanted.items():
                        f = fingers.get(fid)
                        if f is not None and not f["gone"] and name in f["streams"]:
                            v = value_of(f["streams"][name], fid, name)
                            if v is not None:
                                seen[(fid, name, kind)] = v
            finally:
                for child in (monitor, launcher):  # by PID; the launcher stops its nodes
                    if child.poll() is None:
                        child.send_signal(signal.SIGINT)
                    try:
                        child.communicate(timeout=STOP_BOUND_S)
                    except subprocess.TimeoutExpired:
                        child.kill()
                        child.communicate()
            self.assertEqual(palm_proc.domain_pids(DOMAIN), [], "processes of the run left behind")
            missing = sorted(set(wanted) - set(seen))
            self.assertFalse(missing, f"{what}: not seen in the run: {missing}; the last "
                                      f"object: {json.dumps(last)[:3000]}")
            return seen, last

    def at(self, stream, fid, name, key):
        node = self.READERS[name].format(fid)
        return next((r for r in stream[key] if r.get("node", r.get("reader")) == node), None)

    def reported(self, stream, fid, name):
        """The rate and p99 [ms] the reading node reports, when it reports the stream."""
        r = self.at(stream, fid, name, "receivers")
        ok = r is not None and r["samples"] > 0 and r["rate_hz"] > 0 and \
            0.0 <= r["p50_ms"] <= r["p99_ms"] <= r["max_ms"] < 1000.0
        return (r["rate_hz"], r["p99_ms"]) if ok else None

    def measured(self, stream, fid, name):
        """Fast DDS's mean latency [ms] at the reading node, when it came in this window."""
        st = self.at(stream, fid, name, "fastdds_statistics")
        ok = st is not None and st["samples"] > 0 and 0.0 < st["mean_ms"] <= st["max_ms"] < 1000.0
        return st["mean_ms"] if ok else None

    def test_fast_dds_statistics_beside_the_nodes_reports(self):
        wanted = {}
        for fid in range(4):
            for name in self.READERS:
                wanted[(fid, name, "reported")] = self.reported
                wanted[(fid, name, "fastdds")] = self.measured
        seen, last = self.watch("fastdds", True, wanted, "Fast DDS statistics and the nodes' reports")
        self.assertGreater(last["statistics_samples"], 0)
        for fid in range(4):
            print(f"monitor_test: finger {fid}: " + ", ".join(
                f"{n} at {self.READERS[n].format(fid)}: reported {seen[(fid, n, 'reported')][0]:.0f} Hz "
                f"p99 {seen[(fid, n, 'reported')][1]:.2f} ms, Fast DDS mean {seen[(fid, n, 'fastdds')]:.2f} ms"
                for n in self.READERS))
        print(f"monitor_test: {last['statistics_samples']} Fast DDS latencies read, "
              f"{last['statistics_unnamed']} not named")

    def test_cyclone_nodes_report_their_streams(self):
        wanted = {(fid, name, "reported"): self.reported for fid in range(4) for name in self.READERS}
        seen, last = self.watch("cyclone", False, wanted, "the Cyclone nodes' reports")
        self.assertEqual(last["statistics_samples"], 0)
        self.assertTrue(all(not s["fastdds_statistics"] for s in last["streams"]))
        for fid in range(4):
            print(f"monitor_test: finger {fid}: " + ", ".join(
                f"{n} at {self.READERS[n].format(fid)}: {seen[(fid, n, 'reported')][0]:.0f} Hz "
                f"p99 {seen[(fid, n, 'reported')][1]:.2f} ms" for n in self.READERS))


if __name__ == "__main__":
    unittest.main(verbosity=2)
