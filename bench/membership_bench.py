#!/usr/bin/python3
"""Discovery and failure timings of palm's node set, repeated (realtime, 200 Hz).

For each vendor case (all Fast DDS; all Cyclone; Fast DDS world/planner/coordinator with Cyclone
fingers) it starts a node set holding the object with fingers 0, 1, 2 of
deploy/scenarios/hold_4f.yaml, then repeats with finger 3:

  join     start the finger process; time from the process start to the first command the
           coordinator sends it (the chain is complete then: the world simulates the finger, the
           coordinator has its descriptor and state)
  SIGTERM  (every other repetition) signal the finger; exclusion = signal to the arrival of the
           last command for it; out of the set = signal to the coordinator disposing its command
           instance (the finger said LEAVING)
  SIGKILL  (the other repetitions) kill the finger; exclusion = kill to the last command (the
           coordinator leaves a finger whose state misses its deadline out of the distribution);
           out of the set = kill to the command instance disposed (lease / liveliness)

Observation without sleeps: palm_membership_probe (a DDS reader of the command topic, vendor of
the coordinator) prints the arrival of each finger's first command, its silence (no command for
0.2 s, with the arrival time of the last one) and the end of its command instance, stamped with
CLOCK_MONOTONIC, the clock of time.monotonic_ns() here. This is the method of the node-set tests
(tests/integration/nodes_test.cc: first and last command seen by an observer participant).

Every wait has a bound; every process started is ended by PID (SIGTERM, then SIGKILL), also on
error or Ctrl-C. DDS traffic stays on 127.0.0.1 (--network loopback), a random domain id in
100..200 per case. Writes a section of BENCHMARKS.md between the markers below and a JSON file.

    /usr/bin/python3 bench/membership_bench.py [--build build] [--reps 20] [--case-seconds 75]
"""

import argparse
import json
import os
import queue
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import benchlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "deploy"))
import palm_proc  # noqa: E402 (deploy/, where the launcher has it)
BEGIN, END = "<!-- membership:begin -->", "<!-- membership:end -->"
SCENARIO = os.path.join(ROOT, "deploy/scenarios/hold_4f.yaml")
CHURN = 3  # the finger that joins and leaves; 0, 1, 2 hold the object

# name -> vendors of (world, planner, coordinator, fingers)
CASES = [
    ("fastdds", dict(world="fastdds", planner="fastdds", coordinator="fastdds", finger="fastdds")),
    ("cyclone", dict(world="cyclone", planner="cyclone", coordinator="cyclone", finger="cyclone")),
    ("mixed: Fast DDS world/planner/coordinator, Cyclone fingers",
     dict(world="fastdds", planner="fastdds", coordinator="fastdds", finger="cyclone")),
]


# SIGINT / SIGTERM set it: the case in progress ends (its processes stopped by PID), nothing is written.
STOP = palm_proc.StopFlag()


class Probe:
    """palm_membership_probe's events, read on a thread into a queue."""

    def __init__(self, proc):
        self.events = queue.Queue()
        self.thread = threading.Thread(target=self._read, args=(proc,), daemon=True)
        self.thread.start()

    def _read(self, proc):
        for line in proc.stdout:
            line = line.strip()
            if line.startswith("{"):
                try:
                    self.events.put(json.loads(line))
                except ValueError:
                    pass

    def wait(self, pred, timeout):
        """The first event with pred(event) within timeout seconds, else None (others dropped)."""
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            if left <= 0 or STOP:
                return None
            try:
                ev = self.events.get(timeout=min(left, 0.1))
            except queue.Empty:
                continue
            if pred(ev):
                return ev

    def drain(self):
        out = []
        while True:
            try:
                out.append(self.events.get_nowait())
            except queue.Empty:
                return out


