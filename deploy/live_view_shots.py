#!/usr/bin/python3
"""The README's pictures of the live views, taken during a run of the demo's scenario.

    python3 deploy/live_view_shots.py [--build build] [--out docs] [--domain N]

Runs deploy/scenarios/demo_rotation.yaml in realtime through palm_launch.py with palm_foxglove
(`--foxglove 0`) and palm_monitor beside it, for 30 s instead of its 7, with its join and leave 12 s
later (finger 3 joins at 14.5 s, finger 1 leaves at 16.5 s: the page is connected by then on a
loaded host too). Debian's chromium, headless and driven by playwright-core (tests/mcap/page_screenshot.mjs; `npm ci --prefix tests/mcap`, as
deploy/install-deps.sh does), opens palm's page; once the page shows finger 1 gone and every
finger's latency, it writes OUT/page.png (the whole page) and OUT/monitor.txt (palm_monitor's
view of that second (the world's step nearest the page's clock), with this host's name written
"host"). Every process it starts is ended by
its PID. Exit 0 when both files are written.
"""
import argparse
import json
import os
import queue
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "deploy"))
import palm_proc  # noqa: E402

DRIVER = os.path.join(ROOT, "tests/mcap/page_screenshot.mjs")
RUN_S = 30


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--build", default=os.path.join(ROOT, "build"), help="the build directory (default build/)")
    p.add_argument("--out", default=os.path.join(ROOT, "docs"), help="where page.png and monitor.txt go (default docs/)")
    p.add_argument("--domain", type=int, default=40 + os.getpid() % 50, help="DDS domain id (default: one of 40..89)")
    a = p.parse_args()
    chromium = shutil.which("chromium")
    if chromium is None or shutil.which("node") is None or \
            not os.path.isdir(os.path.join(ROOT, "tests/mcap/node_modules/playwright-core")):
        sys.exit("live_view_shots: needs Debian's chromium, Node.js and playwright-core "
                 "(bash deploy/install-deps.sh)")
    tmp = tempfile.mkdtemp(prefix="palm_shots_")
    browser = runner = monitor = None
    try:
        with open(os.path.join(ROOT, "deploy/scenarios/demo_rotation.yaml")) as f:
            text = re.sub(r"(?m)^duration: .*$", f"duration: {RUN_S}.0", f.read())
        text = text.replace("join_time: 2.5", "join_time: 14.5").replace("leave_time: 4.5", "leave_time: 16.5")
        scenario = os.path.join(tmp, "demo_rotation.yaml")
        with open(scenario, "w") as f:
            f.write(text)
        url_file, shot, logs = os.path.join(tmp, "url"), os.path.join(tmp, "page.png"), os.path.join(tmp, "logs")
        browser = subprocess.Popen(["node", DRIVER, chromium, url_file, shot, "1"], stdin=subprocess.DEVNULL,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if browser.stdout.readline().strip() != "ready":
            sys.exit("live_view_shots: the browser did not start: " + browser.stderr.read()[-2000:])
        runner = subprocess.Popen([sys.executable, os.path.join(ROOT, "deploy/palm_launch.py"), "--build", a.build,
                                   "--logs", logs, "--foxglove", "0", "--timeout", "90", "--scenario", scenario,
                                   "--clock", "realtime", "--domain", str(a.domain)],
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        monitor = subprocess.Popen([palm_proc.executable("palm_monitor", a.build), "--domain", str(a.domain),
                                    "--duration", "80"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        blocks = queue.Queue()

        def read_blocks():
            block = []
            for line in monitor.stdout:
                if line.startswith("--- palm_monitor") and block:
                    blocks.put("".join(block))
                    block = []
                block.append(line)
        threading.Thread(target=read_blocks, daemon=True).start()
        port = palm_proc.serving_port(os.path.join(logs, "foxglove.log"), runner, 60)
        if port is None:
            sys.exit("live_view_shots: palm_foxglove did not say where it serves")
        with open(url_file + ".tmp", "w") as f:
            f.write(f"http://127.0.0.1:{port}/\n")
        os.rename(url_file + ".tmp", url_file)
        result, err = browser.communicate(timeout=120)
        status, browser = browser.returncode, None
        shot_at = json.loads(result.strip().splitlines()[-1]).get("time_ns") if status == 0 else None
        # The monitor's view of the screenshot's second: the block whose world step is nearest the
        # page's clock (step x the scenario's time step).
        step_s = float(re.search(r"(?m)^time_step: *([0-9.eE+-]+)", text).group(1))
        view, best = None, None
        while shot_at is not None and not blocks.empty():
            block = blocks.get()
            m = re.search(r"world counters at step (\d+)", block)
            if m:
                off = abs(int(m.group(1)) * step_s - shot_at * 1e-9)
                if best is None or off < best:
                    view, best = block, off
        if status != 0 or view is None:
            sys.exit(f"live_view_shots: no picture: {result[-2000:]} {err[-2000:]}")
        os.makedirs(a.out, exist_ok=True)
        shutil.copy(shot, os.path.join(a.out, "page.png"))
        with open(os.path.join(a.out, "monitor.txt"), "w") as f:
            f.write(view.replace(socket.gethostname(), "host"))
        print(f"live_view_shots: wrote {os.path.join(a.out, 'page.png')} and {os.path.join(a.out, 'monitor.txt')}")
    finally:
        for child in (browser, monitor, runner):  # by PID; the launcher stops its nodes
            if child is not None and child.poll() is None:
                child.send_signal(signal.SIGINT)
            if child is not None:
                try:
                    child.communicate(timeout=30)
                except subprocess.TimeoutExpired:
                    child.kill()
                    child.communicate()
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
