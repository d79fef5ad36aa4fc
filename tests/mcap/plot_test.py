#!/usr/bin/python3
"""palm_plot.py draws the paper's figures from an MCAP recording as from the world's CSV.

A lockstep run (hold_4f, 4 fingers, 1 s = 200 steps) recorded both ways (`palm_launch.py --record
run.mcap --record run.csv`). palm_plot's two loaders give, for every step of the CSV, the same
series: the object pose to the last bit, the reference and the wrench, each finger's endpoint and
commanded mode to the CSV's printed precision (7 digits); the contact flags agree on nearly every
step (the CSV's are the world's after its integration, the MCAP's the fingers' before); the forces
figure's series are the same quantities from both: the world's contact-force sums and the world's
counters to the CSV's precision, the actuator sums less the fingers' weight within 0.1 mN on half
and 1 mN on 90 % of the steps and 20 mN on all (the MCAP's b_i are the fingers' own, from the same
torques at the next step's joint angles: they differ where the joints move fast, at a
touch-down). Paths are drawn per finger and broken where a finger has no sample of the next step.
The three figures are drawn from each file.

  plot_test.py BUILD_DIR SOURCE_DIR
Exit 77 (skipped) without python3-zstandard (deploy/install-deps.sh).
"""
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile

BUILD, SRC = sys.argv[1], sys.argv[2]
DOMAIN = 100 + os.getpid() % 101
EXACT = ["x", "y", "theta"]
PRINTED = ["t", "ref_x", "ref_y", "ref_theta", "fx", "fy"]  # %.7g in the CSV
failures = []


def expect(ok, what):
    if not ok:
        failures.append(what)
        print(f"plot_test: FAILED: {what}", flush=True)


