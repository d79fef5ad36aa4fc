#!/usr/bin/python3
"""palm_record read back by the official MCAP library (@mcap/core, tests/mcap/check_mcap.mjs).

1. A realtime run (hold_4f, 4 fingers, 3 s, --dds mixed: nodes on both vendors) recorded with
   `palm_launch.py --record FILE.mcap --record FILE.csv` (palm_record, and the world's own CSV):
   the file reads through its summary and index; it has one omgidl schema per palm type holding
   idl/palm.idl, each parsed by @foxglove/omgidl-parser, one cdr channel per topic, every message
   decoded by @foxglove/omgidl-serialization with its channel's schema, nearly every object state
   the world published, every finger on each per-finger topic (the decoded finger_id), CDR_LE
   headers, and statistics that count what was read; read record by record it ends with its
   footer. The decoded object poses (step, x, y, theta) equal the world's CSV rows of the same
   steps to the last bit.
2. palm_replay publishes that recording's world streams (object states, joint states) into a
   fresh domain at 4x its pace while palm_record records them: the new file's messages are the
   recorded ones, byte for byte and in order (at least 90% of them: the recorder reads best-effort).
3. A recorder SIGKILLed mid-run: the file reads record by record up to its last complete chunk
   (more than a second of object states), and has no footer.

  record_test.py BUILD_DIR SOURCE_DIR
Exit 77 (skipped) when Node.js or the MCAP library (npm ci in tests/mcap) is missing.
"""
import csv
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

BUILD, SRC = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(SRC, "deploy"))
import palm_proc  # noqa: E402 (executable(): where the build's executables are)
DOMAIN = 100 + os.getpid() % 101  # a domain of its own, 100..200
CHECK = os.path.join(SRC, "tests/mcap/check_mcap.mjs")
TYPES = {"palm::ObjectState", "palm::ObjectReference", "palm::WrenchCommand", "palm::FingerDescriptor",
         "palm::FingerCommand", "palm::FingerState", "palm::FingerActuation", "palm::JointState",
         "palm::NodeDiagnostics", "palm::GraspFeasibility"}
PER_FINGER = ["palm/finger/command", "palm/finger/state", "palm/finger/actuation", "palm/finger/joint_state",
              "palm/finger/descriptor"]
failures = []


def expect(ok, what):
    if not ok:
        failures.append(what)
        print(f"record_test: FAILED: {what}", flush=True)


def check(path, *args):
    r = subprocess.run(["node", CHECK, path, *args], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        return None, r.stderr.strip()
    return json.loads(r.stdout), ""


def compare_poses(mcap, csv_path, steps):
    """The object poses decoded from the MCAP equal the world's CSV rows of the same steps."""
    r = subprocess.run(["node", CHECK, mcap, "--poses"], capture_output=True, text=True, timeout=120)
    expect(r.returncode == 0, f"--poses: {r.stderr.strip()}")
    decoded = {}
    for line in r.stdout.split():
        step, x, y, theta = line.split(",")
        decoded[int(step)] = (float(x), float(y), float(theta))
    rows = {}
    with open(csv_path) as f:
        for row in csv.DictReader(f):
            rows[int(row["step"])] = (float(row["x"]), float(row["y"]), float(row["theta"]))
    shared = sorted(decoded.keys() & rows.keys())
    differ = [k for k in shared if decoded[k] != rows[k]]
    expect(len(rows) >= 0.99 * steps and len(shared) >= 0.9 * len(rows),
           f"{len(shared)} steps in both the MCAP ({len(decoded)}) and the CSV ({len(rows)}) of {steps}")
    expect(not differ, f"{len(differ)} of {len(shared)} decoded object poses differ from the CSV, first "
           f"{[(k, decoded[k], rows[k]) for k in differ[:2]]}")
    print(f"record_test: {len(shared)} object poses decoded from the MCAP equal the world's CSV", flush=True)


def launch(tmp, scenario, extra):
    cmd = [sys.executable, os.path.join(SRC, "deploy/palm_launch.py"), "--scenario", scenario,
           "--build", BUILD, "--clock", "realtime", "--dds", "mixed", "--domain", str(DOMAIN),
           "--logs", os.path.join(tmp, "logs"), "--timeout", "60"] + extra
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=150)
    m = re.search(r"palm_launch: world: (\d+) steps, object (held|dropped)", r.stdout)
    return r.returncode, (int(m.group(1)) if m else 0), r.stdout + r.stderr


