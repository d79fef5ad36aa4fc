#!/usr/bin/python3
"""The distributed cycle: palm's node set in realtime, measured by palm_world.

For each configuration (rate x fingers x vendor mix x reliability) it runs the node set of a
hold scenario with that many fingers for a bounded time on 127.0.0.1 (a domain id of its own),
reads the world's timing line (cycle = the world's state of step k out to every live finger's
torques of step k in: four hops, planner and coordinator and fingers computing), and writes a
table into BENCHMARKS.md between the markers below (replacing the previous one).

Right beside each node-set run (same rate, finger count, vendor mix, reliability) it runs the
floor: palm_chain_floor, the same chain of hops and processes with no computation over bare DDS,
and once per rate and finger count over plain UDP on 127.0.0.1; the table gives cycle / floor
ratios of the medians and p99s measured in the same run.

    /usr/bin/python3 bench/cycle_bench.py [--build build] [--seconds 5] [--floor-seconds 3] [--quick]
"""

import argparse
import json
import os
import random
import re
import subprocess
import sys
import tempfile
import time

import benchlib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "deploy"))
import palm_proc  # noqa: E402 (deploy/, where the launcher has it)

# SIGINT / SIGTERM set it: the run in progress ends (its nodes stopped by PID) and no table is written.
STOP = palm_proc.StopFlag()
BEGIN, END = "<!-- cycle:begin -->", "<!-- cycle:end -->"
ROLES = ("world", "planner", "coordinator", "finger")
# A build from before the nodes' --report (its nodes log their totals instead): only for
# before/after comparisons with such a build (bench/cycle_compare.py).
OLD_TOTALS = re.compile(r"totals: (\d+) cycles, (\d+) samples received \(([0-9.]+) a cycle\)")
OLD_ALLOCATIONS = re.compile(r"allocations: \d+ in the first \d+ cycles, \d+ in the \d+ after \(([0-9.]+) a cycle")
_REPORTS = {}


def writes_reports(exe):
    """Whether the node executable takes --report FILE (its end-of-run report as JSON)."""
    if exe not in _REPORTS:
        try:
            text = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=10)
            _REPORTS[exe] = "--report" in text.stdout + text.stderr
        except (OSError, subprocess.TimeoutExpired):
            _REPORTS[exe] = False
    return _REPORTS[exe]


def end_report(path, log_path):
    """(samples received, steady allocations per cycle or None) of one node: from its --report
    JSON, or from the totals line of a node that writes none (an older build); None when neither."""
    if path:
        try:
            with open(path) as f:
                r = json.load(f)
        except (OSError, ValueError):
            return None
        return r["received"], (r.get("allocations") or {}).get("steady_per_cycle")
    text = palm_proc.read_text(log_path)
    m, a = OLD_TOTALS.search(text), OLD_ALLOCATIONS.search(text)
    return (int(m.group(2)), float(a.group(1)) if a else None) if m else None


def thread_files(pid, name):
    """The text of /proc/PID/task/TID/`name` of every thread of `pid` (OSError when it is gone)."""
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/{name}") as f:
            yield f.read()


def context_switches(pid):
    """Context switches (voluntary and not) of every thread of `pid` so far, or None."""
    try:
        return sum(int(line.split()[1]) for text in thread_files(pid, "status") for line in text.splitlines()
                   if line.startswith(("voluntary_ctxt_switches:", "nonvoluntary_ctxt_switches:")))
    except OSError:
        return None


def role(name):
    return re.sub(r"\d+$", "", name)  # finger3 -> finger, coordinator2 -> coordinator


def schedstat(pid):
    """(CPU time, time runnable but waiting for a CPU) of every thread of `pid` so far [ns], from
    /proc/PID/task/*/schedstat, or None."""
    cpu = wait = 0
    try:
        for text in thread_files(pid, "schedstat"):
            fields = text.split()
            cpu += int(fields[0])
            wait += int(fields[1])
    except (OSError, IndexError, ValueError):
        return None
    return cpu, wait


