#!/usr/bin/python3
"""palm_foxglove during a run, seen by the Foxglove WebSocket client of @foxglove/ws-protocol.

A realtime run (hold_4f, 4 fingers, 8 s, Fast DDS) started with `palm_launch.py --foxglove 0
--record run.csv` (palm_foxglove on a free port of 127.0.0.1, and the world's CSV).
tests/mcap/foxglove_client.mjs connects during the run:
- a connection that offers no subprotocol is refused;
- serverInfo, then every palm topic advertised with encoding cdr and its omgidl schema
  (palm::Type), and palm/scene as foxglove.SceneUpdate in JSON;
- a request that is not JSON and a subscription to a channel that does not exist are answered with
  status errors (and counted by palm_foxglove);
- the object states it decodes with the advertised schema equal the world's CSV rows of the same
  steps to the last bit; each scene's object entity (step, x, y, theta in its metadata, its centre)
  equals the CSV row of its step; the scenes hold the 4 fingers, each with its 32-point workspace
  loop and its linkage, and contact-force arrows while the object is held;
- after an unsubscribe, no object state comes while more scenes do;
- garbage instead of a handshake, and a malformed frame after one, close their connections
  (before the client connects: the server serves on).

  foxglove_test.py BUILD_DIR SOURCE_DIR
Exit 77 (skipped) when Node.js or the npm packages (npm ci in tests/mcap) are missing.
"""
import csv
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time

from live_view import Checks, wait_port

BUILD, SRC = sys.argv[1], sys.argv[2]
DOMAIN = 100 + os.getpid() % 101
CLIENT = os.path.join(SRC, "tests/mcap/foxglove_client.mjs")
checks = Checks("foxglove_test")
expect = checks.expect


def bad_frames(port):
    """Garbage instead of a handshake, and an unmasked (client frames must be masked) frame with a
    length past its bytes after a valid handshake: the server closes each connection."""
    closed = []
    for after_handshake in (False, True):
        with socket.create_connection(("127.0.0.1", port), timeout=10) as s:
            if after_handshake:
                s.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                          b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
                          b"Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n\r\n")
                head = s.recv(4096)
                expect(head.startswith(b"HTTP/1.1 101"), f"the handshake was answered {head[:40]!r}")
                s.sendall(bytes([0x81, 0x7e, 0xff, 0xff]) + b"x" * 8)
            else:
                s.sendall(b"\x16\x03\x01\x00\xff" + bytes(range(256)) + b"\r\n\r\n")
            try:
                while s.recv(4096):
                    pass  # whatever it answers (an HTTP error, a close frame), then the end
                closed.append(True)
            except socket.timeout:
                closed.append(False)
    expect(closed == [True, True], f"connections with bad frames closed by the server: {closed}")


