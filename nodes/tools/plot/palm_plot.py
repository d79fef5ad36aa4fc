#!/usr/bin/python3
"""Turns a palm recording into PNG figures like the paper's: Fig. 6 (reference force against the
sum of finger forces, and the force-sum error), Fig. 7 (object pose against reference per axis) and
Fig. 8 (finger endpoint paths with the object and the contact points).

usage: palm_plot.py RECORDING.csv|RECORDING.mcap [--out PREFIX] [--figure all|forces|tracking|paths]
                    [--time-step S]
Writes PREFIX_forces.png, PREFIX_tracking.png, PREFIX_paths.png (PREFIX defaults to the recording's
name without its extension).

RECORDING.csv: the world's CSV (columns in nodes/control/hand/include/palm/hand/recorder.h).
RECORDING.mcap: palm_record's file; the same series are rebuilt from its messages, per step of the
object state: the pose and the world's counters (palm/object/state), the reference
(palm/object/reference) and the wrench (palm/object/wrench) of that step, each finger's state
(palm/finger/state: endpoint, in_contact) and command (palm/finger/command: its mode) of that step,
t = step x --time-step (default: the time_step of the scenario attached to the recording, else
0.005 s). It prints where the recording comes from (its metadata: palm's version and commit, the
scenario, the nodes with their vendors and hosts). The forces are the CSV's quantities:
the world integrates step k with the torques of step k and publishes the result with step k+1, so
step k's forces are read from the samples of step k+1: the sum over the fingers commanded in
contact mode of their actuator force b_i (palm/finger/state's force, from the torques the world
applied) less their weight m_i g (m_i from palm/finger/descriptor, g from --gravity, default
9.81 m/s^2; 0 for a scenario without gravity on the fingers), and the sum of the world's contact
forces on the object (palm/finger/joint_state's contact_force). The support phase is not on any
topic (0). The MCAP is read with palm_mcap (nodes/tools/plot/palm_mcap.py: through the file's index; a file cut
short record by record, up to its last complete chunk).

Every finger is drawn as its own path, broken wherever it has no sample of the next step (a finger
that joins or leaves starts or ends its line there); the time axes mark each finger's join and
leave (dotted), the steps a finger in contact was held at its linkage's limit (the CSV's
f<i>_limit), and reference pauses when the recording has them (a counter column named
reference_pauses: each increment marks one).
"""

import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# palm_mcap beside this file (the source tree), or in <prefix>/share/palm/python (installed).
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE if os.path.exists(os.path.join(HERE, "palm_mcap.py"))
                else os.path.join(os.path.dirname(HERE), "share", "palm", "python"))
import palm_mcap  # noqa: E402


COUNTERS = ("torque_clips reach_stops contact_overruns limit_contacts limit_slips limit_breaks "
            "speed_clips contact_breaks regrasps").split()  # PALM_RUN_COUNTERS, ObjectState's order
CONTACT_MODE = 1  # palm::FingerMode FINGER_MODE_CONTACT
TOPICS = {"palm/object/state", "palm/object/reference", "palm/object/wrench", "palm/finger/state",
          "palm/finger/command", "palm/finger/joint_state", "palm/finger/descriptor"}


def flat(topic, m):
    """A decoded message (palm_mcap: the IDL's field names) with the arrays the figures use as
    scalars: a finger state's position and force (px, py, fx, fy), a joint state's contact force
    (cfx, cfy)."""
    if topic == "palm/finger/state":
        m = dict(m, px=m["position"][0], py=m["position"][1], fx=m["force"][0], fy=m["force"][1])
    elif topic == "palm/finger/joint_state":
        m = dict(m, cfx=m["contact_force"][0], cfy=m["contact_force"][1])
    return m


