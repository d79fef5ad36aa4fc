#!/usr/bin/python3
"""The README shows the live views (issue: the page, the monitor and Foxglove with its layout):
- its picture of palm's page is a PNG file holding at least the page's 640 x 640 canvas;
- its excerpt of palm_monitor's view (the ```text block of "Watching a run") is, line for line, in
  docs/monitor.txt, which is one palm_monitor block with a finger's latency and a finger gone;
- it names the Foxglove layout, deploy/foxglove/palm_layout.json, and how to open it (Import from
  file); the file is a Foxglove layout: panels by id (configById) placed by `layout`, a 3D panel
  on palm/scene among them.

  check_live_views.py SOURCE_DIR
Exit 0 when all hold; each failure is printed.
"""
import json
import os
import re
import struct
import sys

SRC = sys.argv[1]
failures = []


def expect(ok, what):
    if not ok:
        failures.append(what)
        print(f"check_live_views: FAILED: {what}")


def read(path):
    with open(os.path.join(SRC, path), "rb") as f:
        return f.read()


readme = read("README.md").decode()
section = readme[readme.find("## Watching a run"):]
section = section[:section.find("\n## ", 3)]
expect(section.startswith("## Watching a run"), "README.md has no section \"Watching a run\"")

image = re.search(r"!\[[^\]]*\]\((docs/[^)]+\.png)\)", section)
expect(image is not None, "the section shows no picture docs/*.png")
if image:
    png = read(image.group(1))
    ok = png[:8] == b"\x89PNG\r\n\x1a\n" and png[12:16] == b"IHDR"
    width, height = struct.unpack(">II", png[16:24]) if ok else (0, 0)
    expect(ok and width >= 640 and height >= 640, f"{image.group(1)}: a PNG of {width} x {height}, not the page")

block = re.search(r"```text\n(.*?)```", section, re.S)
expect(block is not None, "the section has no ```text excerpt of palm_monitor")
monitor = read("docs/monitor.txt").decode()
expect(monitor.startswith("--- palm_monitor") and monitor.count("--- palm_monitor") == 1,
       "docs/monitor.txt is not one palm_monitor block")
expect(re.search(r"latency p50 [0-9.]+ p99 [0-9.]+", monitor) is not None and "GONE" in monitor,
       "docs/monitor.txt shows no finger's latency or no finger gone")
if block:
    lines = [l for l in block.group(1).splitlines() if l.strip()]
    missing = [l for l in lines if l not in monitor.splitlines()]
    expect(lines and not missing, f"the README's excerpt lines not in docs/monitor.txt: {missing}")
    expect(any("latency" in l for l in lines) and any("GONE" in l for l in lines),
           "the README's excerpt shows no latency or no finger gone")

layout_path = "deploy/foxglove/palm_layout.json"
expect(layout_path in section and "Import from file" in section,
       f"the section does not say how to open {layout_path} in Foxglove")
layout = json.loads(read(layout_path))
panels = layout.get("configById", {})
expect(isinstance(layout.get("layout"), (dict, str)) and panels, f"{layout_path}: no panels placed by `layout`")
scene = [c for k, c in panels.items() if k.startswith("3D!")]
expect(any("palm/scene" in json.dumps(c) for c in scene), f"{layout_path}: no 3D panel on palm/scene")

print(f"check_live_views: {'FAILED' if failures else 'ok'}")
sys.exit(1 if failures else 0)
