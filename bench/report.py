#!/usr/bin/env python3
"""Turns the Google Benchmark JSON files of bench/run_benchmarks.sh into BENCHMARKS.md and a plot."""
import argparse
import json
import os
import platform
import subprocess
from pathlib import Path

# benchmark name -> (target on the per-call median in us, what the issue asks)
TARGETS = {
    "BM_IlqgPlanStep": (50.0, "iLQG step < 50 us"),
    "BM_ContactForceQp/active_set/8": (30.0, "QP 8 fingers < 30 us"),
    "BM_BoundedNewton/saturated:1": (2.0, "bounded Newton < 2 us"),
    "BM_WorldStepGrasp/8": (5.0, "world step 8 fingers < 5 us"),
}
ORDER = ["planner", "coordinator", "finger", "sim", "floor"]


def load(json_dir):
    rows = []
    for group in ORDER:
        path = Path(json_dir) / f"{group}.json"
        if not path.exists():
            continue
        data = json.loads(path.read_text())
        for b in data["benchmarks"]:
            name = b["name"].replace("/iterations:5000", "").replace("/real_time", "")
            name = name.replace("/min_time:0.500", "")
            rows.append({
                "group": group,
                "name": name,
                "error": b.get("error_message", "") if b.get("error_occurred") else "",
                "p50": b.get("p50_us"),
                "p99": b.get("p99_us"),
                "max": b.get("max_us"),
                "allocs": b.get("allocs_per_iter"),
                "samples": b.get("samples"),
                "lost": b.get("lost"),
            })
    return rows


def machine():
    model = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load_avg = " ".join(f"{x:.2f}" for x in os.getloadavg())
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=False).stdout.strip()
    except OSError:
        commit = "?"
    return {
        "nproc": os.cpu_count(),
        "cpu": model,
        "kernel": f"{platform.system()} {platform.release()}",
        "load": load_avg,
        "commit": commit or "?",
    }


def fmt(x, digits=2):
    if x is None:
        return "-"
    if x >= 100:
        return f"{x:.0f}"
    return f"{x:.{digits}f}"


def markdown(rows, m, command, plot_name):
    out = ["# palm benchmarks", "",
           "Latest results of the benchmark suite, generated whole by the command below; what they "
           "mean against the targets: [docs/performance.md](docs/performance.md). Rerun (bounded, "
           "about 17 minutes):", "",
           "```sh", command, "```", "",
           f"Machine: {m['nproc']} CPUs, {m['cpu']}, {m['kernel']}; load average at the end "
           f"{m['load']}; commit {m['commit']}; build type RelWithDebInfo (-O2). A load average near "
           "or above the CPU count means other work shared the machine during the run: medians "
           "hold up, p99 and max do not; rerun on an idle machine for the tails.", "",
           "Every call is timed on its own with `steady_clock` (two clock reads, about 20-30 ns, "
           "are inside every sample; see `BM_ClockOverhead`). Median and p99 are over those "
           "per-call samples (up to 2^20 per case). `allocs` is heap allocations per call "
           "(malloc and operator new of the whole process, counted by an interposed allocator, "
           "palm/bench/measure.h), so C libraries such as NLopt count too. Targets are judged on "
           "the median.", "",
           "| benchmark | median [us] | p99 [us] | max [us] | allocs/call | target | met? |",
           "| --- | ---: | ---: | ---: | ---: | --- | --- |"]
    for r in rows:
        target = TARGETS.get(r["name"])
        met = ""
        if target and r["p50"] is not None:
            met = "yes" if r["p50"] < target[0] else "**no**"
        name = r["name"].replace("palm::bench::", "")
        if r["error"]:
            name += f" (error: {r['error']})"
        out.append(f"| {r['group']}: {name} | {fmt(r['p50'], 3)} | {fmt(r['p99'], 3)} | "
                   f"{fmt(r['max'], 1)} | {fmt(r['allocs'], 2)} | {target[1] if target else ''} | {met} |")
    floor = {r["name"]: r for r in rows if r["group"] == "floor" and r["p50"]}
    udp = floor.get("BM_FloorUdp")
    out += ["", "## Transport floor", "",
            "A ping-pong round trip between two processes on 127.0.0.1, no computation "
            "(`palm_floor_bench`, 5000 round trips each after 200 of warm-up). UDP: blocking "
            "`recv` on both sides, 100-byte datagrams. DDS: palm's transport seam, "
            "`msg::FingerState` (about 90 bytes of CDR), the child replies from its listener and "
            "the parent's main thread is woken by its listener (one thread hand-off per round "
            "trip, as in a node). `lost`: round trips that timed out (200 ms) and were resent.", "",
            "| transport | median [us] | p99 [us] | median / UDP | lost |",
            "| --- | ---: | ---: | ---: | ---: |"]
    for name, r in floor.items():
        ratio = f"{r['p50'] / udp['p50']:.2f}" if udp else "-"
        out.append(f"| {name} | {fmt(r['p50'], 1)} | {fmt(r['p99'], 1)} | {ratio} | "
                   f"{int(r['lost'] or 0)} |")
    out += ["", "This is one round trip between two processes; the floor of the distributed cycle "
            "(the same chain of hops and processes as the node set, no computation) is "
            "`palm_chain_floor`, measured beside each node-set run in the cycle section below.", "",
            f"![per-call median and p99]({plot_name})", ""]
    return "\n".join(out)