def origin_line(rec):
    """Where a recording comes from, in one line (its "palm" metadata)."""
    o = rec.metadata.get("palm")
    if o is None:
        return "the recording states no origin (no \"palm\" metadata)"
    line = (f"recorded by palm {o.get('palm_version', '?')} (commit {o.get('palm_commit', '?')}) on "
            f"{o.get('recorder_host', '?')} at {o.get('started_utc', '?')}")
    if "scenario" in o:
        line += f", scenario {o['scenario']}"
    nodes = sorted(k[len("palm.node."):] for k in rec.metadata if k.startswith("palm.node."))
    if nodes:
        line += ", nodes " + " ".join(f"{n} ({rec.metadata['palm.node.' + n].get('vendor', '?')} on "
                                      f"{rec.metadata['palm.node.' + n].get('host', '?')})" for n in nodes)
    return line


def scenario_time_step(rec):
    """The time_step of the scenario attached to a recording, None without one."""
    for att in rec.attachments:
        if att.media_type == "application/yaml":
            import yaml
            try:
                s = yaml.safe_load(att.data.decode("utf-8"))
            except (yaml.YAMLError, UnicodeDecodeError):
                return None
            if isinstance(s, dict) and isinstance(s.get("time_step", 0.005), (int, float)):
                return float(s.get("time_step", 0.005))
    return None


def load_mcap(rec, time_step, gravity=9.81):
    """The CSV's columns the figures use, rebuilt per object-state step from an MCAP recording (a
    palm_mcap.Recording)."""
    path = rec.path
    by_step, mass = {}, {}
    for msg in rec.messages(topics=TOPICS):
        topic = msg.topic
        if msg.value is None:
            continue
        m = flat(topic, msg.value)
        if topic == "palm/finger/descriptor":
            mass[m["finger_id"]] = m["endpoint_mass"]
            continue
        row = by_step.setdefault(m["step"], {"fingers": {}, "commands": {}, "joints": {}})
        if topic == "palm/object/state":
            row["object"] = m
        elif topic == "palm/object/reference":
            row.setdefault("reference", m)
        elif topic == "palm/object/wrench":
            row.setdefault("wrench", m)
        elif topic == "palm/finger/state":
            row["fingers"].setdefault(m["finger_id"], m)
        elif topic == "palm/finger/command":
            row["commands"][m["finger_id"]] = m  # the last: a resent step is answered again
        elif topic == "palm/finger/joint_state":
            row["joints"].setdefault(m["finger_id"], m)
    steps = sorted(k for k, r in by_step.items() if "object" in r)
    if not steps:
        raise SystemExit(f"{path}: no object state")
    fingers = sorted({i for r in by_step.values() for i in r["fingers"]})
    nan = float("nan")
    cols = {k: [] for k in ("t", "step", "x", "y", "theta", "ref_x", "ref_y", "ref_theta", "fx", "fy",
                            "sum_fx", "sum_fy", "contact_fx", "contact_fy", "force_err",
                            "contact_force_err", "contacts", "supported") + tuple(COUNTERS)}
    for i in fingers:
        for k in ("mode", "x", "y", "contact"):
            cols[f"f{i}_{k}"] = []
    empty = {"fingers": {}, "commands": {}, "joints": {}}
    for k in steps:
        r = by_step[k]
        after = by_step.get(k + 1, empty)  # what the world integrated in step k
        o, ref, w = r["object"], r.get("reference"), r.get("wrench")
        cols["t"].append(k * time_step)
        cols["step"].append(k)
        for a in ("x", "y", "theta"):
            cols[a].append(o[a])
            cols["ref_" + a].append(ref[a] if ref else nan)
        for c in COUNTERS:  # the world's, up to this step: the next state's
            cols[c].append(by_step.get(k + 1, r).get("object", o)[c])
        cols["fx"].append(w["fx"] if w else nan)
        cols["fy"].append(w["fy"] if w else nan)
        sx = sy = cx = cy = 0.0
        touching = 0
        complete = True
        for i in fingers:
            st = r["fingers"].get(i)
            cmd = r["commands"].get(i)
            cols[f"f{i}_mode"].append(cmd["mode"] if cmd else 0.0)
            cols[f"f{i}_x"].append(st["px"] if st else nan)
            cols[f"f{i}_y"].append(st["py"] if st else nan)
            cols[f"f{i}_contact"].append((1.0 if st["in_contact"] else 0.0) if st else nan)
            js = after["joints"].get(i)
            if js and js["in_contact"]:
                touching += 1
                cx += js["cfx"]
                cy += js["cfy"]
            if st and cmd and cmd["mode"] == CONTACT_MODE:
                nxt = after["fingers"].get(i)
                if nxt is None:
                    complete = False
                    continue
                sx += nxt["fx"]
                sy += nxt["fy"] - mass.get(i, 0.0) * gravity
        if not complete or not after["joints"]:
            sx = sy = cx = cy = nan  # the recording ends (or misses) the next step
        cols["sum_fx"].append(sx)
        cols["sum_fy"].append(sy)
        cols["contact_fx"].append(cx)
        cols["contact_fy"].append(cy)
        cols["force_err"].append(math.hypot(cols["fx"][-1] - sx, cols["fy"][-1] - sy))
        cols["contact_force_err"].append(math.hypot(cols["fx"][-1] - cx, cols["fy"][-1] - cy))
        cols["contacts"].append(touching)
        cols["supported"].append(0.0)
    return {k: np.array(v, dtype=float) for k, v in cols.items()}, [str(i) for i in fingers]


