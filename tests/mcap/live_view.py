"""What the live-view tests (foxglove_test.py, foxglove_late_test.py, page_test.py) share: failed
expectations collected and printed, and the port palm_foxglove says it serves on
(palm_proc.serving_port)."""
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "deploy"))
import palm_proc  # noqa: E402

wait_port = palm_proc.serving_port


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


def short_scenario(src, tmp, duration, extra=""):
    """deploy/scenarios/hold_4f.yaml with `duration` seconds (and `extra` YAML appended), written
    into `tmp`; returns its path."""
    with open(os.path.join(src, "deploy/scenarios/hold_4f.yaml")) as f:
        text = re.sub(r"(?m)^duration: .*$", f"duration: {duration}", f.read())
    path = os.path.join(tmp, "hold.yaml")
    with open(path, "w") as f:
        f.write(text + extra)
    return path
