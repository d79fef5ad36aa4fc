#!/usr/bin/python3
"""What DDS-Security costs: the distributed cycle and a finger's join, secured beside unsecured.

In one run, for each vendor (all Fast DDS, all Cyclone: the two vendors' security plugins do not
interoperate, docs/interop.md) and each protection (unsecured; secured with topic data signed;
secured with topic data encrypted; discovery and liveliness signed resp. encrypted, and the
handshake, in both secured cases), the script

  - runs the realtime node set of hold_4f with 4 fingers at 200 Hz for --seconds and reads
    palm_world's timing line (bench/cycle_bench.py's run(): the cycle is the world's state of step
    k out to every live finger's torques of step k in);
  - starts a node set holding with fingers 0-2 and joins finger 3 --reps times (with a SIGTERM or
    SIGKILL between joins), timing process start to the first command (bench/membership_bench.py's
    run_case(); its probe authenticates as the PKI's monitor).

The PKIs are made into a temporary directory with deploy/security/make_pki.sh and removed after.
Every process is ended by PID; traffic on 127.0.0.1, a domain id of its own per run. Writes a
section between the markers below into `--markdown` (default out/bench/security.md; BENCHMARKS.md
is bench/run_benchmarks.sh's alone).

    /usr/bin/python3 bench/security_bench.py [--build build] [--seconds 20] [--reps 6]
"""

import argparse
import os
import random
import statistics
import subprocess
import sys
import tempfile

import benchlib
import cycle_bench
import membership_bench

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BEGIN, END = "<!-- security:begin -->", "<!-- security:end -->"
PROTECTIONS = ("unsecured", "sign", "encrypt")
VENDORS = ("fastdds", "cyclone")


def make_pki(tmp, protection):
    out = os.path.join(tmp, "pki_" + protection)
    subprocess.run(["/bin/bash", os.path.join(ROOT, "deploy/security/make_pki.sh"), out,
                    "--fingers", "4", "--protection", protection], check=True,
                   stdout=subprocess.DEVNULL)
    return out


def ms(seconds):
    return f"{seconds * 1e3:.3f}" if seconds is not None else "–"


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--build", default=os.path.join(ROOT, "build"))
    p.add_argument("--seconds", type=float, default=20.0, help="wall time of each cycle run")
    p.add_argument("--reps", type=int, default=6, help="joins per case (SIGTERM and SIGKILL in turn between)")
    p.add_argument("--case-seconds", type=float, default=40.0, help="bound of each join case")
    p.add_argument("--vendors", default=",".join(VENDORS))
    p.add_argument("--markdown", default=os.path.join(ROOT, "out", "bench", "security.md"))
    a = p.parse_args(argv)
    cycle_bench.STOP.install()
    membership_bench.STOP = cycle_bench.STOP
    rows = []
    with tempfile.TemporaryDirectory(prefix="palm_security_bench_") as tmp:
        pki = {pr: make_pki(tmp, pr) for pr in PROTECTIONS if pr != "unsecured"}
        config = cycle_bench.scenario(4, 0.005, tmp)
        for vendor in a.vendors.split(","):
            for pr in PROTECTIONS:
                extra = ["--security", pki[pr]] if pr in pki else []
                run_dir = os.path.join(tmp, f"{vendor}_{pr}")
                os.makedirs(run_dir)
                t = cycle_bench.run(a.build, config, 4, 0.005, vendor, False, a.seconds,
                                    random.randint(100, 200), run_dir, extra)
                join_dir = os.path.join(run_dir, "join")
                os.makedirs(join_dir)
                v = dict(world=vendor, planner=vendor, coordinator=vendor, finger=vendor)
                j = membership_bench.run_case(a.build, f"{vendor} {pr}", v, (a.reps + 1) // 2,
                                              a.case_seconds, join_dir, pki.get(pr))
                if cycle_bench.STOP:
                    print("security_bench: stopped, no table written", file=sys.stderr)
                    return 1
                row = dict(vendor=vendor, protection=pr, cycle=t, join=j["join"], failures=j["failures"],
                           load=open("/proc/loadavg").read().split()[0])
                rows.append(row)
                print(f"security_bench: {vendor} {pr}: cycle p50 {ms(t and t['cycle_p50_s'])} ms, "
                      f"joins {['%.3f' % x for x in j['join']]}, failures {j['failures']}", flush=True)
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, check=False).stdout.strip() or "?"
    lines = [BEGIN, "## DDS-Security: the cycle and a finger's join, secured beside unsecured", "",
             f"Command: `/usr/bin/python3 bench/security_bench.py {' '.join(argv)}`, commit {commit}, "
             "one run (every row measured one after the other on the same machine). Realtime node set of "
             "`hold_4f` with 4 fingers at 200 Hz, each vendor on its own, loopback; secured rows use a PKI "
             "of `deploy/security/make_pki.sh --protection sign|encrypt` (governance: unauthenticated "
             "participants refused, join/read/write access control on; *sign*: discovery, liveliness and "
             "every topic's data and metadata SIGNed (AES-GMAC); *encrypt*: all of those ENCRYPTed "
             "(AES-GCM)). Cycle as in the distributed-cycle section (world's state of step k out to every "
             f"finger's torques of step k in), {a.seconds:g} s per row. Join: process start of finger 3 to "
             "the first command it is sent, with fingers 0-2 holding (bench/membership_bench.py's method; "
             "its probe reads as the PKI's monitor), SIGTERM or SIGKILL in turn between joins.", "",
             "| DDS | protection | cycle p50 [ms] | p99 [ms] | max [ms] | rate [steps/s] | misses | join median [ms] "
             "| join max [ms] | joins | failures | load |",
             "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for r in rows:
        t = r["cycle"]
        rate = f"{t['steps'] / max(t['seconds'], 1e-9):.0f}" if t else "–"
        cyc = (f"{ms(t['cycle_p50_s'])} | {ms(t['cycle_p99_s'])} | {t['cycle_max_s'] * 1e3:.1f} | {rate} | "
               f"{t['deadline_missed']}") if t else "– | – | – | – | –"
        js = r["join"]
        join = (f"{statistics.median(js) * 1e3:.0f} | {max(js) * 1e3:.0f} | {len(js)}") if js else "– | – | 0"
        lines.append(f"| {r['vendor']} | {r['protection']} | {cyc} | {join} | {len(r['failures'])} | {r['load']} |")
    notes = [f"- {r['vendor']} {r['protection']}: " + "; ".join(r["failures"][:3]) for r in rows if r["failures"]]
    if notes:
        lines += ["", "Failures:", ""] + notes
    lines += ["", END]
    benchlib.write_section(a.markdown, BEGIN, END, "\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
