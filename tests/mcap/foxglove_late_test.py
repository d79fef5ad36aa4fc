#!/usr/bin/python3
"""A Foxglove client that comes late gets the latched samples and the world's clock, live and in a
replay (@foxglove/ws-protocol's client, tests/mcap/foxglove_late_client.mjs).

1. Live: a realtime run (hold_4f, 4 fingers, 7 s, finger 1 leaves at 2 s) with `palm_launch.py
   --foxglove 0 --record run.mcap --record run.csv`. The client subscribes once the server's time
   has reached 3 s (long after the descriptors were published, after finger 1 left):
   - the layout deploy/foxglove/palm_layout.json names only advertised topics and every message
     path of its panels resolves to a number in the channel's omgidl schema (layout_check.mjs);
   - serverInfo offers the capability "time"; the time frames never go back and each is a step of
     the world's CSV times the scenario's time step;
   - before the first object state it has the descriptors of fingers 0, 2 and 3 (latched; finger
     1's, disposed, is forgotten) and the diagnostics of the world and of fingers 0, 2, 3 (and not
     of finger 1);
   - each object state's message time is its step times the time step.
2. Replay: `palm_launch.py --replay run.mcap --foxglove 0` in another domain; the client subscribes
   once the time has reached 1 s: it gets the 4 recorded descriptors before the first object state,
   and every time frame is a recorded step (the recording's clock).

  foxglove_late_test.py BUILD_DIR SOURCE_DIR
Exit 77 (skipped) when Node.js or the npm packages (npm ci in tests/mcap) are missing.
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile

from live_view import Checks, short_scenario, wait_port

BUILD, SRC = sys.argv[1], sys.argv[2]
DOMAIN = 110 + os.getpid() % 90
CLIENT = os.path.join(SRC, "tests/mcap/foxglove_late_client.mjs")
LAUNCH = os.path.join(SRC, "deploy/palm_launch.py")
PERIOD_NS = 5_000_000
checks = Checks("foxglove_late_test")
expect = checks.expect


def run_with_client(args, logs, after_s, layout=None):
    """Starts the launcher with `args`, runs the late client against its palm_foxglove, waits for
    both; returns the client's JSON (None when it printed none)."""
    runner = subprocess.Popen([sys.executable, LAUNCH, "--build", BUILD, "--logs", logs, "--foxglove", "0",
                               "--timeout", "90"] + args,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    client = None
    try:
        port = wait_port(os.path.join(logs, "foxglove.log"), runner, 30)
        expect(port is not None, f"palm_foxglove did not say where it serves ({args})")
        if port is not None:
            r = subprocess.run(["node", "--experimental-websocket", "--no-warnings", CLIENT,
                                f"ws://127.0.0.1:{port}", str(after_s), "50"] + ([layout] if layout else []),
                               capture_output=True, text=True, timeout=70)
            expect(r.returncode == 0, f"the client ended with {r.returncode}: {r.stderr[-2000:]} {r.stdout[-1500:]}")
            if r.stdout.strip().startswith("{"):
                client = json.loads(r.stdout)
        log, _ = runner.communicate(timeout=120)
        expect(runner.returncode == 0, f"the launcher ended with {runner.returncode}:\n{log[-3000:]}")
        runner = None
    finally:
        if runner is not None:
            runner.terminate()
            runner.communicate(timeout=30)
    return client


def check_clock(client, steps, what):
    times = [int(t) for t in client["times"]]
    expect(len(times) >= 10, f"{what}: {len(times)} time frames")
    expect(all(b >= a for a, b in zip(times, times[1:])), f"{what}: the time went back: {times[:20]}")
    off = [t for t in times if t % PERIOD_NS != 0 or t // PERIOD_NS not in steps]
    expect(not off, f"{what}: {len(off)} time frames are no step of the run, first {off[:3]}")
    states = client["states"]
    wrong = [s for s in states if int(s["timestamp"]) != int(s["step"]) * PERIOD_NS]
    expect(len(states) >= 50 and not wrong, f"{what}: object states stamped off their step: {wrong[:3]}")
    expect(int(client["subscribed_at"] or 0) >= 0, f"{what}: never subscribed")


def main():
    if shutil.which("node") is None or not os.path.isdir(
            os.path.join(SRC, "tests/mcap/node_modules/@foxglove/ws-protocol")):
        print("foxglove_late_test: skipped: needs Node.js and @foxglove/ws-protocol (npm ci --prefix tests/mcap)")
        return 77
    tmp = tempfile.mkdtemp(prefix="palm_foxglove_late_")
    try:
        scenario = short_scenario(SRC, tmp, 7, "\nfingers:\n  - {id: 1, leave_time: 2.0}\n")
        mcap, csv_path = os.path.join(tmp, "run.mcap"), os.path.join(tmp, "run.csv")

        live = run_with_client(["--scenario", scenario, "--clock", "realtime", "--domain", str(DOMAIN),
                                "--record", mcap, "--record", csv_path], os.path.join(tmp, "live"), 3.0,
                               layout=os.path.join(SRC, "deploy/foxglove/palm_layout.json"))
        if live is None or not os.path.exists(csv_path):
            expect(False, "no client output or no CSV from the live run")
            return 1
        with open(csv_path) as f:
            steps = {int(row["step"]) for row in csv.DictReader(f)}
        expect("time" in live.get("server", {}).get("capabilities", []), f"serverInfo {live.get('server')}")
        expect(int(live["subscribed_at"]) >= 3_000_000_000, f"subscribed at {live['subscribed_at']}")
        check_clock(live, steps, "live")
        latched = sorted(d["finger_id"] for d in live["before_first_state"]["descriptors"])
        expect(latched == [0, 2, 3], f"live: descriptors before the first object state {latched}")
        nodes = set(live["before_first_state"]["diagnostics"])
        expect({"palm_world", "palm_finger_0", "palm_finger_2", "palm_finger_3"} <= nodes and
               "palm_finger_1" not in nodes, f"live: diagnostics before the first object state {sorted(nodes)}")
        lay = live.get("layout", {})
        expect(lay.get("panels") == 5 and lay.get("paths", 0) >= 16 and not lay.get("errors") and
               {"palm/scene", "palm/object/state", "palm/object/reference", "palm/object/wrench",
                "palm/finger/state"} <= set(lay.get("topics", [])),
               f"deploy/foxglove/palm_layout.json against the advertised channels: {lay}")
        print(f"foxglove_late_test: layout: {lay.get('panels')} panels, {lay.get('paths')} paths resolved", flush=True)
        print(f"foxglove_late_test: live: latched descriptors {latched}, diagnostics {sorted(nodes)}, "
              f"{live['time_frames']} time frames", flush=True)

        replayed = run_with_client(["--scenario", scenario, "--replay", mcap, "--domain", str(DOMAIN + 1)],
                                   os.path.join(tmp, "replay"), 1.0)
        if replayed is None:
            return 1
        check_clock(replayed, steps, "replay")
        latched = sorted(d["finger_id"] for d in replayed["before_first_state"]["descriptors"])
        expect(latched == [0, 1, 2, 3], f"replay: descriptors before the first object state {latched}")
        expect("palm_world" in replayed["before_first_state"]["diagnostics"],
               f"replay: diagnostics before the first object state {replayed['before_first_state']['diagnostics']}")
        with open(os.path.join(tmp, "replay", "foxglove.out")) as f:
            lines = [l for l in f.read().splitlines() if l.startswith('{"palm_foxglove"')]
        end = json.loads(lines[-1])["palm_foxglove"] if lines else {}
        expect(end.get("latched_sent", 0) >= 5 and end.get("times_sent", 0) >= 10, f"palm_foxglove's counts {end}")
        print(f"foxglove_late_test: replay: latched descriptors {latched}, {replayed['time_frames']} time frames; "
              f"palm_foxglove: {end}", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return int(checks.failed())


if __name__ == "__main__":
    sys.exit(main())
