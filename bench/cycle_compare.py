#!/usr/bin/python3
"""Before/after of a change to the distributed cycle: the node sets of two builds, run in turn.

For each configuration (rate x fingers x vendor mix x reliability, as bench/cycle_bench.py) it
runs the node set of build A, then of build B, `--repeat` times alternately (so that both see the
same machine), and writes a table of the medians over the repeats into `--markdown` (default
out/bench/cycle_compare.md; BENCHMARKS.md is bench/run_benchmarks.sh's alone) between the markers
of `--section` (replacing the previous one): cycle p50 and p99, steps per second, and the
wake-ups and deliveries per cycle by role (bench/cycle_bench.py says how each is measured).

    /usr/bin/python3 bench/cycle_compare.py --before OLD_BUILD --after build \\
        --label-before "commit 1501b55" --label-after "commit abc1234" --section handoff \\
        --title "Answers from the receive path" [--only 1000:8:] [--repeat 3] [--seconds 5]

A build of another commit: `git worktree add /tmp/old <commit>`, then `cmake --preset default` and
`cmake --build --preset default` there (the node binaries are what is run). One build with two
settings: `--before build --after build --flags-before "--network loopback" --flags-after
"--network shm"`. Two layouts of one build: `--before build --after build --hosts-after 4` (the
fingers in finger hosts of 4, palm_finger --id 0,1,2,3, against a process per finger); `--floor`
adds the UDP chain floor of each side's layout.
"""

import argparse
import os
import random
import statistics
import sys
import tempfile

import benchlib
import cycle_bench

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def median(values):
    v = [x for x in values if x is not None]
    return statistics.median(v) if v else None