def run_case(build, name, v, reps, case_seconds, tmp, security=None):
    """One vendor case; `security`: a deploy/security/make_pki.sh directory every node and the
    probe (as "monitor") authenticate with."""
    exe = lambda n: palm_proc.executable(n, build)
    domain = random.randint(100, 200)
    secured = ["--security", security] if security else []
    common = ["--config", SCENARIO, "--domain", str(domain), "--clock", "realtime", "--network", "loopback"] + secured
    procs = palm_proc.Group()
    log = lambda name: os.path.join(tmp, name + ".log")
    res = dict(case=name, domain=domain, join=[], term_excl=[], term_out=[], term_pause=[], kill_excl=[],
               kill_out=[], kill_pause=[],
               failures=[])
    t_case = time.monotonic()
    try:
        probe = Probe(procs.start("probe", [palm_proc.executable("palm_membership_probe", build),
                                            "--dds", v["coordinator"], "--domain", str(domain),
                                            "--max-seconds", str(case_seconds + 60)] + secured,
                                  log("probe"), out=palm_proc.PIPE, append=True).proc)
        if not probe.wait(lambda e: e["ev"] == "ready", 10):
            res["failures"].append("probe did not start")
            return res
        procs.start("planner", [exe("palm_planner"), "--dds", v["planner"]] + common,
                    log("planner"), append=True)
        procs.start("coordinator", [exe("palm_coordinator"), "--dds", v["coordinator"]] + common,
                    log("coordinator"), append=True)
        for i in range(CHURN):
            procs.start(f"finger{i}", [exe("palm_finger"), "--id", str(i), "--dds", v["finger"]] + common,
                        log(f"finger{i}"), append=True)
        steps = int((case_seconds + 30) * 200)
        procs.start("world", [exe("palm_world"), "--dds", v["world"], "--steps", str(steps),
                              "--wait-fingers", str(CHURN), "--start-timeout", "30"] + common,
                    log("world"), append=True)
        # Held: every starting finger commanded.
        seen = set()
        if not probe.wait(lambda e: e["ev"] == "first_command" and (seen.add(e["id"]) or seen >= set(range(CHURN))), 40):
            res["failures"].append(f"node set did not come up (commanded: {sorted(seen)})")
            return res
        time.sleep(0.5)  # the grasp forms (not part of any measure)
        k = 0
        while k < 2 * reps and time.monotonic() - t_case < case_seconds and not STOP:
            sig = signal.SIGTERM if k % 2 == 0 else signal.SIGKILL
            k += 1
            probe.drain()
            churn = procs.start("churn", [exe("palm_finger"), "--id", str(CHURN),
                                          "--dds", v["finger"]] + common, log("churn"), append=True)
            ev = probe.wait(lambda e: e["ev"] == "first_command" and e["id"] == CHURN, 10)
            if not ev:
                res["failures"].append(f"rep {k}: no command to the new finger within 10 s")
                palm_proc.stop(churn)
                probe.wait(lambda e: e["ev"] == "command_end" and e["id"] == CHURN, 5)
                continue
            res["join"].append((ev["t"] - churn.start_ns) / 1e9)
            # Commanded for a while before it goes (the coordinator's set settles).
            time.sleep(0.3)
            probe.drain()
            t1 = time.monotonic_ns()
            churn.send(sig)
            # Out of the set: the command instance disposed by the coordinator.
            last = None
            end_ev = None
            pause = 0.0  # until the other fingers were commanded again, when their commands paused
            deadline = time.monotonic() + 5
            while time.monotonic() < deadline and (end_ev is None or last is None):
                e = probe.wait(lambda e: (e["id"] == CHURN and e["ev"] in ("silent", "command_end", "first_command"))
                               or (e["id"] != CHURN and e["ev"] == "gap"), deadline - time.monotonic())
                if e is None:
                    break
                if e["ev"] == "gap":
                    # A pause of the others' commands that began after the signal (5 ms of
                    # clock and scheduling slack): the last one ends when they flow normally again.
                    if e["from"] >= t1 - 5e6:
                        pause = max(pause, (e["to"] - t1) / 1e9)
                elif e["ev"] == "silent":
                    last = e["last"]
                elif e["ev"] == "first_command":
                    last = None  # commands came back (a stall, not the end): wait for the next silence
                elif e["ev"] == "command_end" and e["why"] == "disposed":
                    end_ev = e
            kind = "term" if sig == signal.SIGTERM else "kill"
            if last is not None:
                res[kind + "_excl"].append(max(0.0, (last - t1) / 1e9))
            else:
                res["failures"].append(f"rep {k}: commands to finger {CHURN} did not stop within 5 s of {sig.name}")
            res[kind + "_pause"].append(pause)
            if end_ev is not None:
                res[kind + "_out"].append((end_ev["t"] - t1) / 1e9)
            else:
                res["failures"].append(f"rep {k}: finger {CHURN} not out of the set within 5 s of {sig.name}")
            if churn.wait(5) is None:
                res["failures"].append(f"rep {k}: finger process still running 5 s after {sig.name}")
            palm_proc.stop(churn)
    finally:
        procs.stop(first=[procs.get("world")])
    res["seconds"] = time.monotonic() - t_case
    res["load"] = open("/proc/loadavg").read().split()[:3]
    return res


def stats(xs):
    if not xs:
        return "–", "–", 0
    return f"{statistics.median(xs) * 1e3:.0f}", f"{max(xs) * 1e3:.0f}", len(xs)


