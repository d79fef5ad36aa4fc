#!/usr/bin/python3
"""A recording states its origin, and palm_mcap.py reads it and every message.

A lockstep run (hold_4f, 1 s, --dds mixed: nodes on both vendors) recorded by `palm_launch.py
--record run.mcap --record run.csv`. Read with nodes/tools/plot/palm_mcap.py (the index and the CDR, no
dependency beyond python3-zstandard):
- metadata "palm": palm's version (CMakeLists.txt's) and commit (12 hex digits of HEAD or an
  ancestor, the build's, "-dirty" allowed; "unknown" outside a git checkout), the recorder's host and vendor, the
  scenario's name; the scenario's text attached whole (application/yaml);
- "palm.node.<process>" for the world, planner, coordinator and fingers 0..3: the program, its
  flags (naming its vendor: --dds), this host, and the vendor --dds mixed gives it (world and even
  fingers Fast DDS, odd fingers and the replicas 1 Cyclone); "palm.launch": clock and command;
- "palm.seen": the fingers 0..3 with this host;
- every message decodes; the per-topic counts equal palm_record's JSON; the object states equal the
  world's CSV rows to the last bit;
- `palm_replay --info` prints the same metadata and attachments; palm_plot.py draws from the file
  and names its commit;
- a copy cut short (no summary) still gives the metadata and the complete chunks' messages.

  origin_test.py BUILD_DIR SOURCE_DIR
Exit 77 (skipped) without python3-zstandard.
"""
import csv
import importlib.util
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile

BUILD, SRC = sys.argv[1], sys.argv[2]
DOMAIN = 200 + os.getpid() % 30
sys.path.insert(0, os.path.join(SRC, "tests/mcap"))
sys.path.insert(0, os.path.join(SRC, "nodes/tools/plot"))
sys.path.insert(0, os.path.join(SRC, "deploy"))
from live_view import Checks, short_scenario  # noqa: E402
import palm_proc  # noqa: E402

checks = Checks("origin_test")
expect = checks.expect


def in_history(commit):
    """Whether `commit` (12 hex digits, "-dirty" allowed) is HEAD or an ancestor of it (the build may
    be older than the newest commit); None outside a git checkout."""
    if not os.path.exists(os.path.join(SRC, ".git")) or shutil.which("git") is None:
        return None
    c = (commit or "").removesuffix("-dirty")
    if not re.fullmatch(r"[0-9a-f]{12}", c):
        return False
    return subprocess.run(["git", "-C", SRC, "merge-base", "--is-ancestor", c, "HEAD"],
                          capture_output=True).returncode == 0