def main():
    if importlib.util.find_spec("zstandard") is None:
        print("plot_test: skipped: needs python3-zstandard")
        return 77
    sys.path.insert(0, os.path.join(SRC, "nodes/tools/plot"))
    import numpy as np
    import palm_plot
    tmp = tempfile.mkdtemp(prefix="palm_plot_")
    try:
        scenario = os.path.join(tmp, "hold.yaml")
        with open(os.path.join(SRC, "deploy/scenarios/hold_4f.yaml")) as f:
            text = re.sub(r"(?m)^duration: .*$", "duration: 1", f.read())
        with open(scenario, "w") as f:
            f.write(text)
        mcap, csv_path = os.path.join(tmp, "run.mcap"), os.path.join(tmp, "run.csv")
        r = subprocess.run([sys.executable, os.path.join(SRC, "deploy/palm_launch.py"), "--scenario", scenario,
                            "--build", BUILD, "--clock", "lockstep", "--domain", str(DOMAIN), "--logs",
                            os.path.join(tmp, "logs"), "--record", mcap, "--record", csv_path, "--timeout", "120"],
                           capture_output=True, text=True, timeout=180)
        expect(r.returncode == 0, f"the run ended with {r.returncode}:\n{(r.stdout + r.stderr)[-2000:]}")
        c, fingers_c = palm_plot.load(csv_path)
        m, fingers_m = palm_plot.load_mcap(palm_plot.palm_mcap.Recording(mcap), 0.005)
        expect(fingers_c == fingers_m == ["0", "1", "2", "3"], f"fingers {fingers_c} (CSV), {fingers_m} (MCAP)")
        at = {int(s): i for i, s in enumerate(m["step"])}
        pairs = [(i, at[int(s)]) for i, s in enumerate(c["step"]) if int(s) in at]
        expect(len(c["step"]) == 200 and len(pairs) == len(c["step"]),
               f"{len(pairs)} of the CSV's {len(c['step'])} steps in the MCAP")
        ci = np.array([i for i, _ in pairs], dtype=int)
        mi = np.array([j for _, j in pairs], dtype=int)
        for k in EXACT:
            expect(np.array_equal(c[k][ci], m[k][mi]), f"{k}: not equal to the bit")
        per_finger = [f"f{i}_{k}" for i in fingers_c for k in ("x", "y", "mode")]
        for k in PRINTED + per_finger:
            a, b = c[k][ci], m[k][mi]
            ok = np.isclose(a, b, rtol=1e-6, atol=1e-9) | (np.isnan(a) & np.isnan(b))
            expect(ok.all(), f"{k}: {int((~ok).sum())} of {len(ok)} steps differ beyond the CSV's 7 digits")
        # The forces figure's series: the same quantities from both (the last step has no next
        # step in the MCAP).
        last = ci[:-1], mi[:-1]
        for k in ("contact_fx", "contact_fy", "contact_force_err"):  # the world's, printed to 6-7 digits
            a, b = c[k][last[0]], m[k][last[1]]
            ok = np.isclose(a, b, rtol=1e-5, atol=1e-5)
            expect(ok.all(), f"{k}: {int((~ok).sum())} of {len(ok)} steps differ beyond the CSV's digits")
        for k in ("sum_fx", "sum_fy", "force_err"):  # b_i at the next step's joint angles
            d = np.abs(c[k][last[0]] - m[k][last[1]])
            print(f"plot_test: {k}: |CSV - MCAP| median {np.median(d):.2g} N, p90 {np.quantile(d, 0.9):.2g} N, "
                  f"max {d.max():.2g} N", flush=True)
            expect(np.median(d) < 1e-4 and np.quantile(d, 0.9) < 1e-3 and d.max() < 0.02,
                   f"{k}: |CSV - MCAP| p90 {np.quantile(d, 0.9):.3g} N, max {d.max():.3g} N")
        expect(abs(float(np.mean(c["sum_fy"][last[0]] - m["sum_fy"][last[1]]))) < 1e-3,
               "sum_fy: the MCAP's carries an offset (the fingers' weight?)")
        for k in palm_plot.COUNTERS:
            expect(np.array_equal(c[k][last[0]], m[k][last[1]]), f"counter {k}: differs")
        # Paths: one line per finger, broken where a step has no sample.
        steps = np.arange(10, dtype=float)
        x = np.array([np.nan, 1, 2, 3, np.nan, np.nan, 6, 7, 8, np.nan])
        runs = palm_plot.segments(steps, x, x)
        expect([list(r[0]) for r in runs] == [[1, 2, 3], [6, 7, 8]], f"segments: {runs}")
        gap = np.array([0, 1, 2, 5, 6], dtype=float)
        runs = palm_plot.segments(gap, gap, gap)
        expect([list(r[0]) for r in runs] == [[0, 1, 2], [5, 6]], f"segments across a step gap: {runs}")
        ev = palm_plot.events({"t": steps * 0.005, "f3_x": x}, ["3"])
        expect([e[1] for e in ev] == ["3 joins", "3 leaves", "3 joins", "3 leaves"], f"events: {ev}")
        for i in fingers_c:
            a, b = c[f"f{i}_contact"][ci], m[f"f{i}_contact"][mi]
            expect((a == b).mean() >= 0.95, f"finger {i}: contact flags agree on {(a == b).mean():.0%} of steps")
        for path, name in ((csv_path, "csv"), (mcap, "mcap")):
            prefix = os.path.join(tmp, name)
            p = subprocess.run([sys.executable, os.path.join(SRC, "nodes/tools/plot/palm_plot.py"), path, "--out", prefix],
                               capture_output=True, text=True, timeout=120)
            expect(p.returncode == 0, f"palm_plot.py {name}: {p.stderr[-1000:]}")
            for fig in ("forces", "tracking", "paths"):
                png = f"{prefix}_{fig}.png"
                expect(os.path.exists(png) and os.path.getsize(png) > 10000, f"{png} missing or empty")
        print(f"plot_test: {len(pairs)} steps: pose, reference, wrench, endpoints, modes, forces and counters from "
              f"the MCAP equal the CSV's; figures drawn from both", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return int(bool(failures))


if __name__ == "__main__":
    sys.exit(main())
