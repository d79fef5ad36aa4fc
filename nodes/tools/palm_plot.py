#!/usr/bin/python3
"""Turns a palm_run recording (CSV, columns in nodes/hand/include/palm/hand/recorder.h) into PNG
figures like the paper's: Fig. 6 (reference force against the sum of finger forces, and the
force-sum error), Fig. 7 (object pose against reference per axis) and Fig. 8 (finger endpoint
paths with the object and the contact points).

usage: palm_plot.py RECORDING.csv [--out PREFIX] [--figure all|forces|tracking|paths]
Writes PREFIX_forces.png, PREFIX_tracking.png, PREFIX_paths.png (PREFIX defaults to the CSV name).
"""

import argparse
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{path}: no rows")
    cols = {k: np.array([float(r[k]) for r in rows]) for k in rows[0].keys()}
    fingers = sorted({k.split("_")[0][1:] for k in cols if k.startswith("f") and k.endswith("_mode")},
                     key=int)
    return cols, fingers


def forces(c, out):
    t = c["t"]
    held = (c["contacts"] >= 2) & (c["supported"] == 0)
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t, c["fy"], "k--", label="reference $F_y$ (planner)")
    ax[0].plot(t, c["sum_fy"], "b", lw=0.8, label=r"$\sum_i f_{y,i}$ (finger actuators)")
    ax[0].set_ylabel("force [N]")
    ax[0].legend(loc="best")
    err_x = np.where(held, c["fx"] - c["sum_fx"], np.nan)
    err_y = np.where(held, c["fy"] - c["sum_fy"], np.nan)
    ax[1].plot(t, 1e3 * err_x, lw=0.8, label="x")
    ax[1].plot(t, 1e3 * err_y, lw=0.8, label="y")
    ax[1].set_ylabel("force-sum error [mN]")
    ax[1].legend(loc="best")
    ax[2].plot(t, 1e3 * np.where(held, c["force_err"], np.nan), lw=0.8, label="actuator sum")
    ax[2].plot(t, 1e3 * np.where(held, c["contact_force_err"], np.nan), lw=0.6, alpha=0.7,
               label="world contact forces")
    ax[2].set_yscale("log")
    ax[2].set_ylabel("|error| [mN]")
    ax[2].set_xlabel("time [s]")
    ax[2].legend(loc="best")
    fig.suptitle("Force distribution (cf. Fig. 6a-c)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def tracking(c, out):
    t = c["t"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for a, key, scale, unit in ((ax[0], "x", 1e3, "x [mm]"), (ax[1], "y", 1e3, "y [mm]"),
                                (ax[2], "theta", 1.0, r"$\theta$ [rad]")):
        a.plot(t, scale * c["ref_" + key], "k--", label="reference")
        a.plot(t, scale * c[key], "b", lw=0.9, label="object")
        a.set_ylabel(unit)
    ax[0].legend(loc="best")
    ax[2].set_xlabel("time [s]")
    fig.suptitle("Object pose against reference (cf. Fig. 7, 8b)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def paths(c, fingers, out):
    fig, ax = plt.subplots(figsize=(7, 7))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for n, i in enumerate(fingers):
        x, y = c[f"f{i}_x"], c[f"f{i}_y"]
        ok = np.isfinite(x)
        col = colours[n % len(colours)]
        # The region each finger visited, shaded (the workspace it used).
        if ok.sum() > 3:
            ax.fill(np.append(x[ok], x[ok][0]), np.append(y[ok], y[ok][0]), color=col, alpha=0.06)
        ax.plot(1e0 * x[ok], y[ok], color=col, lw=0.7, label=f"finger {i}")
        ax.plot(x[ok][0], y[ok][0], "o", color=col, mfc="none", ms=9)
        touch = ok & (c[f"f{i}_contact"] > 0.5)
        ax.plot(x[touch], y[touch], ".", color=col, ms=1.5)
    # Object outline at a few instants (5 cm disc assumed only for the picture: its path).
    ax.plot(c["x"], c["y"], "k", lw=1.0, label="object centre")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Finger endpoint paths (circles: starts; dots: in contact) (cf. Fig. 6d, 8a)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("recording")
    p.add_argument("--out", default=None, help="output prefix (default: recording without .csv)")
    p.add_argument("--figure", default="all", choices=["all", "forces", "tracking", "paths"])
    a = p.parse_args(argv)
    prefix = a.out or (a.recording[:-4] if a.recording.endswith(".csv") else a.recording)
    c, fingers = load(a.recording)
    if a.figure in ("all", "forces"):
        forces(c, prefix + "_forces.png")
    if a.figure in ("all", "tracking"):
        tracking(c, prefix + "_tracking.png")
    if a.figure in ("all", "paths"):
        paths(c, fingers, prefix + "_paths.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
