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
t = step x --time-step (default 0.005 s, palm's scenarios). The forces are the CSV's quantities:
the world integrates step k with the torques of step k and publishes the result with step k+1, so
step k's forces are read from the samples of step k+1: the sum over the fingers commanded in
contact mode of their actuator force b_i (palm/finger/state's force, from the torques the world
applied) less their weight m_i g (m_i from palm/finger/descriptor, g from --gravity, default
9.81 m/s^2; 0 for a scenario without gravity on the fingers), and the sum of the world's contact
forces on the object (palm/finger/joint_state's contact_force). The support phase is not on any
topic (0). The MCAP is read record by record (zstd chunks, python3-zstandard), so a file cut short
plots up to its last complete chunk.

Every finger is drawn as its own path, broken wherever it has no sample of the next step (a finger
that joins or leaves starts or ends its line there); the time axes mark each finger's join and
leave (dotted), the steps a finger in contact was held at its linkage's limit (the CSV's
f<i>_limit), and reference pauses when the recording has them (a counter column named
reference_pauses: each increment marks one).
"""

import argparse
import csv
import math
import struct
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


# palm's CDR (XCDR1, little endian, 4-byte header; every primitive aligned to its size from the
# first byte after the header) for the fields the figures use, in idl/palm.idl order.
COUNTERS = ("torque_clips reach_stops contact_overruns limit_contacts limit_slips limit_breaks "
            "speed_clips contact_breaks regrasps").split()  # PALM_RUN_COUNTERS, ObjectState's order
CDR_FIELDS = {
    "palm::ObjectState": "step:Q stamp_ns:q x:d y:d theta:d vx:d vy:d omega:d " +
                         " ".join(f"{k}:I" for k in COUNTERS),
    "palm::ObjectReference": "step:Q stamp_ns:q x:d y:d theta:d vx:d vy:d omega:d ax:d ay:d alpha:d",
    "palm::WrenchCommand": "step:Q stamp_ns:q fx:d fy:d mz:d",
    "palm::FingerState": "finger_id:I step:Q stamp_ns:q mode:I px:d py:d vx:d vy:d fx:d fy:d in_contact:?",
    "palm::FingerCommand": "finger_id:I step:Q stamp_ns:q mode:I",
    "palm::JointState": "finger_id:I in_contact:? step:Q stamp_ns:q q1:d q4:d dq1:d dq4:d tau1:d tau4:d "
                        "ex:d ey:d evx:d evy:d contact_angle:d cfx:d cfy:d",
    "palm::FingerDescriptor": "finger_id:I step:Q stamp_ns:q kind:I host:s base_x:d base_y:d base_angle:d "
                              "l1:d l2:d l3:d l4:d l5:d eo_x:d eo_y:d jmin1:d jmin4:d jmax1:d jmax4:d "
                              "tmax1:d tmax4:d endpoint_mass:d",
}
CONTACT_MODE = 1  # palm::FingerMode FINGER_MODE_CONTACT


def decode_cdr(schema, data):
    """The fields of CDR_FIELDS[schema] from a message's bytes; None when they do not decode."""
    if len(data) < 4 or data[0] != 0x00 or data[1] != 0x01:
        return None
    out, at = {}, 4
    for field in CDR_FIELDS[schema].split():
        name, code = field.split(":")
        if code == "s":  # string: its length (with the NUL) as a uint32, then its bytes
            at += (4 - (at - 4) % 4) % 4
            if at + 4 > len(data):
                return None
            n = struct.unpack_from("<I", data, at)[0]
            if at + 4 + n > len(data):
                return None
            out[name] = data[at + 4:at + 4 + n].rstrip(b"\0").decode("utf-8", "replace")
            at += 4 + n
            continue
        size = struct.calcsize(code)
        at += (size - (at - 4) % size) % size
        if at + size > len(data):
            return None
        out[name] = struct.unpack_from("<" + code, data, at)[0]
        at += size
    return out


def read_mcap(path):
    """(topic, schema name, message bytes) of every message of an MCAP file, in file order, up to
    its last complete record; chunks decompressed (zstd or none) and their CRC checked."""
    import zlib
    data = open(path, "rb").read()
    if not data.startswith(b"\x89MCAP0\r\n"):
        raise SystemExit(f"{path}: not an MCAP file")
    schemas, channels, out = {}, {}, []

    def string(b, at):
        n = struct.unpack_from("<I", b, at)[0]
        return b[at + 4:at + 4 + n].decode("utf-8", "replace"), at + 4 + n

    def records(b, at, end):
        while at + 9 <= end:
            op, n = struct.unpack_from("<BQ", b, at)
            if at + 9 + n > end:
                return  # cut short: up to the last complete record
            yield op, b[at + 9:at + 9 + n]
            at += 9 + n

    def handle(op, body):
        if op == 0x03:  # Schema: id, name, encoding, data
            sid = struct.unpack_from("<H", body, 0)[0]
            name, _ = string(body, 2)
            schemas[sid] = name
        elif op == 0x04:  # Channel: id, schema id, topic, ...
            cid, sid = struct.unpack_from("<HH", body, 0)
            topic, _ = string(body, 4)
            channels[cid] = (topic, sid)
        elif op == 0x05:  # Message: channel, sequence, log time, publish time, data
            cid = struct.unpack_from("<H", body, 0)[0]
            topic, sid = channels.get(cid, (None, None))
            if topic is not None:
                out.append((topic, schemas.get(sid), body[22:]))
        elif op == 0x06:  # Chunk: start, end, size, crc, compression, records
            size, crc = struct.unpack_from("<QI", body, 16)
            compression, at = string(body, 28)
            n = struct.unpack_from("<Q", body, at)[0]
            packed = body[at + 8:at + 8 + n]
            if compression == "zstd":
                import zstandard
                plain = zstandard.ZstdDecompressor().decompress(packed, max_output_size=size)
            elif compression == "":
                plain = packed
            else:
                raise SystemExit(f"{path}: chunk compression '{compression}' not supported")
            if crc != 0 and zlib.crc32(plain) & 0xffffffff != crc:
                raise SystemExit(f"{path}: a chunk's CRC does not match")
            for op2, body2 in records(plain, 0, len(plain)):
                handle(op2, body2)

    for op, body in records(data, 8, len(data)):
        if op == 0x02:  # Footer: the end
            break
        handle(op, body)
    return out


def load_mcap(path, time_step, gravity=9.81):
    """The CSV's columns the figures use, rebuilt per object-state step from an MCAP recording."""
    by_step, mass = {}, {}
    for topic, schema, data in read_mcap(path):
        if schema not in CDR_FIELDS:
            continue
        m = decode_cdr(schema, data)
        if m is None:
            continue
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
    p.add_argument("--figure", default="all", choices=["all", "forces", "tracking", "paths"])
    p.add_argument("--time-step", type=float, default=0.005, help="an MCAP recording's step [s] (default 0.005)")
    p.add_argument("--gravity", type=float, default=9.81,
                   help="an MCAP recording's gravity on the fingers [m/s^2] (default 9.81)")
    a = p.parse_args(argv)
    base, ext = (a.recording[:-4], a.recording[-4:]) if a.recording.endswith(".csv") else (
        (a.recording[:-5], ".mcap") if a.recording.endswith(".mcap") else (a.recording, ""))
    prefix = a.out or base
    c, fingers = (load_mcap(a.recording, a.time_step, a.gravity) if ext == ".mcap"
                  else load(a.recording))
    if a.figure in ("all", "forces"):
        forces(c, fingers, prefix + "_forces.png")
    if a.figure in ("all", "tracking"):
        tracking(c, fingers, prefix + "_tracking.png")
    if a.figure in ("all", "paths"):
        paths(c, fingers, prefix + "_paths.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