def main():
    if importlib.util.find_spec("zstandard") is None:
        print("origin_test: skipped: needs python3-zstandard")
        return 77
    import palm_mcap
    with open(os.path.join(SRC, "CMakeLists.txt")) as f:
        version = re.search(r"project\(palm VERSION ([0-9.]+)", f.read()).group(1)
    tmp = tempfile.mkdtemp(prefix="palm_origin_")
    try:
        scenario = short_scenario(SRC, tmp, 1)
        mcap, csv_path, logs = (os.path.join(tmp, n) for n in ("run.mcap", "run.csv", "logs"))
        r = subprocess.run([sys.executable, os.path.join(SRC, "deploy/palm_launch.py"), "--scenario", scenario,
                            "--build", BUILD, "--clock", "lockstep", "--dds", "mixed", "--domain", str(DOMAIN),
                            "--logs", logs, "--record", mcap, "--record", csv_path, "--timeout", "120"],
                           capture_output=True, text=True, timeout=180)
        expect(r.returncode == 0, f"the run ended with {r.returncode}:\n{(r.stdout + r.stderr)[-2000:]}")
        if r.returncode != 0:
            return 1

        rec = palm_mcap.Recording(mcap)
        expect(rec.complete and rec.statistics["metadata"] == len(rec.metadata) and
               rec.statistics["attachments"] == 1, f"complete {rec.complete}, statistics {rec.statistics}")
        palm = rec.metadata.get("palm", {})
        expect(palm.get("palm_version") == version, f"palm_version {palm.get('palm_version')}, want {version}")
        known = in_history(palm.get("palm_commit"))
        expect(known or (known is None and palm.get("palm_commit") == "unknown"),
               f"palm_commit {palm.get('palm_commit')}: not HEAD or an ancestor of it")
        host = socket.gethostname()
        expect(palm.get("recorder_host") == host and palm.get("recorder_vendor") == "fastdds" and
               palm.get("scenario") == "hold_4f" and palm.get("scenario_file") == "hold.yaml",
               f"metadata palm {palm}")
        with open(scenario, "rb") as f:
            want_text = f.read()
        att = rec.attachments
        expect(len(att) == 1 and att[0].name == "hold.yaml" and att[0].media_type == "application/yaml" and
               att[0].data == want_text, f"attachments {[(a.name, a.media_type, len(a.data)) for a in att]}")
        want_vendor = {"world": "fastdds", "planner": "cyclone", "coordinator": "cyclone", "finger_0": "fastdds",
                       "finger_1": "cyclone", "finger_2": "fastdds", "finger_3": "cyclone"}
        for process, vendor in want_vendor.items():
            n = rec.metadata.get("palm.node." + process, {})
            program = "palm_finger" if process.startswith("finger") else "palm_" + process
            expect(n.get("program") == program and n.get("host") == host and n.get("vendor") == vendor and
                   f"--dds {vendor}" in n.get("flags", "") and f"--domain {DOMAIN}" in n.get("flags", ""),
                   f"metadata palm.node.{process}: {n}")
        launch = rec.metadata.get("palm.launch", {})
        expect(launch.get("clock") == "lockstep" and launch.get("dds") == "mixed" and "--record" in launch.get("command", ""),
               f"metadata palm.launch {launch}")
        seen = rec.metadata.get("palm.seen", {})
        expect(seen.get("fingers") == "0,1,2,3" and all(seen.get(f"finger.{i}.host") == host for i in range(4)),
               f"metadata palm.seen {seen}")

        msgs = list(rec.messages())
        bad = [m.topic for m in msgs if m.value is None]
        expect(msgs and not bad, f"{len(bad)} of {len(msgs)} messages do not decode, first {bad[:3]}")
        counts = {}
        for m in msgs:
            counts[m.topic] = counts.get(m.topic, 0) + 1
        with open(os.path.join(logs, "record.out")) as f:
            recorded = [json.loads(l)["palm_record"] for l in f if l.startswith('{"palm_record"')]
        expect(recorded and recorded[-1]["per_topic"] == counts,
               f"per topic: palm_mcap {counts}, palm_record {recorded[-1]['per_topic'] if recorded else None}")
        with open(csv_path) as f:
            rows = {int(row["step"]): (float(row["x"]), float(row["y"]), float(row["theta"])) for row in csv.DictReader(f)}
        states = [m.value for m in msgs if m.topic == "palm/object/state"]
        shared = [s for s in states if s["step"] in rows]
        differ = [s for s in shared if (s["x"], s["y"], s["theta"]) != rows[s["step"]]]
        expect(len(shared) >= 150 and not differ, f"{len(shared)} object states beside the CSV, {len(differ)} differ")

        info = subprocess.run([palm_proc.executable("palm_replay", BUILD), "--in", mcap, "--info"],
                              capture_output=True, text=True, timeout=30)
        got = json.loads(info.stdout)["palm_replay"] if info.returncode == 0 else {}
        expect(got.get("metadata") == rec.metadata and got.get("complete") is True and
               got.get("attachments") == [{"name": "hold.yaml", "media_type": "application/yaml",
                                            "bytes": len(want_text)}],
               f"palm_replay --info: {info.returncode} {info.stderr[-500:]} {str(got)[:500]}")

        plot = subprocess.run([sys.executable, os.path.join(SRC, "nodes/tools/plot/palm_plot.py"), mcap, "--figure",
                               "tracking", "--out", os.path.join(tmp, "fig")], capture_output=True, text=True, timeout=120)
        expect(plot.returncode == 0 and os.path.getsize(os.path.join(tmp, "fig_tracking.png")) > 10000 and
               f"commit {palm.get('palm_commit')}" in plot.stdout and "scenario hold_4f" in plot.stdout,
               f"palm_plot.py: {plot.returncode} {plot.stdout[-500:]} {plot.stderr[-500:]}")

        cut = os.path.join(tmp, "cut.mcap")
        with open(mcap, "rb") as f:
            data = f.read()
        # Cut inside the last chunk (the messages of the chunks before it stay readable): a cut at a
        # fixed share of the file could fall in the summary alone when the run's messages are few.
        chunks = sorted(rec.chunk_indexes, key=lambda c: c[2])
        expect(len(chunks) >= 2, f"the recording has {len(chunks)} chunks, the cut needs 2")
        last_offset, last_length = chunks[-1][2], chunks[-1][3]
        with open(cut, "wb") as f:
            f.write(data[:last_offset + last_length // 2])
        part = palm_mcap.Recording(cut)
        part_msgs = list(part.messages())
        expect(not part.complete and part.metadata.get("palm") == palm and len(part.attachments) == 1 and
               0 < len(part_msgs) < len(msgs) and all(m.value is not None for m in part_msgs),
               f"cut short: complete {part.complete}, {len(part_msgs)} messages, metadata {list(part.metadata)}")
        print(f"origin_test: {len(rec.metadata)} metadata records, commit {palm.get('palm_commit')}, {len(msgs)} "
              f"messages decoded; cut short: {len(part_msgs)} messages", flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return int(checks.failed())


if __name__ == "__main__":
    sys.exit(main())
