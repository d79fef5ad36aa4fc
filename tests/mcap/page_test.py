#!/usr/bin/python3
"""palm's page, served by palm_foxglove at GET / of its WebSocket port, in headless Chromium
(Debian's chromium driven by playwright-core, tests/mcap/page_client.mjs).

Once the browser runs, a realtime run (hold_4f, 60 s; finger 1 leaves at 16 s, finger 3 joins at
24 s: the page has time to connect on a loaded host) with `palm_launch.py --foxglove 0`:
- plain HTTP on the port: GET / is 200 text/html (the page), GET of another path 404, POST 405;
- the page connects (foxglove.websocket.v1 on the same port), draws fingers 0, 1 and 2 with their
  endpoints and modes, drops finger 1 from its drawing when it leaves and marks it gone in its
  panel and alarms, and adds finger 3 when it joins; the scene and finger-state channels have rates
  in its panel; no decoding errors;
- the alarms from the nodes' diagnostics: every finger drawn shows its latency (the worst p99 of
  its streams at their readers: between 0 and 1 s on one host); after the screenshot below,
  finger 2 frozen for half a second (SIGSTOP, SIGCONT, by its PID) shows deadline misses in its
  row and a deadline alarm;
- a screenshot of the canvas has, at each finger's endpoint projected by the page, the colour of
  the finger's mode, and the canvas' background in its corner.

  page_test.py BUILD_DIR SOURCE_DIR
Exit 77 (skipped) when chromium, Node.js or the npm packages (npm ci in tests/mcap) are missing.
"""
import http.client
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

from live_view import Checks, palm_proc, short_scenario, wait_port

BUILD, SRC = sys.argv[1], sys.argv[2]
DOMAIN = 20 + (os.getpid() + 53) % 80  # a domain of its own, 20..99
CLIENT = os.path.join(SRC, "tests/mcap/page_client.mjs")
LAUNCH = os.path.join(SRC, "deploy/palm_launch.py")
BACKGROUND = (0x1d, 0x20, 0x26)
checks = Checks("page_test")
expect = checks.expect


def plain(port, method, path):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        c.request(method, path)
        r = c.getresponse()
        return r.status, r.getheader("Content-Type", ""), r.read().decode(errors="replace")
    finally:
        c.close()


def check_plain(port):
    status, ctype, body = plain(port, "GET", "/")
    expect(status == 200 and ctype.startswith("text/html") and "foxglove.websocket.v1" in body and
           "<canvas" in body, f"GET /: {status} {ctype} {body[:200]!r}")
    status, _, _ = plain(port, "GET", "/no-such-file")
    expect(status == 404, f"GET /no-such-file: {status}")
    status, _, _ = plain(port, "POST", "/")
    expect(status == 405, f"POST /: {status}")


def check_page(r):
    expect(r.get("plain", {}).get("status") == 200 and r["plain"].get("has_canvas"), f"the page loaded: {r.get('plain')}")
    expect(r.get("connected") is True, "the page never connected")
    expect({"0", "1", "2"} <= set(r.get("seen", [])), f"fingers drawn at first: {r.get('seen')}")
    expect("1" not in r.get("after_leave", ["1"]), f"after finger 1 left: {r.get('after_leave')}")
    expect({"0", "2", "3"} <= set(r.get("after_join", [])) and "1" not in r.get("after_join", []),
           f"after finger 3 joined: {r.get('after_join')}")
    expect("1" not in r.get("rows", ["1"]) and "3" in r.get("rows", []), f"the panel's fingers: {r.get('rows')}")
    expect(r.get("gone_row", {}).get("gone") == "1" and "gone" in r.get("gone_row", {}).get("text", "") and
           r.get("gone_alarm") is True, f"finger 1's row and alarm after it left: {r.get('gone_row')}")
    frozen = r.get("frozen", {})
    expect(frozen.get("misses", 0) > 0 and "deadline" in frozen.get("alarm", ""),
           f"finger 2 frozen: its misses and alarm: {frozen}")
    latency = r.get("latency", {})
    for f in r.get("fingers", []):
        ms = latency.get(f["id"])
        expect(ms is not None and 0.0 <= ms < 1000.0, f"finger {f['id']}'s latency on the page: {ms} ({latency})")
    rates = r.get("rates", {})
    expect(rates.get("palm/scene", 0) > 5 and rates.get("palm/finger/state", 0) > 50,
           f"the panel's rates: {rates}")
    expect(not r.get("errors"), f"the page's errors: {r.get('errors')}")
    fingers = r.get("fingers", [])
    expect(len(fingers) >= 3, f"fingers in the screenshot: {fingers}")
    for f in fingers:
        near = all(abs(a - b) <= 12 for a, b in zip(f["got"], f["expected"]))
        expect(f["mode"] is not None and near,
               f"finger {f['id']} (mode {f['mode']}) at pixel {f['pixel']}: {f['got']}, expected {f['expected']}")
    expect(all(abs(a - b) <= 3 for a, b in zip(r.get("corner", []), BACKGROUND)) and r.get("corner"),
           f"the canvas' corner {r.get('corner')}, expected the background {BACKGROUND}")


