#!/usr/bin/python3
"""`--help` of every executable.

  help_test.py BUILD_DIR SOURCE_DIR           the installed ones
  help_test.py BUILD_DIR SOURCE_DIR --built   every one of BUILD_DIR/bin

Installed: `cmake --install --component runtime` into a fresh prefix, then each file of its bin/
(the programs and the scripts) run with --help (no DDS traffic: a program that starts a node on
--help fails the bound):
- it exits 0 within 15 s, and prints a usage line naming the program;
- it names at least one flag, and every flag it lists has a description (text after the flag on
  its line, or an indented line below it).
Built (--built): every executable of BUILD_DIR/bin, the tests, benchmarks, fuzzers and test
helpers too, exits 0 within 15 s on --help: a unit-test binary (NAME_test, NAME_tests) with
GoogleTest's help (it lists --gtest_list_tests), a benchmark (NAME_bench) with Google Benchmark's
(--benchmark_list_tests) or palm's, every other one with palm's usage as above.
Prints one JSON object: {"programs": {name: {"rc", "kind", "flags", "undescribed", "usage"}}}.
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
    kind = "gtest" if "--gtest_list_tests" in text else "benchmark" if "--benchmark_list_tests" in text else "palm"
    return {"rc": r.returncode, "kind": kind, "flags": sorted(set(flags)), "undescribed": sorted(set(undescribed)),
            "usage": usage}


def palm_usage_bad(v):
    return v["rc"] != 0 or not v["usage"] or not v["flags"] or v["undescribed"]


def built_bad(name, v):
    """Why `name`'s --help fails the --built check (None: it passes)."""
    if v["rc"] != 0:
        return f"exit {v['rc']}"
    if v["kind"] == "gtest":
        return None if re.search(r"_tests?$", name) else "GoogleTest's help from a program not named *_test(s)"
    if v["kind"] == "benchmark":
        return None if name.endswith("_bench") else "Google Benchmark's help from a program not named *_bench"
    return "no usage line naming it, no flag, or a flag undescribed" if palm_usage_bad(v) else None


def built():
    bindir = os.path.join(BUILD, "bin")
    programs = sorted(p for p in os.listdir(bindir)
                      if os.path.isfile(os.path.join(bindir, p)) and os.access(os.path.join(bindir, p), os.X_OK))
    out = {p: check(os.path.join(bindir, p)) for p in programs}
    print(json.dumps({"programs": out}))
    bad = {p: why for p, v in out.items() if (why := built_bad(p, v)) is not None}
    if len(programs) < 30:
        print(f"help_test: FAILED: only {len(programs)} executables in {bindir}: {programs}")
        return 1
    for p, why in bad.items():
        print(f"help_test: FAILED: {p}: {why}: {out[p]}")
    kinds = {k: sum(1 for v in out.values() if v["kind"] == k) for k in ("palm", "gtest", "benchmark")}
    print(f"help_test: {len(programs) - len(bad)} of {len(programs)} executables of {bindir} answer --help "
          f"(palm's usage {kinds['palm']}, GoogleTest's {kinds['gtest']}, Google Benchmark's {kinds['benchmark']})")
    return 1 if bad else 0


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
        bad = {p: v for p, v in out.items() if palm_usage_bad(v)}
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
    sys.exit(built() if sys.argv[3:] == ["--built"] else main())