def per_role(values):
    """{role: mean over the nodes of that role} of {node name: value}."""
    out = {}
    for r in ROLES:
        v = [x for n, x in values.items() if role(n) == r and x is not None]
        out[r] = sum(v) / len(v) if v else None
    return out


def scenario(count, time_step, tmp):
    with open(os.path.join(ROOT, "deploy/scenarios/hold_4f.yaml")) as f:
        text = f.read()
    text = re.sub(r"(?m)^  count: 4$", f"  count: {count}", text)
    text = re.sub(r"(?m)^time_step: 0.005$", f"time_step: {time_step}", text)
    text = re.sub(r"(?m)^name: hold_4f$", f"name: cycle_{count}f", text)
    path = os.path.join(tmp, f"cycle_{count}f_{time_step}.yaml")
    with open(path, "w") as f:
        f.write(text)
    return path


def host_layout(count, per_host):
    """The finger processes of a run: (name, finger ids) with `per_host` fingers each (finger hosts,
    palm_finger --id 0,1,2,3, named host0, host1, ...), or one process per finger (finger0, ...)."""
    if per_host <= 1:
        return [(f"finger{i}", [i]) for i in range(count)]
    return [(f"host{j}", list(range(j * per_host, min(count, (j + 1) * per_host))))
            for j in range((count + per_host - 1) // per_host)]


def per_finger(values, layout):
    """{node name: value} with each host's value shared evenly among its fingers (finger<i> keys),
    so that a host layout's fingers compare with finger processes."""
    out = dict(values)
    for name, ids in layout:
        if len(ids) > 1 and name in out:
            v = out.pop(name)
            for i in ids:
                out[f"finger{i}"] = None if v is None else v / len(ids)
    return out


def run(build, config, count, period, mix, best_effort, seconds, domain, tmp, extra=(), per_host=1):
    """One node-set run; `extra`: flags every node gets too (e.g. --security DIR); `per_host`:
    fingers per finger host (1: a process per finger)."""
    exe = lambda n: palm_proc.executable(n, build)
    vendor = lambda i: mix if mix != "mixed" else ("fastdds" if i % 2 == 0 else "cyclone")
    common = ["--config", config, "--domain", str(domain), "--clock", "realtime",
              "--best-effort", "yes" if best_effort else "no"] + list(extra)
    log = lambda name: os.path.join(tmp, name + ".log")
    reports = {}

    def report(name, path):  # --report FILE for a build whose nodes write one
        reports[name] = os.path.join(tmp, name + ".report.json") if writes_reports(path) else None
        if reports[name] and os.path.exists(reports[name]):
            os.remove(reports[name])
        return [path] + (["--report", reports[name]] if reports[name] else [])
    nodes = palm_proc.Group()
    w = None
    layout = host_layout(count, per_host)
    try:
        nodes.start("planner", report("planner", exe("palm_planner")) + ["--dds", vendor(1)] + common,
                    log("planner"))
        nodes.start("coordinator", report("coordinator", exe("palm_coordinator"))
                    + ["--dds", vendor(0)] + common, log("coordinator"))
        for name, ids in layout:
            # A host's --report FILE: each finger's report in FILE.<id>.
            nodes.start(name, report(name, exe("palm_finger"))
                        + ["--id", ",".join(map(str, ids)), "--dds", vendor(ids[0])] + common, log(name))
        steps = int(round(seconds / period))
        # Bounded in wall time too: a node set slower than its rate (16 fingers on 2 cores) is
        # stopped by SIGTERM 1.5 x `seconds` after the world's first step (its "starting:" log
        # line); the world then prints the timing of the steps it ran.
        w = nodes.start("world", report("world", exe("palm_world")) + ["--dds", vendor(0), "--steps", str(steps),
                                  "--wait-fingers", str(count), "--start-timeout", "30"] + common,
                        log("world"), out=os.path.join(tmp, "world.out"))
        # the world's own start timeout is 30 s
        palm_proc.wait_line(w.log_path, "starting:", 40, child=w, flag=STOP)
        # Wake-ups: every node's context switches (all its threads, /proc) over a window inside
        # the run, from 20% to 80% of its steps' time, per step of the rate actually run.
        w.wait(seconds * 0.2, flag=STOP)
        t0 = time.monotonic()
        before = {c.name: context_switches(c.pid) for c in nodes.children}
        sched_before = {c.name: schedstat(c.pid) for c in nodes.children}
        w.wait(seconds * 0.6, flag=STOP)
        after = {c.name: context_switches(c.pid) for c in nodes.children}
        sched_after = {c.name: schedstat(c.pid) for c in nodes.children}
        window = time.monotonic() - t0
        w.wait(seconds * 0.9 + 2, flag=STOP)
    finally:
        # The world first (it prints the timing of the steps it ran), then the others at once.
        nodes.stop(first=[w], first_grace=10)
    timing = palm_proc.json_lines(palm_proc.read_text(w.out_path), "palm_world_timing") if w else []
    if not timing:
        return None
    t = timing[-1]["palm_world_timing"]
    rate = t["steps"] / max(t["seconds"], 1e-9)
    switches = {n: (after[n] - before[n]) / (window * rate)
                if before.get(n) is not None and after.get(n) is not None and rate > 0 else None
                for n in before}
    t["wakeups_per_cycle"] = per_role(per_finger(switches, layout))
    t["fingers_per_host"] = per_host
    # CPU time and run-queue wait of the whole node set per step (every thread of every node):
    # how much of the two cores a cycle takes, and how long its threads stood ready without one.
    cycles = window * rate
    if cycles > 0 and all(sched_before.get(n) and sched_after.get(n) for n in sched_before):
        t["cpu_per_cycle_s"] = sum(sched_after[n][0] - sched_before[n][0] for n in sched_before) / cycles / 1e9
        t["runq_wait_per_cycle_s"] = sum(sched_after[n][1] - sched_before[n][1]
                                         for n in sched_before) / cycles / 1e9
        t["cpu_per_cycle_by_role_s"] = per_role(per_finger(
            {n: (sched_after[n][0] - sched_before[n][0]) / cycles / 1e9 for n in sched_before}, layout))
    received, allocations = {}, {}
    hosts = {name: ids for name, ids in layout if len(ids) > 1}
    for c in nodes.children:
        for name, path in ([(f"finger{i}", reports[c.name] + f".{i}" if reports.get(c.name) else None)
                            for i in hosts[c.name]] if c.name in hosts else [(c.name, reports.get(c.name))]):
            r = end_report(path, c.log_path)
            # per step the world ran (a finger's own loop runs once per sample it answers)
            received[name] = r[0] / t["steps"] if r and t["steps"] > 0 else None
            allocations[name] = r[1] if r else None  # per cycle of the node's own, after its first 100
    t["received_per_cycle"] = per_role(received)
    t["allocations_per_cycle"] = per_role(allocations)
    return t


def run_floor(build, transport, count, hz, best_effort, seconds, domain, tmp, fan_out="per-finger",
              per_host=1):
    """palm_chain_floor beside a node-set run (`per_host` fingers per finger-like process); its JSON
    result (with the deliveries per cycle of its children by role, `received_per_cycle`), or None."""
    argv = [palm_proc.executable("palm_chain_floor", build), "--transport", transport,
            "--fingers", str(count), "--rate", str(hz), "--seconds", str(seconds),
            "--reliability", "best-effort" if best_effort else "reliable",
            "--domain", str(domain), "--start-timeout", "20", "--fan-out", fan_out]
    if per_host > 1:
        argv += ["--fingers-per-process", str(per_host)]
    floor = palm_proc.Child("floor", argv, os.path.join(tmp, "floor.log"), out=os.path.join(tmp, "floor.out"))
    # The floor ends its children by PID itself; the bound is a last resort (SIGTERM, SIGKILL of
    # the floor; its children die with it through PR_SET_PDEATHSIG).
    floor.wait(seconds + 60, flag=STOP)
    palm_proc.stop(floor)
    text = palm_proc.read_text(floor.out_path)
    for line in palm_proc.json_lines(text, "palm_chain_floor"):
        t = line["palm_chain_floor"]
        if not t.get("connected") or t.get("complete_cycles", 0) == 0:
            return None
        # A child's deliveries per cycle: samples received over the steps it answered (a finger
        # writes two samples a step, the planner one, the coordinator one per finger).
        per_step = {"planner": 1, "coordinator": count, "finger": 2}
        received = {}
        for child in palm_proc.json_lines(text, "palm_chain_child"):
            c = child["palm_chain_child"]
            n = max(c.get("fingers", 1), 1) if c["role"] == "finger" else 1  # a host's fingers
            steps = c["written"] / (per_step[c["role"]] * n)
            for k in range(n):  # per finger
                received[f"{c['role']}{c['process'] * 100 + k}"] = c["received"] / steps / n if steps > 0 else None
        t["received_per_cycle"] = per_role(received)
        return t
    return None


def fingers_cell(count, per_host):
    """The fingers column: "8", or "8 (2 hosts of 4)" for finger hosts."""
    if per_host <= 1:
        return str(count)
    hosts = (count + per_host - 1) // per_host
    return f"{count} ({hosts} hosts of {per_host})"


def ratio(a, b):
    return f"{a / b:.2f}" if a and b else "–"


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default=os.path.join(ROOT, "build"))
    p.add_argument("--seconds", type=float, default=5.0, help="wall time of each run")
    p.add_argument("--floor-seconds", type=float, default=2.0,
                   help="wall time of each floor run (palm_chain_floor); 0: no floor")
    p.add_argument("--quick", action="store_true", help="only 3 and 8 fingers, reliable")
    p.add_argument("--only", default="", help="RATE:FINGERS:MIX subset, e.g. 200:3: (a try-out)")
    p.add_argument("--markdown", default=os.path.join(ROOT, "BENCHMARKS.md"))
    p.add_argument("--rates", default="200,1000", help="control rates [Hz], comma-separated")
    p.add_argument("--counts", default="", help="finger counts, comma-separated (default 3,8,16)")
    p.add_argument("--section", default="",
                   help="write a section of its own (<!-- cycle:NAME:begin -->), e.g. a long run, "
                        "instead of the main table (bench/report.py keeps only the main table when it "
                        "rewrites BENCHMARKS.md: give such a section a --markdown of its own, e.g. "
                        "out/bench/long.md)")
    p.add_argument("--title", default="The distributed cycle (realtime)")
    p.add_argument("--layouts", default="1",
                   help="fingers per finger process, comma-separated: 1 a process per finger "
                        "(default), 4 finger hosts of 4 (palm_finger --id 0,1,2,3); each layout's "
                        "floors have the same processes")
    a = p.parse_args(argv)
    layouts = [int(k) for k in a.layouts.split(",")]
    STOP.install()
    rates = [(int(r), 1.0 / int(r)) for r in a.rates.split(",")]
    counts = [int(c) for c in a.counts.split(",")] if a.counts else ([3, 8] if a.quick else [3, 8, 16])
    mixes = ["fastdds", "cyclone", "mixed"]
    if a.only:  # e.g. "200:3:cyclone" (rate:fingers:mix, each part optional)
        want = (a.only.split(":") + ["", "", ""])[:3]
        rates = [r for r in rates if not want[0] or str(r[0]) == want[0]]
        counts = [c for c in counts if not want[1] or str(c) == want[1]]
        mixes = [m for m in mixes if not want[2] or m == want[2]]
    profiles = [False] if a.quick else [False, True]
    rows = []
    offset = random.randrange(50)  # domain ids: node sets 100..149, floors 150..199
    with tempfile.TemporaryDirectory(prefix="palm_cycle_") as tmp:
        n = 0
        for hz, period in rates:
            for count in counts:
                config = scenario(count, period, tmp)
                for per_host in layouts:
                    if per_host > count:
                        continue
                    udp = None
                    if a.floor_seconds > 0:
                        udp = run_floor(a.build, "udp", count, hz, False, a.floor_seconds, 0, tmp,
                                        per_host=per_host)
                        print(f"{hz} Hz {fingers_cell(count, per_host)} fingers UDP floor: "
                              + (json.dumps(udp) if udp else "no result"), flush=True)
                    for mix in mixes:
                        for best_effort in profiles:
                            n += 1
                            t = run(a.build, config, count, period, mix, best_effort, a.seconds,
                                    100 + (offset + n) % 50, tmp, per_host=per_host)
                            floor = keyed = None
                            if a.floor_seconds > 0:
                                floor = run_floor(a.build, mix, count, hz, best_effort, a.floor_seconds,
                                                  150 + (offset + n) % 50, tmp, per_host=per_host)
                                # The same floor with the topology before per-finger partitions.
                                keyed = run_floor(a.build, mix, count, hz, best_effort, a.floor_seconds,
                                                  150 + (offset + n + 25) % 50, tmp, fan_out="keyed",
                                                  per_host=per_host)
                            if STOP:
                                print(f"cycle_bench: {STOP.name}: stopped, no table written", file=sys.stderr)
                                return 1
                            rows.append((hz, count, mix, "best-effort" if best_effort else "reliable", t,
                                         floor, udp, " ".join(open("/proc/loadavg").read().split()[:1]),
                                         keyed, per_host))
                            print(f"{hz} Hz {fingers_cell(count, per_host)} fingers {mix} {rows[-1][3]}: "
                                  + (json.dumps(t) if t else "no result") + " floor: "
                                  + (json.dumps(floor) if floor else "no result") + " keyed floor: "
                                  + (json.dumps(keyed) if keyed else "no result"), flush=True)
    load = open("/proc/loadavg").read().split()[:3]
    begin, end = (BEGIN, END) if not a.section else (f"<!-- cycle:{a.section}:begin -->",
                                                      f"<!-- cycle:{a.section}:end -->")
    lines = [begin, ("## " if not a.section else "### ") + a.title, "",
             ("Command: `/usr/bin/python3 bench/cycle_bench.py` (part of `bash bench/run_benchmarks.sh`). "
              if not a.section else
              f"Command: `/usr/bin/python3 bench/cycle_bench.py {' '.join(argv)}` (not part of "
              "`bash bench/run_benchmarks.sh`: a longer run of a few rows). ") +
             f"Each run: {a.seconds:g} s worth of steps at the rate (stopped after {a.seconds * 1.5 + 2:g} s of "
             "wall time from the first step when the set cannot keep the rate: see `rate`), all nodes on "
             "this machine over 127.0.0.1, a hold scenario with that many fingers, each finger's "
             "commands and joint states in its own DDS partition. Cycle = the world's state of step k "
             "out to every live finger's torques of step k in (world -> finger and planner -> "
             "coordinator -> finger -> world, with the computation of each level). `misses/min` = "
             "requested deadline misses the world counted on the actuation streams, per minute; `rate` "
             f"= steps per second actually integrated. Load average at the end: {' '.join(load)}.", "",
             "Floors: `palm_chain_floor` (bench/chain_floor.cc): the same processes (world, planner, "
             "coordinator, one per finger) and hops (object state to planner and coordinator, joint "
             "state to each finger, wrench, finger states, commands, actuations) with samples of the "
             "real messages' sizes, each relayed at once from the receive path with no computation; "
             "the world-like process steps at the rate and times its samples of step k out to every "
             "finger's actuation of step k in. **UDP floor (the wire)**: one datagram per hop and "
             "destination on 127.0.0.1, once per rate and finger count; `cycle/UDP` is the headline "
             "ratio (target: p50 within 3x, p99 under 1 ms, at least 990 steps/s at 1 kHz). DDS "
             "floor: palm's generated types and topics through the transport seam (no node logic), the "
             "nodes' QoS profile, deadline and per-finger partitions, run right after each node-set "
             "run with the same rate, finger count, vendors and reliability; `keyed floor`: the same "
             "with the topology before partitions (every finger reads every finger's samples). "
             f"{a.floor_seconds:g} s per floor run. `load` = 1-minute load average when the row "
             "finished (2 CPUs).", "",
             "| rate | fingers | DDS | reliability | cycle p50 [ms] | p99 [ms] | max [ms] | misses/min | rate [steps/s] "
             "| UDP floor p50 [ms] | UDP p99 [ms] | cycle/UDP p50 | within 3x? | DDS floor p50 [ms] | floor p99 [ms] "
             "| floor rate [steps/s] | cycle/floor p50 | keyed floor p50 [ms] | keyed floor rate | load |",
             "| ---: | ---: | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    ms = lambda f, k: f"{f[k]*1e3:.3f}" if f else "–"
    steps_s = lambda f: f"{f['steps'] / max(f['seconds'], 1e-9):.0f}" if f else "–"
    for hz, count, mix, rel, t, floor, udp, load1, keyed, per_host in rows:
        if t:
            minutes = max(t["seconds"], 1e-9) / 60.0
            node = (f"{t['cycle_p50_s']*1e3:.3f} | {t['cycle_p99_s']*1e3:.3f} | {t['cycle_max_s']*1e3:.1f} | "
                    f"{t['deadline_missed']/minutes:.0f} | {steps_s(t)}")
        else:
            node = "– | – | – | – | no result"
        within = (("yes" if t['cycle_p50_s'] <= 3 * udp['cycle_p50_s'] else "**no**") if t and udp else "–")
        lines.append(f"| {hz} | {fingers_cell(count, per_host)} | {mix} | {rel} | {node} | {ms(udp, 'cycle_p50_s')} | "
                     f"{ms(udp, 'cycle_p99_s')} | {ratio(t and t['cycle_p50_s'], udp and udp['cycle_p50_s'])} | "
                     f"{within} | {ms(floor, 'cycle_p50_s')} | {ms(floor, 'cycle_p99_s')} | {steps_s(floor)} | "
                     f"{ratio(t and t['cycle_p50_s'], floor and floor['cycle_p50_s'])} | "
                     f"{ms(keyed, 'cycle_p50_s')} | {steps_s(keyed)} | {load1} |")
    with_udp = [r for r in rows if r[4] and r[6]]
    if with_udp:
        met = sum(1 for r in with_udp if r[4]['cycle_p50_s'] <= 3 * r[6]['cycle_p50_s'])
        full = sum(1 for r in with_udp if r[0] == 1000 and r[1] == 8 and r[4]['steps'] / max(r[4]['seconds'], 1e-9) >= 990
                   and r[4]['cycle_p99_s'] < 1e-3 and r[4]['cycle_p50_s'] <= 3 * r[6]['cycle_p50_s'])
        lines += ["", f"Cycle p50 within 3x of the UDP floor of the same run: {met} of {len(with_udp)} rows. "
                  f"1 kHz with 8 fingers at >= 990 steps/s, p99 < 1 ms and p50 within 3x of UDP: {full} of "
                  f"{sum(1 for r in with_udp if r[0] == 1000 and r[1] == 8)} rows."]
    lines += ["", ("### " if not a.section else "#### ") + "What a cycle costs: deliveries and wake-ups", "",
              "Per cycle, by role (fingers: the mean over the fingers; a finger host's counts, CPU and "
              "wake-ups shared evenly among its fingers). `deliveries`: samples "
              "delivered to a process's readers per cycle (nodes: `received` of the JSON report each node "
              "writes as it ends, `--report FILE`, over the steps the world ran; floors: each child's count over the steps it "
              "answered). `wake-ups`: context switches of every thread of the process (the "
              "middleware's too, from /proc/PID/task/*/status) per step actually run (nodes: from 20% "
              "to 80% of the run; floors: over the measured steps). World, planner, coordinator, "
              "finger, in that order (the floors' world-like process reads no delivery count; palm_world "
              "also reads every finger's state and command, for its membership book and recording). "
              "`allocations`: heap allocations per cycle of each node after its first 100 cycles, on "
              "the thread that ran the cycle (`allocations.steady_per_cycle` of each node's report; the "
              "middleware's own allocations inside a write from the cycle count too). `CPU`: CPU "
              "time of every thread of every node per cycle (/proc/PID/task/*/schedstat, same window "
              "as the wake-ups; the floors: every process of the chain over its measured steps), and what share of the machine's "
              f"{os.cpu_count()} CPUs that is at the rate actually run; `run-queue wait`: the time those threads "
              "stood ready to run without a CPU, summed per cycle (several threads can wait at once).", "",
              "| rate | fingers | DDS | reliability | node deliveries w/p/c/f | node wake-ups w/p/c/f "
              "| node allocations w/p/c/f | node CPU a cycle w/p/c/f [us] | CPU of all nodes [ms] "
              "| share of the CPUs | run-queue wait [ms] | UDP floor CPU [ms] | DDS floor CPU [ms] "
              "| DDS floor run-queue wait [ms] | floor deliveries p/c/f | floor wake-ups w/p/c/f "
              "| keyed floor deliveries p/c/f | keyed floor wake-ups w/p/c/f |",
              "| ---: | ---: | --- | --- | --- | --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: "
              "| --- | --- | --- | --- |"]
    def roles(d, key, names, digits):
        if not d or not d.get(key):
            return "–"
        v = d[key]
        return " / ".join("–" if v.get(n) is None else f"{v[n]:.{digits}f}" for n in names)
    pcf, wpcf = ("planner", "coordinator", "finger"), ROLES
    floor_ms = lambda f, k: f"{f[k]*1e3:.3f}" if f and f.get(k) is not None and f[k] >= 0 else "–"
    for hz, count, mix, rel, t, floor, udp, load1, keyed, per_host in rows:
        us = {"cpu_per_cycle_by_role_us": {k: v * 1e6 for k, v in t["cpu_per_cycle_by_role_s"].items()
                                           if v is not None}} if t and t.get("cpu_per_cycle_by_role_s") else None
        run_rate = t["steps"] / max(t["seconds"], 1e-9) if t else 0.0  # the steps it ran, not asked
        cpu = (f"{t['cpu_per_cycle_s']*1e3:.3f} | {t['cpu_per_cycle_s']*run_rate/os.cpu_count()*100:.0f} % | "
               f"{t['runq_wait_per_cycle_s']*1e3:.3f}") if t and "cpu_per_cycle_s" in t else "– | – | –"
        lines.append(f"| {hz} | {fingers_cell(count, per_host)} | {mix} | {rel} | {roles(t, 'received_per_cycle', wpcf, 1)} | "
                     f"{roles(t, 'wakeups_per_cycle', wpcf, 1)} | {roles(t, 'allocations_per_cycle', wpcf, 2)} | "
                     f"{roles(us, 'cpu_per_cycle_by_role_us', wpcf, 0)} | {cpu} | "
                     f"{floor_ms(udp, 'cpu_per_cycle_s')} | {floor_ms(floor, 'cpu_per_cycle_s')} | "
                     f"{floor_ms(floor, 'runq_wait_per_cycle_s')} | "
                     f"{roles(floor, 'received_per_cycle', pcf, 1)} | "
                     f"{roles(floor, 'wakeups_per_cycle', wpcf, 1)} | {roles(keyed, 'received_per_cycle', pcf, 1)} | "
                     f"{roles(keyed, 'wakeups_per_cycle', wpcf, 1)} |")
    lines += ["", "Rows with `–`: the run or floor did not connect or completed no cycle within its bounds. "
              "Discovery and failure timings: see the membership section.",
              end]
    benchlib.write_section(a.markdown, begin, end, "\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
