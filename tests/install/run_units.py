#!/usr/bin/python3
"""Runs palm's installed systemd units as systemd would start them, without systemd: for each unit
given, its [Service] EnvironmentFile= files (a leading '-': optional) are read and its ExecStart=
expanded by systemd's rules (specifiers %i and %%; "$VAR" alone as a word: the value split at
whitespace; "${VAR}" within a word: the exact value; "$$": "$"), then started with that
environment. Waits for the first unit (the world) to end, within a bound, stops every other by
PID (SIGTERM, then SIGKILL), and prints the first unit's stdout. Exit status: the first unit's.

    run_units.py UNIT_DIR ENV_OVERRIDE_FILE BOUND_S palm-world.service palm-finger@0.service ...

ENV_OVERRIDE_FILE: KEY=VALUE lines applied after each unit's environment files (a test's domain,
network and scenario). User=, scheduling and limits are not applied (they need systemd and root).
"""

import os
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time


def read_env(path):
    env = {}
    for line in open(path):
        line = line.strip()
        if not line or line.startswith("#") or "=" not in line:
            continue
        key, value = line.split("=", 1)
        if len(value) >= 2 and value[0] == value[-1] and value[0] in "'\"":
            value = value[1:-1]
        env[key.strip()] = value
    return env


def unit_file(unit_dir, unit):
    """The file of `unit` (a template's for name@instance.service) and the instance."""
    m = re.fullmatch(r"(.+)@(.*)\.service", unit)
    if m:
        return os.path.join(unit_dir, f"{m.group(1)}@.service"), m.group(2)
    return os.path.join(unit_dir, unit), ""


def service_lines(path, instance):
    lines, section = [], None
    for raw in open(path):
        raw = raw.strip()
        if raw.startswith("["):
            section = raw
        elif section == "[Service]" and raw and not raw.startswith("#") and "=" in raw:
            key, value = raw.split("=", 1)
            value = re.sub(r"%(.)", lambda s: {"i": instance, "%": "%"}[s.group(1)], value)
            lines.append((key, value))
    return lines


def expand(words, env):
    out = []
    for w in words:
        m = re.fullmatch(r"\$([A-Za-z_][A-Za-z0-9_]*)", w)
        if m:
            out += env.get(m.group(1), "").split()
            continue
        w = w.replace("$$", "\0")
        w = re.sub(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}", lambda v: env.get(v.group(1), ""), w)
        out.append(w.replace("\0", "$"))
    return out


def command(unit_dir, unit, override):
    path, instance = unit_file(unit_dir, unit)
    env = dict(os.environ)
    argv = None
    for key, value in service_lines(path, instance):
        if key == "EnvironmentFile":
            optional = value.startswith("-")
            value = value.lstrip("-")
            if os.path.exists(value):
                env.update(read_env(value))
            elif not optional:
                sys.exit(f"run_units: {unit}: EnvironmentFile {value} is missing")
        elif key == "ExecStart":
            argv = value
    if argv is None:
        sys.exit(f"run_units: {unit}: no ExecStart")
    env.update(override)
    return expand(shlex.split(argv), env), env


def main(argv):
    unit_dir, override_file, bound = argv[0], argv[1], float(argv[2])
    override = read_env(override_file)
    children = []
    logs = tempfile.mkdtemp(prefix="palm_units_")
    try:
        # The first unit (the world) last, as a host's others are up before it steps.
        for unit in argv[4:] + argv[3:4]:
            args, env = command(unit_dir, unit, override)
            out = open(os.path.join(logs, unit + ".out"), "w")
            err = open(os.path.join(logs, unit + ".log"), "w")
            children.append((unit, subprocess.Popen(args, env=env, stdout=out, stderr=err)))
        first = children[-1][1]
        end = time.monotonic() + bound
        while first.poll() is None and time.monotonic() < end:
            time.sleep(0.05)
        status = first.returncode if first.returncode is not None else 124
    finally:
        for unit, c in children:
            if c.poll() is None:
                c.send_signal(signal.SIGTERM)
        for unit, c in children:
            try:
                c.wait(timeout=10)
            except subprocess.TimeoutExpired:
                c.kill()
                c.wait()
    if status != 0:
        for unit, _ in children:
            sys.stderr.write(f"--- {unit}\n" + open(os.path.join(logs, unit + ".log")).read()[-1500:])
    sys.stdout.write(open(os.path.join(logs, argv[3] + ".out")).read())
    for unit, _ in children:
        if unit.startswith("palm-record"):
            sys.stdout.write(open(os.path.join(logs, unit + ".out")).read())
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
