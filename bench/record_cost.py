#!/usr/bin/python3
"""The recorder's cost: the demo (realtime) run with and without `palm_launch.py --record FILE.mcap`,
in turns, on one domain of its own.

For each run with the recorder: the file's bytes per second of the run (the world's stepping time),
the messages per second, and palm_record's CPU share (its process's CPU time, every thread, over
the wall time it recorded; 100 % = one core). For every run: the world's cycle (state out to every
finger's torques in) p50, p99 and max, and the steps per second. The table goes to stdout and, with
--markdown FILE, into the section "The recorder's cost" of that file (e.g. out/bench/record_cost.md;
BENCHMARKS.md is bench/run_benchmarks.sh's alone).

  bench/record_cost.py [--build build] [--scenario deploy/scenarios/demo_rotation.yaml] [--pairs 3]
                       [--dds fastdds|cyclone|mixed] [--markdown out/bench/record_cost.md]
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "deploy"))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import benchlib  # noqa: E402
import palm_proc  # noqa: E402

BEGIN = "<!-- record_cost: begin -->"
END = "<!-- record_cost: end -->"


def run(a, tmp, n, record):
    logs = os.path.join(tmp, f"logs{n}")
    mcap = os.path.join(tmp, f"run{n}.mcap")
    cmd = [sys.executable, os.path.join(ROOT, "deploy/palm_launch.py"), "--scenario", a.scenario,
           "--build", a.build, "--clock", "realtime", "--dds", a.dds, "--domain", str(a.domain),
           "--logs", logs, "--timeout", "120"] + (["--record", mcap] if record else [])
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=200)
    world = palm_proc.json_lines(palm_proc.read_text(os.path.join(logs, "world.out")), "palm_world_timing")
    if r.returncode != 0 or not world:
        print(f"record_cost: run {n} ended with {r.returncode}:\n{(r.stdout + r.stderr)[-2000:]}", file=sys.stderr)
        return None
    t = world[-1]["palm_world_timing"]
    row = {"record": record, "steps_per_s": t["steps"] / max(t["seconds"], 1e-9), "seconds": t["seconds"],
           "p50_ms": 1e3 * t["cycle_p50_s"], "p99_ms": 1e3 * t["cycle_p99_s"], "max_ms": 1e3 * t["cycle_max_s"]}
    if record:
        rec = palm_proc.json_lines(palm_proc.read_text(os.path.join(logs, "record.out")), "palm_record")
        if not rec or not os.path.exists(mcap):
            print(f"record_cost: run {n}: no recording", file=sys.stderr)
            return None
        p = rec[-1]["palm_record"]
        size = os.path.getsize(mcap)
        row.update({"bytes": size, "bytes_per_s": size / max(t["seconds"], 1e-9),
                    "messages_per_s": p["messages"] / max(t["seconds"], 1e-9),
                    "cpu_share": p["cpu_seconds"] / max(p["seconds"], 1e-9), "recorder_s": p["seconds"]})
    return row


def table(rows, a):
    lines = ["| run | recorder | steps/s | cycle p50 | p99 | max | file | bytes/s | messages/s | recorder CPU |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for i, r in enumerate(rows):
        rec = (f"{r['bytes'] / 1e6:.2f} MB | {r['bytes_per_s'] / 1e3:.0f} kB/s | {r['messages_per_s']:.0f} | "
               f"{100 * r['cpu_share']:.1f} % of a core") if r["record"] else "| | |"
        lines.append(f"| {i + 1} | {'yes' if r['record'] else 'no'} | {r['steps_per_s']:.1f} | {r['p50_ms']:.2f} ms | "
                     f"{r['p99_ms']:.2f} ms | {r['max_ms']:.2f} ms | {rec} |")
    summary = []
    for record in (False, True):
        sel = [r for r in rows if r["record"] == record]
        if sel:
            summary.append(f"{'with' if record else 'without'} the recorder ({len(sel)} runs): cycle p50 "
                           f"{statistics.median(r['p50_ms'] for r in sel):.2f} ms, p99 "
                           f"{statistics.median(r['p99_ms'] for r in sel):.2f} ms (medians of the runs)")
    rec = [r for r in rows if r["record"]]
    if rec:
        summary.append(f"recording: {statistics.mean(r['bytes_per_s'] for r in rec) / 1e3:.0f} kB/s, "
                       f"{statistics.mean(r['messages_per_s'] for r in rec):.0f} messages/s, palm_record "
                       f"{100 * statistics.mean(r['cpu_share'] for r in rec):.1f} % of one core (means)")
    return "\n".join(lines), summary


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default=os.path.join(ROOT, "build"))
    p.add_argument("--scenario", default=os.path.join(ROOT, "deploy/scenarios/demo_rotation.yaml"))
    p.add_argument("--pairs", type=int, default=3, help="runs without and with the recorder, in turns")
    p.add_argument("--dds", default="fastdds", choices=["fastdds", "cyclone", "mixed"])
    p.add_argument("--domain", type=int, default=150 + os.getpid() % 50)
    p.add_argument("--markdown", help="write the section into this file (e.g. out/bench/record_cost.md)")
    a = p.parse_args(argv)
    tmp = tempfile.mkdtemp(prefix="palm_record_cost_")
    rows = []
    load_before = os.getloadavg()[0]
    try:
        for n in range(2 * a.pairs):
            row = run(a, tmp, n, record=(n % 2 == 1))
            if row is None:
                return 1
            rows.append(row)
            print(f"record_cost: {json.dumps(row)}", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    t, summary = table(rows, a)
    summary.append(f"machine: {os.cpu_count()} cores, load average {load_before:.1f} before and "
                   f"{os.getloadavg()[0]:.1f} after the runs (other work on the host included)")
    print(t + "\n" + "\n".join(summary))
    if a.markdown:
        scenario = os.path.relpath(a.scenario, ROOT)
        section = (f"{BEGIN}\n## The recorder's cost (realtime demo, {a.dds})\n\n"
                   f"`/usr/bin/python3 bench/record_cost.py --pairs {a.pairs} --dds {a.dds} "
                   f"--markdown {os.path.relpath(a.markdown, ROOT)}`: "
                   f"`{scenario}` run by `palm_launch.py` without and with `--record FILE.mcap`, in turns "
                   "(palm_record on the same machine, zstd chunks). File bytes and messages per second of the "
                   "world's stepping time; the recorder's CPU is its process's CPU time over its wall time "
                   "(100 % = one core); the cycle is the world's state out to every finger's torques in.\n\n"
                   f"{t}\n\n" + "".join(f"- {s}\n" for s in summary) + f"{END}\n")
        benchlib.write_section(a.markdown, BEGIN, END, section)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
