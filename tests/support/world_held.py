#!/usr/bin/python3
"""Reads palm_world's summary (its stdout: JSON lines) and says whether the run held the object
through all its steps: exit status 0 when the last timing line reports STEPS steps and the last
measures line has "dropped": false, 1 otherwise (with what was read), 2 for an unreadable file.

    world_held.py WORLD_STDOUT STEPS [LABEL]
"""

import json
import sys


def main(argv):
    if len(argv) < 2:
        print("usage: world_held.py WORLD_STDOUT STEPS [LABEL]", file=sys.stderr)
        return 2
    label = argv[2] if len(argv) > 2 else argv[0]
    try:
        lines = open(argv[0]).read().splitlines()
    except OSError as e:
        print(f"world_held: {e}", file=sys.stderr)
        return 2
    measures, timing = [], []
    for line in lines:
        if not line.startswith("{"):
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if "palm_world_timing" in record:
            timing.append(record["palm_world_timing"])
        elif "dropped" in record:
            measures.append(record)
    steps = timing[-1].get("steps") if timing else None
    dropped = measures[-1].get("dropped") if measures else None
    if steps != int(argv[1]) or dropped is not False:
        print(f"world_held: {label}: steps {steps} (expected {argv[1]}), dropped {dropped}", file=sys.stderr)
        return 1
    print(f"{label}: {steps} steps, held")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
