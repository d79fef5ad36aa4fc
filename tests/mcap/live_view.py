"""What the live-view tests (foxglove_test.py, foxglove_late_test.py, page_test.py) share: failed
expectations collected and printed, and the port palm_foxglove says it serves on."""
import os
import re
import time


class Checks:
    """expect(ok, what) prints and keeps each failed expectation; failed() says whether any did."""

    def __init__(self, name):
        self.name, self.failures = name, []

    def expect(self, ok, what):
        if not ok:
            self.failures.append(what)
            print(f"{self.name}: FAILED: {what}", flush=True)

    def failed(self):
        return bool(self.failures)


def wait_port(log, runner, bound_s):
    """The port in palm_foxglove's "serving ws://127.0.0.1:PORT" line of `log`, waited for up to
    `bound_s` while `runner` (a Popen) runs; None when it never came."""
    end = time.monotonic() + bound_s
    while time.monotonic() < end and runner.poll() is None:
        if os.path.exists(log):
            with open(log, errors="replace") as f:
                m = re.search(r"serving ws://127\.0\.0\.1:(\d+)", f.read())
            if m:
                return int(m.group(1))
        time.sleep(0.05)
    return None


def short_scenario(src, tmp, duration, extra=""):
    """deploy/scenarios/hold_4f.yaml with `duration` seconds (and `extra` YAML appended), written
    into `tmp`; returns its path."""
    with open(os.path.join(src, "deploy/scenarios/hold_4f.yaml")) as f:
        text = re.sub(r"(?m)^duration: .*$", f"duration: {duration}", f.read())
    path = os.path.join(tmp, "hold.yaml")
    with open(path, "w") as f:
        f.write(text + extra)
    return path