def segments(steps, x, y):
    """A finger's path as (x, y) runs of consecutive steps: a run ends where the next step has no
    sample (the finger left, has not joined yet, or the recording misses it)."""
    ok = np.isfinite(x) & np.isfinite(y)
    runs, start = [], None
    for n in range(len(x)):
        if ok[n] and start is None:
            start = n
        last = n + 1 == len(x) or not ok[n + 1] or steps[n + 1] - steps[n] != 1
        if start is not None and (not ok[n] or last):
            end = n + 1 if ok[n] else n
            if end > start:
                runs.append((x[start:end], y[start:end]))
            start = None
    return runs


def events(c, fingers):
    """(time, label) of each finger's joins and leaves (the first and last step of each of its runs
    within the recording) and of each reference pause (increments of reference_pauses)."""
    t, out = c["t"], []
    for i in fingers:
        ok = np.isfinite(c[f"f{i}_x"])
        for n in range(len(t)):
            if ok[n] and (n == 0 or not ok[n - 1]) and n > 0:
                out.append((t[n], f"{i} joins"))
            if ok[n] and n + 1 < len(t) and not ok[n + 1]:
                out.append((t[n], f"{i} leaves"))
    if "reference_pauses" in c:
        p = np.nan_to_num(c["reference_pauses"])
        for n in np.nonzero(np.diff(p) > 0)[0]:
            out.append((t[n + 1], "pause"))
    return out


def mark(ax, c, fingers):
    """Joins, leaves and pauses as vertical lines on each time axis; limit contacts as a rug."""
    for when, label in events(c, fingers):
        for a in ax:
            a.axvline(when, color="grey", ls=":" if "pause" not in label else "--", lw=0.8)
        ax[0].annotate(label, (when, 1.0), xycoords=("data", "axes fraction"), fontsize=7,
                       rotation=90, va="top", ha="right", color="grey")
    limit = np.zeros(len(c["t"]), dtype=bool)
    for i in fingers:
        if f"f{i}_limit" in c:
            limit |= np.nan_to_num(c[f"f{i}_limit"]) > 0.5
    if limit.any():
        ax[-1].plot(c["t"][limit], np.zeros(limit.sum()), "|", color="r", ms=6,
                    transform=ax[-1].get_xaxis_transform(), label="limit contact")


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{path}: no rows")
    cols = {k: np.array([float(r[k]) for r in rows]) for k in rows[0].keys()}
    fingers = sorted({k.split("_")[0][1:] for k in cols if k.startswith("f") and k.endswith("_mode")},
                     key=int)
    return cols, fingers