def main():
    if shutil.which("node") is None or not os.path.isdir(
            os.path.join(SRC, "tests/mcap/node_modules/@foxglove/ws-protocol")):
        print("foxglove_test: skipped: needs Node.js and @foxglove/ws-protocol (npm ci --prefix tests/mcap)")
        return 77
    tmp = tempfile.mkdtemp(prefix="palm_foxglove_")
    runner = None
    try:
        scenario = os.path.join(tmp, "hold.yaml")
        with open(os.path.join(SRC, "deploy/scenarios/hold_4f.yaml")) as f:
            text = re.sub(r"(?m)^duration: .*$", "duration: 8", f.read())
        with open(scenario, "w") as f:
            f.write(text)
        logs = os.path.join(tmp, "logs")
        csv_path = os.path.join(tmp, "run.csv")
        runner = subprocess.Popen([sys.executable, os.path.join(SRC, "deploy/palm_launch.py"), "--scenario",
                                   scenario, "--build", BUILD, "--clock", "realtime", "--domain", str(DOMAIN),
                                   "--logs", logs, "--foxglove", "0", "--record", csv_path, "--timeout", "90"],
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        port = wait_port(os.path.join(logs, "foxglove.log"), runner, 30)
        expect(port is not None, "palm_foxglove did not say where it serves")
        client = None
        if port is not None:
            t0 = time.monotonic()
            bad_frames(port)
            print(f"foxglove_test: bad frames checked in {time.monotonic() - t0:.2f} s", flush=True)
            r = subprocess.run(["node", "--experimental-websocket", "--no-warnings", CLIENT, f"ws://127.0.0.1:{port}"],
                               capture_output=True, text=True, timeout=60)
            expect(r.returncode == 0, f"the client ended with {r.returncode}: {r.stderr[-2000:]} {r.stdout[-2000:]}")
            client = json.loads(r.stdout) if r.stdout.strip().startswith("{") else None
        log, _ = runner.communicate(timeout=120)
        expect(runner.returncode == 0, f"the run ended with {runner.returncode}:\n{log[-3000:]}")
        runner = None
        if client is None:
            return 1
        rows = {}
        with open(csv_path) as f:
            for row in csv.DictReader(f):
                rows[int(row["step"])] = (float(row["x"]), float(row["y"]), float(row["theta"]))

        expect(client["refused_without_subprotocol"], "a connection without the subprotocol was accepted")
        expect(client.get("server", {}).get("name") == "palm_foxglove", f"serverInfo {client.get('server')}")
        channels = {c["topic"]: c for c in client.get("channels", [])}
        palm = [c for t, c in channels.items() if t.startswith("palm/") and t != "palm/scene"]
        expect(len(palm) == 10 and all(c["encoding"] == "cdr" and c["schemaEncoding"] == "omgidl" and
                                      c["schemaName"].startswith("palm::") for c in palm),
               f"the palm topics advertised: {channels}")
        scene_ch = channels.get("palm/scene", {})
        expect(scene_ch.get("schemaName") == "foxglove.SceneUpdate" and scene_ch.get("encoding") == "json" and
               scene_ch.get("schemaEncoding") == "jsonschema", f"palm/scene advertised as {scene_ch}")
        errors = [s for s in client["statuses"] if s["level"] == 2]
        expect(len(errors) >= 3 and any("not JSON" in s["message"] for s in errors) and
               any("no channel" in s["message"] for s in errors), f"status errors {client['statuses']}")

        states = client["states"]
        shared = [s for s in states if s["step"] in rows]
        differ = [s for s in shared if (s["x"], s["y"], s["theta"]) != rows[s["step"]]]
        expect(len(states) >= 100 and len(shared) >= 0.95 * len(states),
               f"{len(shared)} of {len(states)} object states over WebSocket are steps of the CSV")
        expect(not differ, f"{len(differ)} object states differ from the CSV, first {differ[:2]}")

        scenes = [s for s in client["scenes"] if "object" in s]
        scene_shared = [s for s in scenes if s["object"]["step"] in rows]
        scene_differ = [s for s in scene_shared
                        if (float(s["object"]["x"]), float(s["object"]["y"]), float(s["object"]["theta"]))
                        != rows[s["object"]["step"]] or
                        abs(s["object"]["centre"]["x"] - rows[s["object"]["step"]][0]) > 1e-9 or
                        abs(s["object"]["centre"]["y"] - rows[s["object"]["step"]][1]) > 1e-9]
        expect(len(scenes) >= 20 and len(scene_shared) >= 0.9 * len(scenes),
               f"{len(scene_shared)} of {len(scenes)} scenes show a step of the CSV")
        expect(not scene_differ, f"{len(scene_differ)} scenes' object differs from the CSV, first {scene_differ[:1]}")
        last = scenes[-1] if scenes else {}
        expect(last.get("fingers") == 4 and last.get("workspace_points") == [32] * 4 and
               last.get("linkage_points", []).count(5) == 4 and last.get("object", {}).get("outline_points") == 64,
               f"the last scene: {last}")
        expect(any(s["arrows"] >= 3 for s in scenes), f"no scene with 3 contact forces: {[s['arrows'] for s in scenes]}")
        expect(client["after_unsubscribe"] == 0, f"{client['after_unsubscribe']} object states after the unsubscribe")

        with open(os.path.join(logs, "foxglove.out")) as f:
            lines = [l for l in f.read().splitlines() if l.startswith('{"palm_foxglove"')]
        end = json.loads(lines[-1])["palm_foxglove"] if lines else {}
        expect(end.get("bad_requests", 0) >= 3 and end.get("messages_sent", 0) >= len(states) and
               end.get("scenes_sent", 0) >= len(scenes) and end.get("clients") == 2 and
               end.get("bad_connections", 0) >= 3,
               f"palm_foxglove's counts {end}")
        print(f"foxglove_test: {len(shared)} object states and {len(scene_shared)} scenes over WebSocket equal the "
              f"run's CSV; palm_foxglove: {end}", flush=True)
    finally:
        stop(runner)
        shutil.rmtree(tmp, ignore_errors=True)
    return int(checks.failed())


def stop(launcher):
    """Ends a launcher still running (on SIGTERM it stops every node it started, by PID)."""
    if launcher is not None:
        launcher.terminate()
        launcher.communicate(timeout=30)


if __name__ == "__main__":
    sys.exit(main())
