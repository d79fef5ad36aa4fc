"""What palm's benchmark scripts share: ending a process by PID, and writing a section of
BENCHMARKS.md between its markers."""

import os
import subprocess


def stop(proc, grace=3.0):
    """Ends `proc` by its PID: SIGTERM, then SIGKILL after `grace` seconds."""
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(grace)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(5)


def write_section(markdown, begin, end, section):
    """Replaces the text from `begin` to `end` (the markers included, `section` carries them) in
    `markdown`, or appends `section` when the markers are not there yet."""
    text = open(markdown).read() if os.path.exists(markdown) else "# palm benchmarks\n"
    if begin in text and end in text:
        text = text[:text.index(begin)] + section + text[text.index(end) + len(end) + 1:]
    else:
        text = text.rstrip("\n") + "\n\n" + section
    with open(markdown, "w") as f:
        f.write(text)