def main():
    if shutil.which("node") is None or not os.path.isdir(os.path.join(SRC, "tests/mcap/node_modules/@mcap/core")):
        print("record_test: skipped: needs Node.js and the MCAP library (npm ci --prefix tests/mcap)")
        return 77
    tmp = tempfile.mkdtemp(prefix="palm_mcap_")
    recorder = runner = None
    try:
        scenario = os.path.join(tmp, "hold.yaml")
        with open(os.path.join(SRC, "deploy/scenarios/hold_4f.yaml")) as f:
            text = re.sub(r"(?m)^duration: .*$", "duration: 3", f.read())
        with open(scenario, "w") as f:
            f.write(text)

        # 1. A recorded run, closed cleanly by the launcher's SIGTERM.
        mcap = os.path.join(tmp, "run.mcap")
        csv_path = os.path.join(tmp, "run.csv")
        rc, steps, log = launch(tmp, scenario, ["--record", mcap, "--record", csv_path])
        expect(rc == 0 and steps > 0, f"the recorded run ended with {rc} after {steps} steps:\n{log[-3000:]}")
        out, err = check(mcap)
        expect(out is not None, f"the official reader refused the file: {err}")
        if out is not None:
            names = {s["name"] for s in out["schemas"]}
            expect(names == TYPES, f"schemas {sorted(names)}")
            expect(all(s["encoding"] == "omgidl" and s["palm_idl"] and s["parsed_types"] == 13
                       for s in out["schemas"]),
                   f"every schema omgidl with the text of idl/palm.idl, its 13 types parsed: {out['schemas']}")
            expect(len(out["channels"]) == 10 and all(c["message_encoding"] == "cdr" for c in out["channels"]),
                   f"channels {out['channels']}")
            topics = out["topics"]
            states = topics.get("palm/object/state", {}).get("messages", 0)
            expect(states >= 0.9 * steps, f"{states} object states recorded of {steps} steps")
            for t in PER_FINGER:
                ids = topics.get(t, {}).get("finger_ids")
                expect(ids == [0, 1, 2, 3], f"{t}: fingers {ids}")
            expect(all(t["cdr_le"] for t in topics.values()), "every message's CDR header CDR_LE")
            undecoded = {k: (t["undecoded"], t.get("first_error")) for k, t in topics.items() if t["undecoded"]}
            expect(not undecoded and all(t["decoded"] == t["messages"] for t in topics.values()),
                   f"messages the omgidl reader did not decode: {undecoded}")
            total = sum(t["messages"] for t in topics.values())
            expect(out["statistics_messages"] == total, f"statistics {out['statistics_messages']} of {total} read")
            expect(out["chunks"] >= 2, f"{out['chunks']} chunks")
            print(f"record_test: {total} messages in {out['chunks']} chunks, {states} object states of "
                  f"{steps} steps", flush=True)
            compare_poses(mcap, csv_path, steps)
            s, err = check(mcap, "--stream")
            expect(s is not None and s["complete"] and
                   sum(t["messages"] for t in s["topics"].values()) == total,
                   f"read record by record: {err or (s['complete'], s['topics'].keys())}")

        # 2. The world's streams replayed at 4x into another domain and recorded again.
        replayed = os.path.join(tmp, "replayed.mcap")
        other = DOMAIN + 20 if DOMAIN + 20 <= 230 else DOMAIN - 20
        recorder = subprocess.Popen([palm_proc.executable("palm_record", BUILD), "--out", replayed,
                                     "--dds", "fastdds", "--domain", str(other)],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        world_topics = ["palm/object/state", "palm/finger/joint_state"]
        r = subprocess.run([palm_proc.executable("palm_replay", BUILD), "--in", mcap, "--dds", "cyclone",
                            "--domain", str(other), "--topics", ",".join(world_topics), "--speed", "4",
                            "--wait-readers", "1"], capture_output=True, text=True, timeout=120)
        recorder.send_signal(signal.SIGTERM)
        recorder.wait(timeout=20)
        recorder = None
        expect(r.returncode == 0, f"palm_replay ended with {r.returncode}: {r.stderr[-2000:]}")
        for t in world_topics:
            a = subprocess.run(["node", CHECK, mcap, "--dump", t], capture_output=True, text=True).stdout.split()
            b = subprocess.run(["node", CHECK, replayed, "--dump", t], capture_output=True, text=True).stdout.split()
            it = iter(a)
            in_order = all(any(x == y for y in it) for x in b)  # b is a subsequence of a
            expect(in_order and len(b) >= 0.9 * len(a),
                   f"{t}: {len(b)} of {len(a)} replayed messages recorded again, in order and equal: {in_order}")
            print(f"record_test: replayed {t}: {len(b)} of {len(a)} messages back byte for byte", flush=True)

        # 3. A recorder SIGKILLed while the run goes on.
        killed = os.path.join(tmp, "killed.mcap")
        recorder = subprocess.Popen([palm_proc.executable("palm_record", BUILD), "--out", killed,
                                     "--dds", "cyclone", "--domain", str(DOMAIN)],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        runner = subprocess.Popen([sys.executable, os.path.join(SRC, "deploy/palm_launch.py"),
                                   "--scenario", scenario, "--build", BUILD, "--clock", "realtime",
                                   "--domain", str(DOMAIN), "--logs", os.path.join(tmp, "logs2"),
                                   "--timeout", "60"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  text=True)
        # Killed once the file holds more than a second of the run (chunks go out every 0.5 s).
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and runner.poll() is None:
            s, _ = check(killed, "--stream") if os.path.exists(killed) and os.path.getsize(killed) > 0 else (None, "")
            if s and s["topics"].get("palm/object/state", {}).get("messages", 0) > 250:
                break
            time.sleep(0.2)
        os.kill(recorder.pid, signal.SIGKILL)
        recorder.wait(timeout=10)
        recorder = None
        runner.communicate(timeout=120)
        runner = None
        s, err = check(killed, "--stream")
        expect(s is not None, f"the killed recorder's file does not read record by record: {err}")
        if s is not None:
            states = s["topics"].get("palm/object/state", {}).get("messages", 0)
            expect(states > 200, f"{states} object states read from the killed recorder's file")
            expect(not s["complete"], "the killed recorder's file has no footer")
            print(f"record_test: SIGKILLed recorder: {states} object states readable", flush=True)
        indexed, _ = check(killed)
        expect(indexed is None, "the indexed reader refuses a file without its summary")
    finally:
        if recorder is not None:
            recorder.kill()
            recorder.wait(timeout=10)
        if runner is not None:  # the launcher stops every node it started on SIGTERM
            runner.terminate()
            runner.communicate(timeout=30)
        shutil.rmtree(tmp, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
