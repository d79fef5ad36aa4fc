#!/usr/bin/python3
"""palm's page, served by palm_foxglove at GET / of its WebSocket port, in headless Chromium
(Debian's chromium driven by playwright-core, tests/mcap/page_client.mjs).

Once the browser runs, a realtime run of hold_4f (`palm_launch.py --foxglove 0`, a deployment of two
hosts on this machine: the hand's nodes with fingers 0, 1 and 2, and a host of finger 3 alone), each
event started when the page has shown the one before, so that a loaded host only makes it slower:
the page draws fingers 0, 1 and 2, then finger 3's host is started (the join); the page draws it,
takes its screenshot, then finger 2 is frozen; the page shows the freeze, then finger 1 is stopped
(SIGTERM by its PID, as a leave_time does); three fingers hold the object all along. Then both
launchers get SIGINT (a clean stop, exit 0). Checked:
- plain HTTP on the port: GET / is 200 text/html (the page), GET of another path 404, POST 405;
- the page connects (foxglove.websocket.v1 on the same port), draws fingers 0, 1 and 2 with their
  endpoints and modes, adds finger 3 when it joins, drops finger 1 from its drawing when it leaves
  and marks it gone in its panel and alarms; the scene and finger-state channels have rates in its
  panel; no decoding errors;
- the alarms from the nodes' diagnostics: every finger drawn shows its latency (the worst p99 of
  its streams at their readers: between 0 and 1 s on one host); after the screenshot below,
  finger 2 frozen ten times for 0.2 s (SIGSTOP, SIGCONT, by its PID) shows deadline misses in its
  row, grown more than any other finger's, and a deadline alarm;
- a screenshot of the canvas (four fingers) has, at each finger's endpoint projected by the page,
  the colour of the finger's mode, inside the canvas, and the canvas' background in its corner.

  page_test.py BUILD_DIR SOURCE_DIR
PALM_PAGE_SCREENSHOT=FILE keeps the screenshot; PALM_PAGE_KEEP=1 keeps the run's folder (its logs).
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
CANVAS = 640  # the canvas' width and height (px)
RUN_S = 240  # the scenario's length: longer than the test, which ends the run
MARGIN = 20  # finger 2's misses grown by the freezes, beyond any other finger's (page_client.mjs's)
FREEZES, FREEZE_S, FREEZE_GAP_S = 10, 0.2, 0.3  # finger 2's freezes (SIGSTOP to SIGCONT), and between
EVENT_S = 120  # the bound of each of the page client's stages that the test waits for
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
    expect(r.get("shot_size") == r.get("canvas_size") == [CANVAS, CANVAS],
           f"the screenshot's size {r.get('shot_size')}, the canvas' {r.get('canvas_size')}: one pixel each")
    expect(r.get("plain", {}).get("status") == 200 and r["plain"].get("has_canvas"), f"the page loaded: {r.get('plain')}")
    expect(r.get("connected") is True, "the page never connected")
    expect({"0", "1", "2"} <= set(r.get("seen", [])) and "3" not in r.get("seen", ["3"]),
           f"fingers drawn at first (before finger 3 joined): {r.get('seen')}")
    expect({"0", "1", "2", "3"} <= set(r.get("after_join", [])), f"after finger 3 joined: {r.get('after_join')}")
    expect({"0", "2", "3"} <= set(r.get("after_leave", [])) and "1" not in r.get("after_leave", ["1"]),
           f"after finger 1 left: {r.get('after_leave')}")
    expect("1" not in r.get("rows", ["1"]) and "3" in r.get("rows", []), f"the panel's fingers: {r.get('rows')}")
    expect(r.get("gone_row", {}).get("gone") == "1" and "gone" in r.get("gone_row", {}).get("text", "") and
           r.get("gone_alarm") is True and "1" in r.get("gone_rows", []),
           f"finger 1's row and alarm after it left: {r.get('gone_row')}")
    frozen = r.get("frozen", {})
    grown = frozen.get("grown", {})
    others = [n for k, n in grown.items() if k != "2"]
    expect(frozen.get("misses", 0) > 0 and "deadline" in frozen.get("alarm", "") and
           grown.get("2", 0) >= max(others + [0]) + MARGIN,
           f"finger 2 frozen: its misses (grown more than the others'), and its alarm: {frozen}")
    latency = r.get("latency", {})
    for f in r.get("fingers", []):
        ms = latency.get(f["id"])
        expect(ms is not None and 0.0 <= ms < 1000.0, f"finger {f['id']}'s latency on the page: {ms} ({latency})")
    rates = r.get("rates", {})
    expect(rates.get("palm/scene", 0) > 5 and rates.get("palm/finger/state", 0) > 50,
           f"the panel's rates: {rates}")
    expect(not r.get("errors"), f"the page's errors: {r.get('errors')}")
    fingers = r.get("fingers", [])
    expect(len(fingers) >= 4, f"fingers in the screenshot: {fingers}")
    expect(len({tuple(f["pixel"]) for f in fingers}) == len(fingers), f"the fingers' pixels, one each: {fingers}")
    for f in fingers:
        near = all(abs(a - b) <= 12 for a, b in zip(f["got"], f["expected"]))
        inside = 0 <= f["pixel"][0] < CANVAS and 0 <= f["pixel"][1] < CANVAS
        expect(f["mode"] is not None and near and inside,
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
    client = None
    launchers = {}  # name -> (Popen, its output file)
    try:
        # Finger 3's join is the test's own: a deployment's second host, started once the page has
        # drawn the first three fingers. The run is longer than the test needs: the test ends it.
        scenario = short_scenario(SRC, tmp, RUN_S, "\nfingers:\n  - {id: 3, join_time: 0.1}\n")
        deployment = os.path.join(tmp, "deployment.yaml")
        with open(deployment, "w") as f:
            f.write("hosts:\n  hand: [world, planner, coordinator, finger:0, finger:1, finger:2]\n"
                    "  joiner: [finger:3]\n")
        shot = os.path.join(tmp, "page.png")
        url_file = os.path.join(tmp, "url")
        client = subprocess.Popen(["node", CLIENT, chromium, url_file, "1", "3", "2", shot], stdin=subprocess.DEVNULL,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        first = client.stdout.readline()  # "ready" once the browser runs (bounded by its own launch timeout)
        expect(first.strip() == "ready", f"the browser did not start: {first!r} {client.stderr.read()[-2000:] if client.poll() is not None else ''}")
        if first.strip() != "ready":
            return 1

        def launch(host, extra=()):
            out = open(os.path.join(tmp, host + ".out"), "w")
            launchers[host] = (subprocess.Popen(
                [sys.executable, LAUNCH, "--build", BUILD, "--logs", os.path.join(tmp, host), "--timeout",
                 str(RUN_S + 60), "--scenario", scenario, "--clock", "realtime", "--domain", str(DOMAIN),
                 "--deployment", deployment, "--host", host, *extra],
                stdout=out, stderr=subprocess.STDOUT, text=True), out)

        def client_wrote(event):
            """Whether the page client wrote URL_FILE.event within EVENT_S (False once it ended)."""
            end = time.monotonic() + EVENT_S
            while not os.path.exists(url_file + "." + event) and client.poll() is None and time.monotonic() < end:
                time.sleep(0.05)
            return os.path.exists(url_file + "." + event)

        launch("hand", ["--foxglove", "0"])
        port = wait_port(os.path.join(tmp, "hand", "foxglove.log"), launchers["hand"][0], 60)
        expect(port is not None, "palm_foxglove did not say where it serves")
        if port is None:
            return 1
        check_plain(port)
        with open(url_file + ".tmp", "w") as f:
            f.write(f"http://127.0.0.1:{port}/\n")
        os.rename(url_file + ".tmp", url_file)
        # The page draws fingers 0, 1 and 2: finger 3 joins.
        if client_wrote("seen"):
            launch("joiner")
        # The page has taken its screenshot: finger 2 frozen FREEZES times for FREEZE_S, some four
        # deadlines of 50 ms each time at each reader of its streams. Each freeze is shorter than
        # its descriptor's liveliness lease (0.5 s), so that it is late, not gone (a longer freeze
        # makes the world drop it and admit it again); there are many so that its misses outgrow
        # the ones a loaded host gives every finger.
        if client_wrote("shot"):
            pid = palm_proc.finger_pid(DOMAIN, 2)
            expect(pid is not None, f"finger 2's process, to freeze (the run's: {palm_proc.domain_pids(DOMAIN)})")
            for _ in range(FREEZES if pid is not None else 0):
                os.kill(pid, signal.SIGSTOP)
                try:
                    time.sleep(FREEZE_S)  # the stimulus: the length of the freeze
                finally:
                    os.kill(pid, signal.SIGCONT)
                time.sleep(FREEZE_GAP_S)  # running: its writers assert their liveliness
        # The page has seen the freeze: finger 1 leaves (SIGTERM, as the launcher's leave_time).
        if client_wrote("frozen"):
            pid = palm_proc.finger_pid(DOMAIN, 1)
            expect(pid is not None, f"finger 1's process, to stop (the run's: {palm_proc.domain_pids(DOMAIN)})")
            if pid is not None:
                os.kill(pid, signal.SIGTERM)
        rest, stderr = client.communicate(timeout=EVENT_S + 30)
        r = subprocess.CompletedProcess(client.args, client.returncode, first + rest, stderr)
        client = None
        last = r.stdout.strip().splitlines()[-1] if r.stdout.strip() else ""
        result = json.loads(last) if last.startswith("{") else {}
        if r.returncode != 0:
            with open(os.path.join(tmp, "hand", "foxglove.log"), errors="replace") as f:
                expect(False, f"the browser client ended with {r.returncode}: {r.stderr[-2000:]} {r.stdout[-2000:]}\n"
                              f"foxglove.log: {f.read()[-2000:]}")
        if result:
            check_page(result)
            print("page_test: " + json.dumps({k: result.get(k) for k in
                                              ("seen", "after_join", "frozen", "after_leave", "gone_row", "latency",
                                               "misses", "alarms", "rows", "gone_rows", "rates", "fingers", "corner",
                                               "shot_size", "canvas_size", "view", "object_centre", "times")}),
                  flush=True)
        keep = os.environ.get("PALM_PAGE_SCREENSHOT")
        if keep and os.path.exists(shot):
            shutil.copy(shot, keep)
        # The run ended as at a terminal's Ctrl-C: each launcher stops its nodes and exits 0.
        for host in ("joiner", "hand"):
            if host in launchers:
                p, out = launchers.pop(host)
                p.send_signal(signal.SIGINT)
                p.wait(timeout=60)
                out.close()
                with open(out.name, errors="replace") as f:
                    log = f.read()
                expect(p.returncode == 0, f"the {host} launcher ended with {p.returncode}:\n{log[-3000:]}")
    finally:
        if client is not None:
            client.terminate()
            client.communicate(timeout=30)
        for p, out in launchers.values():
            p.terminate()
            p.wait(timeout=60)
            out.close()
        if not os.environ.get("PALM_PAGE_KEEP"):
            shutil.rmtree(tmp, ignore_errors=True)
    return int(checks.failed())


if __name__ == "__main__":
    sys.exit(main())