def forces(c, fingers, out):
    t = c["t"]
    held = (c["contacts"] >= 2) & (c["supported"] == 0)
    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    ax[0].plot(t, c["fy"], "k--", label="reference $F_y$ (planner)")
    ax[0].plot(t, c["sum_fy"], "b", lw=0.8, label=r"$\sum_i (b_i - m_i g)_y$ (finger actuators)")
    ax[0].plot(t, c["contact_fy"], "g", lw=0.6, alpha=0.7, label=r"$\sum_i f_{y,i}$ (world contacts)")
    ax[0].set_ylabel("force [N]")
    ax[0].legend(loc="best", fontsize=8)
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
    mark(ax, c, fingers)
    ax[2].legend(loc="best")
    fig.suptitle("Force distribution (cf. Fig. 6a-c)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def tracking(c, fingers, out):
    t = c["t"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for a, key, scale, unit in ((ax[0], "x", 1e3, "x [mm]"), (ax[1], "y", 1e3, "y [mm]"),
                                (ax[2], "theta", 1.0, r"$\theta$ [rad]")):
        a.plot(t, scale * c["ref_" + key], "k--", label="reference")
        a.plot(t, scale * c[key], "b", lw=0.9, label="object")
        a.set_ylabel(unit)
    ax[0].legend(loc="best")
    ax[2].set_xlabel("time [s]")
    mark(ax, c, fingers)
    fig.suptitle("Object pose against reference (cf. Fig. 7, 8b)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def paths(c, fingers, out):
    fig, ax = plt.subplots(figsize=(7, 7))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for n, i in enumerate(fingers):
        x, y = c[f"f{i}_x"], c[f"f{i}_y"]
        col = colours[n % len(colours)]
        for k, (sx, sy) in enumerate(segments(c["step"], x, y)):
            ax.plot(sx, sy, color=col, lw=0.7, label=f"finger {i}" if k == 0 else None)
            ax.plot(sx[0], sy[0], "o", color=col, mfc="none", ms=9)
            ax.plot(sx[-1], sy[-1], "x", color=col, ms=6)
        touch = np.isfinite(x) & (c[f"f{i}_contact"] > 0.5)
        ax.plot(x[touch], y[touch], ".", color=col, ms=1.5)
        if f"f{i}_limit" in c:
            held = np.isfinite(x) & (np.nan_to_num(c[f"f{i}_limit"]) > 0.5)
            ax.plot(x[held], y[held], "s", color="r", ms=2.5, mfc="none")
    # Object outline at a few instants (5 cm disc assumed only for the picture: its path).
    ax.plot(c["x"], c["y"], "k", lw=1.0, label="object centre")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Finger endpoint paths (o: a path starts, x: it ends; dots: in contact; red squares:\n"
                 "held at its limit) (cf. Fig. 6d, 8a)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("recording")
    p.add_argument("--out", default=None, help="output prefix (default: recording without .csv)")
    p.add_argument("--figure", default="all", choices=["all", "forces", "tracking", "paths"],
                   help="the figures to draw (default all)")
    p.add_argument("--time-step", type=float, default=None,
                   help="an MCAP recording's step [s] (default: its attached scenario's, else 0.005)")
    p.add_argument("--gravity", type=float, default=9.81,
                   help="an MCAP recording's gravity on the fingers [m/s^2] (default 9.81)")
    a = p.parse_args(argv)
    base, ext = (a.recording[:-4], a.recording[-4:]) if a.recording.endswith(".csv") else (
        (a.recording[:-5], ".mcap") if a.recording.endswith(".mcap") else (a.recording, ""))
    prefix = a.out or base
    if ext == ".mcap":
        try:
            rec = palm_mcap.Recording(a.recording)
        except (OSError, palm_mcap.McapError) as e:
            raise SystemExit(f"palm_plot: {e}")
        print(f"palm_plot: {a.recording}: {origin_line(rec)}", flush=True)
        step = a.time_step or scenario_time_step(rec) or 0.005
        c, fingers = load_mcap(rec, step, a.gravity)
    else:
        c, fingers = load(a.recording)
    if a.figure in ("all", "forces"):
        forces(c, fingers, prefix + "_forces.png")
    if a.figure in ("all", "tracking"):
        tracking(c, fingers, prefix + "_tracking.png")
    if a.figure in ("all", "paths"):
        paths(c, fingers, prefix + "_paths.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
