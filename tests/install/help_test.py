#!/usr/bin/python3
"""`--help` of every installed executable: `cmake --install --component runtime` into a fresh
prefix, then each file of its bin/ run with --help (no DDS traffic: a program that starts a node
on --help fails the bound):
- it exits 0 within 15 s, and prints a usage line naming the program;
- it names at least one flag, and every flag it lists has a description (text after the flag on
  its line, or an indented line below it).
Prints one JSON object: {"programs": {name: {"rc", "flags", "undescribed"}}}.

  help_test.py BUILD_DIR SOURCE_DIR
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

BUILD, SRC = sys.argv[1], sys.argv[2]
FLAG_LINE = re.compile(r"^\s{1,4}(-{1,2}[A-Za-z][\w-]*)(.*)$")


def check(path):
    name = os.path.basename(path)
    try:
        r = subprocess.run([path, "--help"], capture_output=True, text=True, timeout=15,
                           env=dict(os.environ, LC_ALL="C.UTF-8"), stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return {"rc": "timeout", "flags": [], "undescribed": [], "usage": False}
    text = r.stdout + r.stderr
    lines = text.splitlines()
    flags, undescribed = [], []
    for i, line in enumerate(lines):
        m = FLAG_LINE.match(line)
        if not m:
            continue
        flags.append(m.group(1))
        rest = m.group(2)
        # "--flag VALUE   text" (two spaces or more, then text), or the text on the next line,
        # indented deeper than the flag and not a flag itself
        described = re.search(r"\s{2,}\S", rest) is not None
        if not described and i + 1 < len(lines):
            nxt = lines[i + 1]
            indent = len(line) - len(line.lstrip())
            described = len(nxt) - len(nxt.lstrip()) > indent + 2 and not FLAG_LINE.match(nxt)
        if not described:
            undescribed.append(m.group(1))
    usage = re.search(r"usage:?\s+\S*" + re.escape(name), text, re.I) is not None
    return {"rc": r.returncode, "flags": sorted(set(flags)), "undescribed": sorted(set(undescribed)), "usage": usage}


def main():
    tmp = tempfile.mkdtemp(prefix="palm_help_")
    try:
        r = subprocess.run(["cmake", "--install", BUILD, "--prefix", tmp, "--component", "runtime", "--strip"],
                           capture_output=True, text=True, timeout=240)
        if r.returncode != 0:
            print(f"help_test: FAILED: cmake --install: {r.stdout[-1500:]} {r.stderr[-1500:]}")
            return 1
        bindir = os.path.join(tmp, "bin")
        programs = sorted(p for p in os.listdir(bindir) if os.access(os.path.join(bindir, p), os.X_OK))
        out = {p: check(os.path.join(bindir, p)) for p in programs}
        print(json.dumps({"programs": out}))
        bad = {p: v for p, v in out.items()
               if v["rc"] != 0 or not v["usage"] or not v["flags"] or v["undescribed"]}
        if len(programs) < 15:
            print(f"help_test: FAILED: only {len(programs)} installed executables: {programs}")
            return 1
        for p, v in bad.items():
            print(f"help_test: FAILED: {p}: {v}")
        print(f"help_test: {len(programs) - len(bad)} of {len(programs)} installed executables answer --help "
              f"with every flag described")
        return 1 if bad else 0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