def main():
    chromium = shutil.which("chromium")
    if chromium is None:
        print("page_test: skipped: needs Debian's chromium (apt-get install chromium; deploy/install-deps.sh)")
        return 77
    if shutil.which("node") is None or not os.path.isdir(os.path.join(SRC, "tests/mcap/node_modules/playwright-core")):
        print("page_test: skipped: needs Node.js and playwright-core (npm ci --prefix tests/mcap)")
        return 77
    tmp = tempfile.mkdtemp(prefix="palm_page_")
    runner = client = None
    try:
        scenario = short_scenario(SRC, tmp, 60, "\nfingers:\n  - {id: 1, leave_time: 16.0}\n"
                                               "  - {id: 3, join_time: 24.0}\n")
        logs = os.path.join(tmp, "logs")
        shot = os.path.join(tmp, "page.png")
        url_file = os.path.join(tmp, "url")
        client = subprocess.Popen(["node", CLIENT, chromium, url_file, "1", "3", "2", shot], stdin=subprocess.DEVNULL,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        first = client.stdout.readline()  # "ready" once the browser runs (bounded by its own launch timeout)
        expect(first.strip() == "ready", f"the browser did not start: {first!r} {client.stderr.read()[-2000:] if client.poll() is not None else ''}")
        if first.strip() != "ready":
            return 1
        runner = subprocess.Popen([sys.executable, LAUNCH, "--build", BUILD, "--logs", logs, "--foxglove", "0",
                                   "--timeout", "120", "--scenario", scenario, "--clock", "realtime",
                                   "--domain", str(DOMAIN)],
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        port = wait_port(os.path.join(logs, "foxglove.log"), runner, 60)
        expect(port is not None, "palm_foxglove did not say where it serves")
        if port is None:
            return 1
        check_plain(port)
        with open(url_file + ".tmp", "w") as f:
            f.write(f"http://127.0.0.1:{port}/\n")
        os.rename(url_file + ".tmp", url_file)
        # Once the page has taken its screenshot, finger 2 frozen for half a second: ten deadlines.
        end = time.monotonic() + 90
        while not os.path.exists(url_file + ".joined") and client.poll() is None and time.monotonic() < end:
            time.sleep(0.05)
        pid = palm_proc.finger_pid(DOMAIN, 2) if os.path.exists(url_file + ".joined") else None
        expect(pid is not None or client.poll() is not None, "finger 2's process, to freeze")
        if pid is not None:
            os.kill(pid, signal.SIGSTOP)
            try:
                time.sleep(0.5)  # the stimulus: the length of the freeze
            finally:
                os.kill(pid, signal.SIGCONT)
        rest, stderr = client.communicate(timeout=150)
        r = subprocess.CompletedProcess(client.args, client.returncode, first + rest, stderr)
        client = None
        last = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""
        result = json.loads(last) if last.startswith("{") else {}
        if r.returncode != 0:
            with open(os.path.join(logs, "foxglove.log"), errors="replace") as f:
                expect(False, f"the browser client ended with {r.returncode}: {r.stderr[-2000:]} {r.stdout[-2000:]}\n"
                              f"foxglove.log: {f.read()[-2000:]}")
        if result:
            check_page(result)
            print("page_test: " + json.dumps({k: result.get(k) for k in
                                              ("seen", "after_leave", "gone_row", "after_join", "frozen", "latency",
                                               "misses", "alarms", "rows", "gone_rows", "rates", "fingers",
                                               "corner")}),
                  flush=True)
        keep = os.environ.get("PALM_PAGE_SCREENSHOT")
        if keep and os.path.exists(shot):
            shutil.copy(shot, keep)
        log, _ = runner.communicate(timeout=120)
        expect(runner.returncode == 0, f"the launcher ended with {runner.returncode}:\n{log[-3000:]}")
        runner = None
    finally:
        for p in (client, runner):
            if p is not None:
                p.terminate()
                p.communicate(timeout=30)
        shutil.rmtree(tmp, ignore_errors=True)
    return int(checks.failed())


if __name__ == "__main__":
    sys.exit(main())