def section(results, reps):
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, check=False).stdout.strip() or "?"
    lines = [BEGIN, "## Discovery and failure timings (realtime, 200 Hz)", "",
             "Command: `/usr/bin/python3 bench/membership_bench.py` (part of `bash bench/run_benchmarks.sh`), "
             f"commit {commit}. "
             "A node set holds the object with fingers 0-2 of `deploy/scenarios/hold_4f.yaml` on "
             "127.0.0.1 (loopback profiles: participant lease 1 s, writer liveliness 0.5 s, deadline "
             "50 ms); finger 3 is started, then stopped by SIGTERM and SIGKILL in turn, "
             f"{reps} times each. Times seen by `palm_membership_probe`, a reader of the command "
             "topic on the coordinator's vendor, against the moment the script started or "
             "signalled the process (CLOCK_MONOTONIC on both sides):", "",
             "- **join**: process start to the first command the coordinator sends the finger "
             "(process start-up, discovery of every node, the world simulating it, its first state);",
             "- **SIGTERM / SIGKILL exclusion**: signal to the last command sent to the finger "
             "(afterwards its share of the wrench goes to the others);",
             "- **others paused**: signal to the end of the last pause of the other fingers' commands "
             "that began after it (a gap of more than 15 ms, 3 periods, between two commands to one "
             "finger; 0 when they never paused), looked for until the finger is out of the set: "
             "whether the set keeps its rate while a dead finger is still in it. (A realtime world "
             "that waits for a dead finger's torques up to the deadline every step stalls the whole "
             "set until the lease; the last command to the killed finger then goes out in the last "
             "cycle before the stall, which is why its exclusion alone can look short.)",
             "- **out of the set**: signal to the coordinator disposing the finger's command instance "
             "(SIGTERM: on the finger's LEAVING state; SIGKILL: when its state and descriptor "
             "instances end at the lease).", "",
             "Median / max in ms; n = repetitions measured (exclusion/out of the set when they differ). "
             "A pause can also be a stall of the shared machine: the SIGTERM column of the same metric, "
             "where nothing waits for a dead finger, shows how large those are.", "",
             "| case | join median | join max | n | SIGTERM excl. median | max | others paused median | max | out of set median | max | n "
             "| SIGKILL excl. median | max | others paused median | max | out of set median | max | n | failures | load (end) |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |"]
    for r in results:
        j = stats(r["join"])
        te, to, tp = stats(r["term_excl"]), stats(r["term_out"]), stats(r["term_pause"])
        ke, ko, kp = stats(r["kill_excl"]), stats(r["kill_out"]), stats(r["kill_pause"])
        lines.append(f"| {r['case']} | {j[0]} | {j[1]} | {j[2]} | {te[0]} | {te[1]} | {tp[0]} | {tp[1]} | {to[0]} | {to[1]} | "
                     f"{te[2] if te[2] == to[2] else f'{te[2]}/{to[2]}'} | {ke[0]} | {ke[1]} | {kp[0]} | {kp[1]} | {ko[0]} | {ko[1]} | "
                     f"{ke[2] if ke[2] == ko[2] else f'{ke[2]}/{ko[2]}'} | {len(r['failures'])} | {' '.join(r.get('load', []))} |")
    notes = [f"- {r['case']}: " + "; ".join(r["failures"][:5]) + (" ..." if len(r["failures"]) > 5 else "")
             for r in results if r["failures"]]
    if notes:
        lines += ["", "Failures (a repetition that did not give a number):", ""] + notes
    lines += ["", END]
    return "\n".join(lines) + "\n"


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default=os.path.join(ROOT, "build"))
    p.add_argument("--reps", type=int, default=20, help="repetitions of each of SIGTERM and SIGKILL")
    p.add_argument("--case-seconds", type=float, default=75, help="time bound of each vendor case")
    p.add_argument("--cases", default="", help="comma-separated subset: fastdds,cyclone,mixed")
    p.add_argument("--markdown", default=os.path.join(ROOT, "BENCHMARKS.md"))
    p.add_argument("--json", default=os.path.join(ROOT, "out", "bench", "membership.json"))
    a = p.parse_args(argv)
    STOP.install()
    cases = [c for c in CASES if not a.cases or c[0].split(":")[0] in a.cases.split(",")]
    results = []
    with tempfile.TemporaryDirectory(prefix="palm_membership_") as tmp:
        for name, v in cases:
            r = run_case(a.build, name, v, a.reps, a.case_seconds, tmp)
            if STOP:
                print(f"membership_bench: stopped ({STOP.name})", file=sys.stderr)
                return 1
            results.append(r)
            print(json.dumps({k: r[k] for k in ("case", "seconds", "failures")}) + " " +
                  " ".join(f"{k}={stats(r[k])}" for k in ("join", "term_excl", "term_pause", "term_out", "kill_excl", "kill_pause", "kill_out")),
                  flush=True)
    os.makedirs(os.path.dirname(a.json), exist_ok=True)
    with open(a.json, "w") as f:
        json.dump(results, f, indent=1)
    benchlib.write_section(a.markdown, BEGIN, END, section(results, a.reps))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
