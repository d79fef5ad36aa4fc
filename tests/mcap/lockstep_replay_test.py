#!/usr/bin/python3
"""A lockstep recording replayed into a live coordinator reproduces its commands bit for bit.

1. A lockstep run (hold_4f, 4 fingers, 1 s = 200 steps, Fast DDS) recorded with
   `palm_launch.py --clock lockstep --record FILE.mcap`.
2. A fresh palm_coordinator (lockstep, Cyclone DDS) in another domain, and palm_replay stepping
   every input of the coordinator from that recording into it in lockstep: the world's object
   states, the planner's wrenches, the fingers' states and descriptors (`--lockstep
   palm/finger/command`: each step's inputs, then a wait for the coordinator's commands of that
   step). Every command the coordinator sends equals the recorded one, its CDR bytes but the
   writer's wall-clock stamp_ns (palm_replay compares them; nearly every step of the run is
   compared, none differs, none is missing).
3. The same, cross-checked apart from palm_replay: palm_record records the replay's domain, and
   the official MCAP reader (check_mcap.mjs --commands) lists the commands of both files: the
   commands of every (finger, step) the two recordings share are equal, and they share nearly all.
4. A control: a coordinator given other gains (QP min_normal_force 1.5 N instead of 1.0, free
   damping 4 instead of 3) is replayed the same inputs: its commands differ (the comparison can
   fail).

  lockstep_replay_test.py BUILD_DIR SOURCE_DIR
Exit 77 (skipped) when Node.js or the MCAP library (npm ci in tests/mcap) is missing.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile

BUILD, SRC = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(SRC, "deploy"))
import palm_proc  # noqa: E402 (executable(): where the build's executables are)
DOMAIN = 100 + os.getpid() % 101  # a domain of its own, 100..200, and DOMAIN + 20 (or - 20)
OTHER = DOMAIN + 20 if DOMAIN + 20 <= 230 else DOMAIN - 20
CHECK = os.path.join(SRC, "tests/mcap/check_mcap.mjs")
INPUTS = ["palm/object/state", "palm/object/wrench", "palm/finger/state", "palm/finger/descriptor"]
failures = []


def expect(ok, what):
    if not ok:
        failures.append(what)
        print(f"lockstep_replay_test: FAILED: {what}", flush=True)


def commands(path):
    """{(finger, step): hex of the CDR bytes with stamp_ns zero} of a recording (the last of each)."""
    r = subprocess.run(["node", CHECK, path, "--commands"], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        return None
    out = {}
    for line in r.stdout.split():
        finger, step, data = line.split(",")
        out[(int(finger), int(step))] = data
    return out


def scenario_with(tmp, name, min_normal_force, free_damping):
    path = os.path.join(tmp, name)
    with open(os.path.join(SRC, "deploy/scenarios/hold_4f.yaml")) as f:
        text = re.sub(r"(?m)^duration: .*$", "duration: 1", f.read())
    text = text.replace("qp: {min_normal_force: 1.0}", f"qp: {{min_normal_force: {min_normal_force}}}")
    text = text.replace("free_damping: 3.0", f"free_damping: {free_damping}")
    assert f"min_normal_force: {min_normal_force}" in text and f"free_damping: {free_damping}" in text
    with open(path, "w") as f:
        f.write(text)
    return path


def replay_into_coordinator(tmp, scenario, mcap, record_to=None):
    """A live coordinator on OTHER, the recording's inputs stepped into it; palm_replay's JSON."""
    started = []
    try:
        started.append(subprocess.Popen(
            [palm_proc.executable("palm_coordinator", BUILD), "--config", scenario,
             "--clock", "lockstep", "--dds", "cyclone", "--domain", str(OTHER)],
            stdout=subprocess.DEVNULL, stderr=open(os.path.join(tmp, "coordinator.log"), "a")))
        if record_to:
            started.append(subprocess.Popen(
                [palm_proc.executable("palm_record", BUILD), "--out", record_to, "--dds", "fastdds",
                 "--domain", str(OTHER)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        # Every input topic matched by the coordinator (and the recorder) before the first step.
        r = subprocess.run([palm_proc.executable("palm_replay", BUILD), "--in", mcap, "--dds", "fastdds",
                            "--domain", str(OTHER), "--topics", ",".join(INPUTS),
                            "--lockstep", "palm/finger/command", "--wait-readers", "2" if record_to else "1",
                            "--wait-timeout", "30"], capture_output=True, text=True, timeout=240)
        expect(r.returncode == 0, f"palm_replay ended with {r.returncode}: {r.stderr[-2000:]}")
        lines = [l for l in r.stdout.splitlines() if l.startswith('{"palm_replay"')]
        return json.loads(lines[-1])["palm_replay"] if lines else None
    finally:
        for p in reversed(started):  # the recorder first: it closes its file on SIGTERM
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)


def main():
    if shutil.which("node") is None or not os.path.isdir(os.path.join(SRC, "tests/mcap/node_modules/@mcap/core")):
        print("lockstep_replay_test: skipped: needs Node.js and the MCAP library (npm ci --prefix tests/mcap)")
        return 77
    tmp = tempfile.mkdtemp(prefix="palm_lockstep_replay_")
    try:
        scenario = scenario_with(tmp, "hold.yaml", "1.0", "3.0")
        # 1. The lockstep run, recorded.
        mcap = os.path.join(tmp, "run.mcap")
        r = subprocess.run([sys.executable, os.path.join(SRC, "deploy/palm_launch.py"), "--scenario", scenario,
                            "--build", BUILD, "--clock", "lockstep", "--dds", "fastdds", "--domain", str(DOMAIN),
                            "--logs", os.path.join(tmp, "logs"), "--record", mcap, "--timeout", "120"],
                           capture_output=True, text=True, timeout=180)
        m = re.search(r"palm_launch: world: (\d+) steps", r.stdout)
        steps = int(m.group(1)) if m else 0
        expect(r.returncode == 0 and steps == 200, f"the lockstep run ended with {r.returncode} after {steps} "
               f"steps:\n{(r.stdout + r.stderr)[-3000:]}")
        recorded = commands(mcap)
        expect(recorded is not None and len(recorded) >= 0.95 * 4 * steps,
               f"{len(recorded or {})} commands recorded of {4 * steps}")

        # 2. Replayed into a live coordinator, stepped: palm_replay compares every step's commands.
        replayed_mcap = os.path.join(tmp, "replayed.mcap")
        out = replay_into_coordinator(tmp, scenario, mcap, record_to=replayed_mcap)
        expect(out is not None, "palm_replay printed no result")
        if out is not None:
            ls = out["lockstep"]
            print(f"lockstep_replay_test: {ls['steps']} steps replayed, commands: {ls['answers_equal']} equal, "
                  f"{ls['answers_differ']} differ, {ls['answers_missing']} missing, {ls['resends']} resends "
                  f"({out['seconds']:.2f} s)", flush=True)
            expect(ls["steps"] >= 0.95 * steps, f"{ls['steps']} steps replayed of {steps}")
            expect(ls["answers_differ"] == 0 and ls["answers_missing"] == 0,
                   f"commands differ or are missing: {ls}")
            expect(ls["answers_equal"] >= 0.95 * 4 * steps, f"{ls['answers_equal']} commands equal of {4 * steps}")
            expect(out["refused"] == 0, f"{out['refused']} messages refused")

        # 3. The same, read by the official reader from a recording of the replay's domain.
        again = commands(replayed_mcap)
        expect(again is not None, "the replay's recording does not read")
        if recorded and again:
            shared = recorded.keys() & again.keys()
            differ = sorted(k for k in shared if recorded[k] != again[k])
            expect(not differ, f"{len(differ)} of {len(shared)} commands differ, first (finger, step) {differ[:3]}")
            expect(len(shared) >= 0.9 * len(recorded), f"{len(shared)} commands in both recordings of {len(recorded)}")
            print(f"lockstep_replay_test: official reader: {len(shared)} commands in both recordings, "
                  f"{len(differ)} differ", flush=True)

        # 4. The control: another coordinator's commands differ from the recorded ones.
        other = replay_into_coordinator(tmp, scenario_with(tmp, "other.yaml", "1.5", "4.0"), mcap)
        if other is not None:
            ls = other["lockstep"]
            expect(ls["answers_differ"] > 0, f"a coordinator with other gains gave equal commands: {ls}")
            print(f"lockstep_replay_test: control (other gains): {ls['answers_differ']} commands differ, "
                  f"{ls['answers_equal']} equal", flush=True)
        if failures:
            with open(os.path.join(tmp, "coordinator.log")) as f:
                print("coordinator log:\n" + f.read()[-3000:])
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