def summary(results):
    """Medians over repeated runs of one build: p50, p99 [s], steps/s, wake-ups and deliveries."""
    ok = [t for t in results if t]
    if not ok:
        return None
    out = {"runs": len(ok), "p50": median([t["cycle_p50_s"] for t in ok]),
           "p99": median([t["cycle_p99_s"] for t in ok]),
           "rate": median([t["steps"] / max(t["seconds"], 1e-9) for t in ok]),
           "cpu": median([t.get("cpu_per_cycle_s") for t in ok]),
           "runq": median([t.get("runq_wait_per_cycle_s") for t in ok])}
    for key in ("wakeups_per_cycle", "received_per_cycle"):
        out[key] = {r: median([(t.get(key) or {}).get(r) for t in ok]) for r in cycle_bench.ROLES}
    return out


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--before", required=True, help="build directory of the 'before' node set")
    p.add_argument("--after", default=os.path.join(ROOT, "build"))
    p.add_argument("--label-before", required=True)
    p.add_argument("--label-after", required=True)
    p.add_argument("--section", required=True, help="marker name: <!-- cycle-compare:NAME:begin -->")
    p.add_argument("--title", required=True)
    p.add_argument("--only", default="1000:8:", help="RATE:FINGERS:MIX subset (cycle_bench.py --only)")
    p.add_argument("--reliability", default="reliable", choices=["reliable", "best-effort", "both"])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--flags-before", default="", help="flags every node of the 'before' side gets, "
                   "e.g. \"--network loopback\" (one build, two settings)")
    p.add_argument("--flags-after", default="", help="the same for the 'after' side")
    p.add_argument("--hosts-before", type=int, default=1,
                   help="fingers per finger process of the 'before' side (default 1: a process per "
                        "finger; 4: finger hosts of 4)")
    p.add_argument("--hosts-after", type=int, default=1, help="the same for the 'after' side")
    p.add_argument("--rates", default="200,1000", help="control rates [Hz], comma-separated")
    p.add_argument("--floor", type=float, default=0.0,
                   help="seconds of a UDP chain floor run (palm_chain_floor) of each side's layout, "
                        "once per configuration (default 0: none)")
    p.add_argument("--markdown", default=os.path.join(ROOT, "out", "bench", "cycle_compare.md"))
    a = p.parse_args(argv)
    cycle_bench.STOP.install()
    want = (a.only.split(":") + ["", "", ""])[:3]
    rates = [(int(r), 1.0 / int(r)) for r in a.rates.split(",")]
    rates = [r for r in rates if not want[0] or str(r[0]) == want[0]]
    counts = [c for c in [3, 8, 16] if not want[1] or str(c) == want[1]]
    mixes = [m for m in ["fastdds", "cyclone", "mixed"] if not want[2] or m == want[2]]
    profiles = {"reliable": [False], "best-effort": [True], "both": [False, True]}[a.reliability]
    rows = []
    offset = random.randrange(50)
    n = 0
    with tempfile.TemporaryDirectory(prefix="palm_compare_") as tmp:
        for hz, period in rates:
            for count in counts:
                config = cycle_bench.scenario(count, period, tmp)
                for mix in mixes:
                    for best_effort in profiles:
                        results = {"before": [], "after": []}
                        floors = {}
                        if a.floor > 0:
                            for side in ("before", "after"):
                                per_host = a.hosts_before if side == "before" else a.hosts_after
                                floors[side] = cycle_bench.run_floor(
                                    a.after, "udp", count, hz, False, a.floor, 0, tmp, per_host=per_host)
                        for _ in range(a.repeat):
                            for side in ("before", "after"):
                                n += 1
                                build = a.before if side == "before" else a.after
                                extra = (a.flags_before if side == "before" else a.flags_after).split()
                                per_host = a.hosts_before if side == "before" else a.hosts_after
                                t = cycle_bench.run(build, config, count, period, mix, best_effort,
                                                    a.seconds, 100 + (offset + n) % 50, tmp, extra,
                                                    per_host=per_host)
                                if cycle_bench.STOP:
                                    print(f"cycle_compare: {cycle_bench.STOP.name}: stopped, no table written",
                                          file=sys.stderr)
                                    return 1
                                results[side].append(t)
                                print(f"{hz} Hz {count} fingers {mix} {side}: "
                                      + (f"p50 {t['cycle_p50_s']*1e3:.3f} ms p99 {t['cycle_p99_s']*1e3:.3f} ms "
                                         f"{t['steps'] / max(t['seconds'], 1e-9):.0f} steps/s" if t else "no result"),
                                      flush=True)
                        rows.append((hz, count, mix, "best-effort" if best_effort else "reliable",
                                     summary(results["before"]), summary(results["after"]),
                                     floors.get("before"), floors.get("after"),
                                     " ".join(open("/proc/loadavg").read().split()[:3])))
    begin, end = f"<!-- cycle-compare:{a.section}:begin -->", f"<!-- cycle-compare:{a.section}:end -->"
    load = " ".join(open("/proc/loadavg").read().split()[:3])
    lines = [begin, f"### Before/after: {a.title}", "",
             f"Command: `/usr/bin/python3 bench/cycle_compare.py --section {a.section} --only {a.only} "
             f"--repeat {a.repeat} --seconds {a.seconds:g}"
             + (f" --rates {a.rates}" if a.rates != "200,1000" else "")
             + (f" --hosts-before {a.hosts_before}" if a.hosts_before > 1 else "")
             + (f" --hosts-after {a.hosts_after}" if a.hosts_after > 1 else "")
             + (f" --floor {a.floor:g}" if a.floor > 0 else "")
             + (f" --flags-before \"{a.flags_before}\"" if a.flags_before else "")
             + (f" --flags-after \"{a.flags_after}\"" if a.flags_after else "")
             + f"` with `--before` a build of {a.label_before} "
             f"and `--after` a build of {a.label_after}. The two node sets run in turn, {a.repeat} times "
             "each, on this machine over 127.0.0.1 (the cycle section's scenario and measures); medians "
             f"over the runs. Wake-ups and deliveries per cycle: world / planner / coordinator / finger; CPU "
             f"and run-queue wait: every thread of every node, per cycle (/proc/PID/task/*/schedstat). "
             f"A finger host's wake-ups and deliveries are shared evenly among its fingers. UDP floor: "
             "palm_chain_floor over plain UDP with the side's processes, once per configuration. "
             f"Load average at the end: {load}; `load`: at the end of each configuration.", "",
             "| rate | fingers | DDS | reliability | build | cycle p50 [ms] | p99 [ms] | rate [steps/s] "
             "| wake-ups w/p/c/f | deliveries w/p/c/f | CPU of all nodes a cycle [ms] | run-queue wait a cycle [ms] "
             "| UDP floor p50 [ms] | UDP floor p99 [ms] | load |",
             "| ---: | ---: | --- | --- | --- | ---: | ---: | ---: | --- | --- | ---: | ---: | ---: | ---: | --- |"]

    def roles(d):
        return " / ".join("–" if d.get(r) is None else f"{d[r]:.1f}" for r in cycle_bench.ROLES)

    ms = lambda f, k: f"{f[k]*1e3:.3f}" if f else "–"
    for hz, count, mix, rel, before, after, floor_before, floor_after, load1 in rows:
        for label, s, floor, per_host in ((a.label_before, before, floor_before, a.hosts_before),
                                          (a.label_after, after, floor_after, a.hosts_after)):
            fingers = cycle_bench.fingers_cell(count, per_host)
            udp = f"{ms(floor, 'cycle_p50_s')} | {ms(floor, 'cycle_p99_s')} | {load1} |"
            if not s:
                lines.append(f"| {hz} | {fingers} | {mix} | {rel} | {label} | – | – | no result | – | – | – | – | {udp}")
                continue
            lines.append(f"| {hz} | {fingers} | {mix} | {rel} | {label} | {s['p50']*1e3:.3f} | {s['p99']*1e3:.3f} | "
                         f"{s['rate']:.0f} | {roles(s['wakeups_per_cycle'])} | {roles(s['received_per_cycle'])} | "
                         + (f"{s['cpu']*1e3:.3f} | {s['runq']*1e3:.3f} |" if s.get("cpu") is not None
                            and s.get("runq") is not None else "– | – |") + f" {udp}")
    lines += [end]
    benchlib.write_section(a.markdown, begin, end, "\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