# The sections bench/run_benchmarks.sh has the other scripts write after this report, between
# markers (cycle_bench.py, membership_bench.py): kept as they are when the report is rewritten, so
# that CYCLE=0 or MEMBERSHIP=0 keeps the previous run's section. Nothing else in the file is kept:
# BENCHMARKS.md is generated whole (the analysis of the figures is docs/performance.md; other
# scripts' sections, such as cycle_compare.py's, go to files of their own).
KEPT = [("<!-- cycle:begin -->", "<!-- cycle:end -->"),
        ("<!-- membership:begin -->", "<!-- membership:end -->")]


def kept_sections(path):
    try:
        text = Path(path).read_text()
    except OSError:
        return []
    out = []
    for begin, end in KEPT:
        if begin in text and end in text[text.index(begin):]:
            start = text.index(begin)
            out.append(text[start:text.index(end, start) + len(end)])
    return out


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = [r for r in rows if r["p50"] and "ClockOverhead" not in r["name"]]
    names = [f"{r['group']}: {r['name']}" for r in rows]
    p50 = [r["p50"] for r in rows]
    p99 = [r["p99"] for r in rows]
    fig, ax = plt.subplots(figsize=(10, 0.32 * len(rows) + 1.5))
    y = range(len(rows))
    ax.barh(y, p50, color="tab:blue", label="median")
    ax.scatter(p99, y, color="tab:red", marker="|", s=120, label="p99", zorder=3)
    for r, yi in zip(rows, y):
        t = TARGETS.get(r["name"])
        if t:
            ax.plot([t[0], t[0]], [yi - 0.4, yi + 0.4], color="black", lw=2)
    ax.set_yticks(list(y))
    ax.set_yticklabels(names, fontsize=8)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlabel("time per call / round trip [us] (black tick: target)")
    ax.legend(loc="lower right")
    ax.grid(axis="x", which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json-dir", required=True)
    ap.add_argument("--markdown", required=True)
    ap.add_argument("--plot", required=True)
    ap.add_argument("--command", default="bash bench/run_benchmarks.sh")
    a = ap.parse_args()
    rows = load(a.json_dir)
    plot(rows, a.plot)
    md_dir = Path(a.markdown).resolve().parent
    plot_rel = os.path.relpath(Path(a.plot).resolve(), md_dir)
    kept = kept_sections(a.markdown)
    text = markdown(rows, machine(), a.command, plot_rel)
    if kept:
        text = text.rstrip("\n") + "\n\n" + "\n\n".join(kept) + "\n"
    Path(a.markdown).write_text(text)
    print(f"wrote {a.markdown} and {a.plot}")


if __name__ == "__main__":
    main()
