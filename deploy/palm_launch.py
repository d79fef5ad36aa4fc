#!/usr/bin/python3
"""palm_launch: starts a scenario's node set and stops it cleanly.

On one machine (default) it starts palm_world, palm_planner, palm_coordinator and one palm_finger
per finger of the scenario; fingers with a join_time start that many seconds after the world, and
fingers with a leave_time are stopped (SIGTERM) then. It waits for the world to finish the
scenario (or for SIGINT / SIGTERM), stops every node it started by PID, and with --plot draws the
recording's figures. The stop: the world first (SIGTERM, then up to 5 s to print the summary of
the run it saw), then every other node at once (SIGTERM, 3 s for all of them, then SIGKILL).
Every node runs in a process group of its own, so a Ctrl-C at the terminal reaches the launcher
only, which stops the nodes in that order.

With --deployment FILE --host NAME it starts only the nodes the deployment file places on that
host (the same command on every host, each with its own --host). A deployment file:

    hosts:
      rig-a: [world, planner, coordinator, finger:0, finger:1]
      rig-b: [finger:2, finger:3]

The join and leave events of the fingers a host runs are timed from that host's launch. A host
without the world runs until its nodes have ended (once those with a join_time have joined),
SIGTERM or SIGINT (which stop every node it started, by PID), or --timeout.

Finger hosts: an entry `fingers:2,3` of a deployment file's host (or --finger-host 2,3 without a
deployment file, repeatable) runs fingers 2 and 3 in one palm_finger process, each still its own
DDS participant. The launcher writes the host's finger list (LOGS/fingers_2_3.yaml) and starts
palm_finger --fingers FILE; a finger of the host that joins or leaves (join_time, leave_time) is
added to or removed from the file, then the host is sent SIGHUP, and its other fingers run on.

With --hil every finger runs on an emulated ModBot board over a serial line: for each finger the
launcher starts palm_modbot_world_emulator --id N (the board, its motors being the world's
simulated finger N) with its pty linked at LOGS/modbot<N>.pty, waits for the pty's path, then
starts palm_finger --id N --plant modbot --port that link. A finger's join starts both, its leave
stops the finger, then its board once the finger has ended. --hil-fault N=ARGS gives board N fault
flags (e.g. --hil-fault "2=--unplug-after 3 --replug-after 5").

With --network unicast the nodes discover each other without multicast, by unicast to a peer list:
--peers ADDR,ADDR, or, with --deployment, every host's address from the file's `addresses`
(palm_peers); alone on one host, 127.0.0.1.

Installed (palm_launch in <prefix>/bin), it starts the executables beside it; in the source tree,
those of --build.

With --planner-replicas N and --coordinator-replicas N (hot standby) it starts N planners and N
coordinators, named planner:K and coordinator:K for K = N..1 (the strongest first), each with
--replica K: every replica computes, the readers take the samples of the live replica of the highest
K (DDS exclusive ownership), and a replica that starts or was stalled writes only once warm. In a
deployment file a host lists the replicas it runs (e.g. [planner:2, coordinator:2] on one host,
[planner:1, coordinator:1] on another).

Every node prints its log lines with its name; they are kept in --logs DIR (NODE.log), and the
world's summary (its stdout) in world.out there; the launcher prints that summary at the end.
"""

import argparse
import os
import shlex
import signal
import socket
import subprocess
import sys
import tempfile
import time

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
# Installed (<prefix>/bin/palm_launch): the node executables are beside it and palm_proc in
# <prefix>/share/palm/python; in the source tree: deploy/, the executables in the build tree.
INSTALLED = os.access(os.path.join(HERE, "palm_world"), os.X_OK)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "share", "palm", "python") if INSTALLED else HERE)

import palm_proc  # noqa: E402
import palm_peers  # noqa: E402

ROOT = os.path.dirname(HERE)
WORLD_GRACE_S = 5.0  # the world's time from SIGTERM to its summary printed and its exit
NODE_GRACE_S = 3.0   # every other node's (together) from SIGTERM to exit, then SIGKILL
LEAVE_GRACE_S = 3.0  # a leaving finger's from SIGTERM to exit, then SIGKILL
# With --hil in realtime the nodes start at SCHED_FIFO NODE_RT_PRIORITY (kNodeRealtimePriority,
# nodes/runtime/include/palm/runtime/realtime.h), their own. The 13 SCHED_FIFO processes of a HIL run
# keep both CPUs busy, and a finger (and its board) joining on the normal scheduler got the
# kernel's 5 % for normal tasks and took 2-3 s to load: it came in after the finger it replaces had
# left (HIL rotation: 5 of 12 runs dropped; started at 40: 10 of 10 held). Without --hil the CPUs
# have room and the nodes start on the normal scheduler, then raise themselves: the demo with two
# busy loops beside it held 8 of 8 so, but 26 of 28 started at 40 and 6 of 8 at 20.
NODE_RT_PRIORITY = 40
RECORDER_RT_PRIORITY = 20  # kRecorderRealtimePriority (the same header)


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", required=True, help="scenario file (deploy/scenarios/*.yaml)")
    p.add_argument("--dds", default="fastdds",
                   help="fastdds, cyclone, or mixed (world, fingers of even id and replicas of even "
                        "number on Fast DDS, the rest on Cyclone)")
    p.add_argument("--clock", default="realtime", choices=["realtime", "lockstep"],
                   help="realtime: every node on its own timer at the control period (default); lockstep: "
                        "the world steps the set and waits for every node's answers each step (reproducible)")
    p.add_argument("--domain", type=int, default=0, help="DDS domain id (default 0)")
    p.add_argument("--network", default="loopback", choices=["loopback", "shm", "default", "udp", "unicast"],
                   help="DDS transport: loopback (UDP on 127.0.0.1, default), shm (shared memory, one host), "
                        "default (the vendor's own choice), udp (every interface, multicast discovery), "
                        "unicast (UDP to the --peers addresses, no multicast)")
    p.add_argument("--peers", help="--network unicast: every host's IPv4 address, ADDR[,ADDR...] "
                                   "(default: the deployment file's addresses, else 127.0.0.1)")
    p.add_argument("--period", type=float, default=0.0, help="control period [s] (default: the scenario's)")
    p.add_argument("--deadline-periods", type=float, default=0.0,
                   help="DEADLINE of the per-cycle streams in periods (default: the nodes' 10)")
    p.add_argument("--best-effort", action="store_true",
                   help="per-cycle streams best-effort, newest sample wins (realtime only)")
    p.add_argument("--deployment", help="multi-host deployment file")
    p.add_argument("--host", help="the host of the deployment file to start nodes for")
    p.add_argument("--build", default=None if INSTALLED else os.path.join(ROOT, "build"),
                   help="build directory (default: the source tree's build/; installed: the "
                        "executables beside palm_launch)")
    p.add_argument("--record", action="append", default=[],
                   help="the run's recording: FILE.mcap is written by palm_record (every topic, MCAP with omgidl "
                        "schemas and cdr messages), any other name by the world (CSV); given twice, both")
    p.add_argument("--plot", help="figure prefix: draws the recording's figures at the end")
    p.add_argument("--replay", metavar="FILE.mcap",
                   help="no nodes: palm_replay publishes the recording into the domain at its recorded pace "
                        "(with --foxglove, to watch it); ends when the recording does")
    p.add_argument("--foxglove", type=int, metavar="PORT",
                   help="the live view: palm_foxglove serves every topic and the hand's scene on "
                        "ws://127.0.0.1:PORT (Foxglove WebSocket protocol; 0: a free port, in LOGS/foxglove.log)")
    p.add_argument("--logs", default=None, help="directory for the nodes' logs (default: a new temporary one)")
    p.add_argument("--hil", action="store_true",
                   help="every finger on an emulated ModBot board over a pty (palm_modbot_world_emulator)")
    p.add_argument("--hil-baud", type=int, default=1000000, help="--hil: the boards' baud rate")
    p.add_argument("--hil-fault", action="append", default=[], metavar="N=ARGS",
                   help="--hil: fault flags for board N's emulator (repeatable)")
    p.add_argument("--finger-host", action="append", default=[], metavar="N,N[,...]",
                   help="run these fingers in one finger host process (repeatable); with "
                        "--deployment, its `fingers:N,N` entries instead")
    p.add_argument("--planner-replicas", type=int, default=1,
                   help="hot standby: planner replicas (default 1: a single planner, no --replica)")
    p.add_argument("--coordinator-replicas", type=int, default=1,
                   help="hot standby: coordinator replicas (default 1)")
    p.add_argument("--statistics", action="store_true",
                   help="every node's Fast DDS statistics writers on (for Fast DDS Monitor; "
                        "docs/running.md); Cyclone nodes have none")
    p.add_argument("--timeout", type=float, default=600.0, help="bound of the whole run [s]")
    p.add_argument("--security", metavar="DIR",
                   help="DDS-Security: every node authenticates with its identity in DIR (made by "
                        "deploy/security/make_pki.sh DIR) and may write its role's streams only")
    a = p.parse_args(argv)
    if (a.deployment is None) != (a.host is None):
        p.error("--deployment and --host go together")
    if a.peers is not None and a.network != "unicast":
        p.error("--peers is for --network unicast")
    a.hil_faults = {}
    for f in a.hil_fault:
        fid, sep, args = f.partition("=")
        if not sep or not fid.strip().isdigit():
            p.error(f"--hil-fault: expected N=ARGS, got '{f}'")
        a.hil_faults[int(fid)] = args.split()
    if a.hil_fault and not a.hil:
        p.error("--hil-fault needs --hil")
    if a.finger_host and a.deployment:
        p.error("--finger-host: with --deployment, the file's fingers:N,N entries place finger hosts")
    if a.finger_host and a.hil:
        p.error("--finger-host: --hil runs a board per finger process")
    try:
        a.finger_hosts = [finger_ids(h) for h in a.finger_host]
    except ValueError as e:
        p.error(f"--finger-host: {e}")
    a.mcap = [r for r in a.record if r.endswith(".mcap")]
    a.csv = [r for r in a.record if not r.endswith(".mcap")]
    if len(a.mcap) > 1 or len(a.csv) > 1:
        p.error("--record: at most one FILE.mcap and one CSV file")
    a.mcap = a.mcap[0] if a.mcap else None
    a.csv = a.csv[0] if a.csv else None
    if a.foxglove is not None and not 0 <= a.foxglove <= 65535:
        p.error(f"--foxglove: a TCP port 0..65535, got {a.foxglove}")
    if a.dds not in ("fastdds", "cyclone", "mixed"):
        p.error("--dds: fastdds, cyclone or mixed")
    if a.security:
        if not os.path.isdir(a.security):
            p.error(f"--security: no directory {a.security} (make one: deploy/security/make_pki.sh {a.security})")
        a.security = os.path.abspath(a.security)
        if a.dds == "mixed":
            # Measured with Debian's Fast DDS 2.9 and Cyclone 0.10 (docs/interop.md): the
            # handshake between the two vendors' PKI-DH plugins fails.
            p.error("--security works with one vendor only: --dds fastdds or --dds cyclone")
        if a.hil:
            p.error("--security: the board emulators of --hil have no DDS-Security identity")
    for flag, n in (("--planner-replicas", a.planner_replicas), ("--coordinator-replicas", a.coordinator_replicas)):
        if not 1 <= n <= 16:
            p.error(f"{flag}: 1..16, got {n}")
    return a


def network_flags(a):
    """--network, and --peers for unicast."""
    return ["--network", a.network] + (["--peers", a.peers] if a.network == "unicast" and a.peers else [])


def program(a, name):
    """The path of executable `name` (palm_proc.executable): in --build's bin/, or beside palm_launch
    when installed. Exits naming the missing file when it is not there."""
    try:
        return palm_proc.executable(name, a.build)
    except FileNotFoundError as e:
        sys.exit(f"palm_launch: {e}")


def replicas(name, count):
    """(process name, replica flags) of a node's replicas, the strongest first: one process without
    --replica when count is 1, else name:K with --replica K for K = count..1."""
    if count == 1:
        return [(name, [])]
    return [(f"{name}:{k}", ["--replica", str(k)]) for k in range(count, 0, -1)]


def load_yaml(path, what):
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        sys.exit(f"palm_launch: cannot read {what} {path}: {e}")
    if not isinstance(data, dict):
        sys.exit(f"palm_launch: {path}: expected a mapping at the top")
    return data


def finger_schedule(scenario):
    """(id, join_time, leave_time) of every finger: ids 0..hand.count-1 with their overrides."""
    count = int(scenario.get("hand", {}).get("count", 3))
    times = {i: [0.0, None] for i in range(count)}
    for o in scenario.get("fingers", []) or []:
        fid = int(o["id"])
        if fid not in times:
            sys.exit(f"palm_launch: finger override for unknown id {fid} (hand.count is {count})")
        times[fid] = [float(o.get("join_time", 0.0)), o.get("leave_time")]
    return [(i, t[0], None if t[1] is None else float(t[1])) for i, t in sorted(times.items())]


def finger_ids(text):
    """[2, 3] of "2,3": finger ids, each once; ValueError otherwise."""
    ids = []
    for part in text.split(","):
        if not part.strip().isdigit() or int(part) > 65535:
            raise ValueError(f"'{text}' is not a list of finger ids such as 2,3")
        if int(part) in ids:
            raise ValueError(f"'{text}' lists finger {int(part)} twice")
        ids.append(int(part))
    return ids


def nodes_for_host(deployment, host):
    """(the nodes the deployment file places on `host`, its finger hosts as lists of ids): an
    entry fingers:N,N is a finger host and places each finger:N on the host too."""
    hosts = deployment.get("hosts", {})
    if host not in hosts:
        sys.exit(f"palm_launch: host '{host}' is not in the deployment file (hosts: {', '.join(hosts)})")
    nodes, groups = set(), []
    for n in (str(n) for n in hosts[host]):
        if n.startswith("fingers:"):
            try:
                groups.append(finger_ids(n[len("fingers:"):]))
            except ValueError as e:
                sys.exit(f"palm_launch: {host}: {n}: {e}")
            nodes.update(f"finger:{i}" for i in groups[-1])
        else:
            nodes.add(n)
    return nodes, groups


def report_world(world):
    """Prints the world's summary (all it wrote on stdout) and one line read from its JSON lines:
    the steps it ran ({"palm_world_timing":...}) and whether it held the object (the line of the
    run's measures, with the key "dropped")."""
    text = palm_proc.read_text(world.out_path)
    sys.stdout.write(text)
    timing = palm_proc.json_lines(text, "palm_world_timing")
    measures = palm_proc.json_lines(text, "dropped")
    if not measures:
        print(f"palm_launch: the world printed no summary (its log: {world.log_path})", file=sys.stderr)
        return
    steps = f"{timing[-1]['palm_world_timing'].get('steps')} steps, " if timing else ""
    print(f"palm_launch: world: {steps}object {'dropped' if measures[-1]['dropped'] else 'held'}", flush=True)


def start_foxglove(a, nodes, logs, dds):
    return nodes.start("foxglove", [program(a, "palm_foxglove"), "--config", a.scenario,
                                    "--port", str(a.foxglove), "--dds", dds, "--domain", str(a.domain)]
                                   + (["--period", str(a.period)] if a.period > 0 else []) + network_flags(a),
                       os.path.join(logs, "foxglove.log"), out=os.path.join(logs, "foxglove.out"))


def replay(a, stop, logs, dds):
    """--replay: palm_replay (and palm_foxglove with --foxglove) instead of the node set."""
    exe = program(a, "palm_replay")
    nodes = palm_proc.Group()
    r = None
    try:
        if a.foxglove is not None:
            start_foxglove(a, nodes, logs, dds)
        r = nodes.start("replay", [exe, "--in", a.replay, "--dds", dds, "--domain", str(a.domain),
                                   "--speed", "1"] + network_flags(a),
                        os.path.join(logs, "replay.log"), out=os.path.join(logs, "replay.out"))
        print(f"palm_launch: replaying {a.replay} (logs in {logs})", flush=True)
        r.wait(a.timeout, flag=stop)
        status = 1 if stop or r.running() else r.returncode
    finally:
        nodes.stop(first=[r], first_grace=WORLD_GRACE_S, grace=NODE_GRACE_S)
    sys.stdout.write(palm_proc.read_text(os.path.join(logs, "replay.out")))
    return status


def main(argv):
    a = parse_args(argv)
    # SIGTERM and SIGINT only set the flag: the loop below sees it and stops every node it
    # started (a handler that raised could land between starting a node and recording it).
    stop = palm_proc.StopFlag().install()
    scenario = load_yaml(a.scenario, "scenario")
    wanted = None
    groups = a.finger_hosts
    if a.deployment:
        deployment = load_yaml(a.deployment, "deployment")
        wanted, groups = nodes_for_host(deployment, a.host)
        if a.network == "unicast" and a.peers is None:
            try:
                a.peers = ",".join(palm_peers.peers(deployment, a.deployment))
            except ValueError as e:
                sys.exit(f"palm_launch: {e}")
    logs = a.logs or tempfile.mkdtemp(prefix="palm_launch_")
    os.makedirs(logs, exist_ok=True)

    def dds_for(name, index):
        if a.dds != "mixed":
            return a.dds
        return "fastdds" if (name == "world" or index % 2 == 0) else "cyclone"

    if a.replay:
        return replay(a, stop, logs, dds_for("replay", 0))

    def common(name, index=0):
        c = ["--config", a.scenario, "--dds", dds_for(name, index), "--domain", str(a.domain),
             "--clock", a.clock] + network_flags(a)
        if a.period > 0:
            c += ["--period", str(a.period)]
        if a.deadline_periods > 0:
            c += ["--deadline-periods", str(a.deadline_periods)]
        if a.best_effort:
            c += ["--best-effort", "yes"]
        if a.security:
            c += ["--security", a.security]
        if a.statistics:
            c += ["--statistics"]
        return c

    exe = {
        "world": program(a, "palm_world"),
        "planner": program(a, "palm_planner"),
        "coordinator": program(a, "palm_coordinator"),
        "finger": program(a, "palm_finger"),
    }
    if a.hil:
        exe["board"] = program(a, "palm_modbot_world_emulator")
    mcap = a.mcap is not None
    if mcap:
        exe["record"] = program(a, "palm_record")
    if a.foxglove is not None:
        exe["foxglove"] = program(a, "palm_foxglove")

    schedule = finger_schedule(scenario)
    mine = lambda n: wanted is None or n in wanted
    if a.network == "shm":
        palm_proc.clean_shm(a.domain)  # what killed nodes of an earlier run of this domain left
    nodes = palm_proc.Group()
    world = None
    # A realtime HIL run's nodes start at their SCHED_FIFO priority (NODE_RT_PRIORITY), its
    # recorder at its own (palm_proc.Child, rt_priority).
    node_rt = NODE_RT_PRIORITY if a.clock == "realtime" and a.hil else None

    def finger_argv(fid):
        return [exe["finger"], "--id", str(fid)] + common("finger", fid)

    def world_argv():
        w = [exe["world"]] + common("world")
        w += ["--wait-fingers", str(sum(1 for _, j, _ in schedule if j <= 0.0))]
        return w + (["--record", a.csv] if a.csv else [])

    def origin_flags():
        """palm_record's --scenario and --metadata: each node this launcher starts, with its flags,
        host and vendor (palm.node.<process>), and the launch (palm.launch)."""
        host = socket.gethostname()
        planned = []
        for name, count in (("planner", a.planner_replicas), ("coordinator", a.coordinator_replicas)):
            for process, flags in replicas(name, count):
                index = int(flags[1]) if flags else 1
                planned.append((process, [exe[name]] + common(name, index) + flags, dds_for(name, index)))
        planned += [(f"finger:{fid}", finger_argv(fid) if fid not in ids_of else
                     [exe["finger"], "--fingers", host_name(ids_of[fid]) + ".yaml", "--host-name",
                      host_name(ids_of[fid])] + common("finger", ids_of[fid][0]),
                     dds_for("finger", ids_of[fid][0] if fid in ids_of else fid)) for fid, _, _ in schedule]
        planned.append(("world", world_argv(), dds_for("world", 0)))
        out = ["--scenario", a.scenario,
               "--metadata", "palm.launch:command=" + " ".join(shlex.quote(x) for x in sys.argv),
               "--metadata", f"palm.launch:host={host}", "--metadata", f"palm.launch:clock={a.clock}",
               "--metadata", f"palm.launch:network={a.network}", "--metadata", f"palm.launch:dds={a.dds}"]
        for process, argv, vendor in planned:
            if not mine(process):
                continue
            record = "palm.node." + process.replace(":", "_")
            out += ["--metadata", f"{record}:program={os.path.basename(argv[0])}",
                    "--metadata", f"{record}:flags=" + " ".join(shlex.quote(x) for x in argv[1:]),
                    "--metadata", f"{record}:host={host}", "--metadata", f"{record}:vendor={vendor}"]
        return out

    # Finger hosts: each a palm_finger --fingers FILE process (started with its first finger), its
    # list rewritten and the host sent SIGHUP when one of its fingers joins or leaves.
    ids_of = {fid: tuple(g) for g in groups for fid in g}
    known = {fid for fid, _, _ in schedule}
    for fid in ids_of:
        if fid not in known:
            sys.exit(f"palm_launch: finger host: finger {fid} is not in the scenario (hand.count)")
    listed = {g: [] for g in ids_of.values()}

    def host_name(group):
        return "fingers_" + "_".join(map(str, group))

    def write_list(group):
        path = os.path.join(logs, host_name(group) + ".yaml")
        with open(path + ".partial", "w") as f:
            f.write("# palm_launch: the fingers of finger host " + host_name(group) + "\n")
            f.write("fingers: [" + ", ".join(map(str, sorted(listed[group]))) + "]\n")
        os.replace(path + ".partial", path)  # the host never reads half a file
        return path

    def host_join(fid, joining):
        group = ids_of[fid]
        if joining:
            listed[group].append(fid)
        elif fid in listed[group]:
            listed[group].remove(fid)
        path = write_list(group)
        host = nodes.get(host_name(group))
        if host is None and joining:
            return nodes.start(host_name(group),
                               [exe["finger"], "--fingers", path, "--host-name", host_name(group)]
                               + common("finger", group[0]),
                               os.path.join(logs, host_name(group) + ".log"), rt_priority=node_rt)
        if host is not None:
            host.send(signal.SIGHUP)
        return host

    def start_finger(fid):
        if fid in ids_of:
            return host_join(fid, True)
        plant = []
        if a.hil:
            plant = start_board(fid)
            if plant is None:
                return None
        return nodes.start(f"finger:{fid}", finger_argv(fid) + plant,
                           os.path.join(logs, f"finger{fid}.log"), rt_priority=node_rt)

    def start_board(fid):
        """Starts finger fid's board emulator; the finger's plant flags once its pty is open."""
        link = os.path.join(logs, f"modbot{fid}.pty")
        out = os.path.join(logs, f"modbot{fid}.out")
        if os.path.exists(out):
            os.remove(out)  # a finger that joins again: wait for the new board's line
        board = nodes.start(f"board:{fid}",
                            [exe["board"], "--id", str(fid), "--link", link, "--baud", str(a.hil_baud)]
                            + common("board", fid) + a.hil_faults.get(fid, []),
                            os.path.join(logs, f"modbot{fid}.log"), out=out, rt_priority=node_rt)
        if palm_proc.wait_line(out, "pty: ", 10.0, child=board, flag=stop) is None:
            print(f"palm_launch: board {fid} opened no pty (its log: {board.log_path})", file=sys.stderr, flush=True)
            return None
        return ["--plant", "modbot", "--port", link, "--baud", str(a.hil_baud)]

    try:
        if mcap and (wanted is None or "world" in wanted) and not stop:
            # First, so that it hears every topic from its first sample; stopped with the others
            # (SIGTERM: it closes the file with its summary and index).
            # A realtime run's recorder at SCHED_FIFO below the nodes (kRecorderRealtimePriority):
            # on a loaded host it then keeps up (4 busy loops beside the demo: 92.5 % of the object
            # states recorded at the normal scheduler, 99.0 % so).
            nodes.start("record", [exe["record"], "--out", a.mcap, "--dds", dds_for("record", 0),
                                   "--domain", str(a.domain)] + network_flags(a)
                                  + (["--rt-priority", str(RECORDER_RT_PRIORITY)] if a.clock == "realtime" else [])
                                  + (["--security", a.security] if a.security else []) + origin_flags(),
                        os.path.join(logs, "record.log"), out=os.path.join(logs, "record.out"),
                        rt_priority=RECORDER_RT_PRIORITY if node_rt else None)
        if a.foxglove is not None and (wanted is None or "world" in wanted) and not stop:
            start_foxglove(a, nodes, logs, dds_for("foxglove", 0))
        for name, count in (("planner", a.planner_replicas), ("coordinator", a.coordinator_replicas)):
            for process, flags in replicas(name, count):
                # --dds mixed: replica K on Fast DDS for an even K, Cyclone for an odd one (a single
                # node as replica 1).
                index = int(flags[1]) if flags else 1
                if mine(process) and not stop:
                    nodes.start(process, [exe[name]] + common(name, index) + flags,
                                os.path.join(logs, process.replace(":", "") + ".log"), rt_priority=node_rt)
        for fid, join, _ in schedule:
            if join <= 0.0 and mine(f"finger:{fid}") and not stop:
                if fid in ids_of:
                    listed[ids_of[fid]].append(fid)  # the host starts below, with all of them
                else:
                    start_finger(fid)
        for group, first in listed.items():
            if first and not stop:
                listed[group] = []
                for fid in first[:-1]:
                    listed[group].append(fid)
                host_join(first[-1], True)
        if mine("world") and not stop:
            w = world_argv()
            # Its summary on stdout goes to a file of its own, its log lines (stderr) to world.log.
            world = nodes.start("world", w, os.path.join(logs, "world.log"),
                                out=os.path.join(logs, "world.out"), rt_priority=node_rt)
        print(f"palm_launch: started {', '.join(c.name for c in nodes.children)} (logs in {logs})", flush=True)

        # Join and leave events, timed from the launch (the world starts stepping once its first
        # fingers, the planner and the coordinator are up, a second or so later).
        start = time.monotonic()
        end = start + a.timeout
        pending = [(j, "join", fid) for fid, j, _ in schedule if j > 0.0 and mine(f"finger:{fid}")]
        pending += [(l, "leave", fid) for fid, _, l in schedule if l is not None and mine(f"finger:{fid}")]
        pending.sort()
        boards_to_stop = []  # boards whose finger left: stopped once the finger has ended
        while time.monotonic() < end and not stop:
            if world is not None and not world.running():
                break
            if world is None and not nodes.running() and not any(what == "join" for _, what, _ in pending):
                break  # a host without the world: its nodes have ended, and none is still to join
            t = time.monotonic() - start
            while pending and pending[0][0] <= t:
                _, what, fid = pending.pop(0)
                leaving = nodes.get(f"finger:{fid}")
                if what == "join":
                    start_finger(fid)
                    print(f"palm_launch: t={t:.1f} s finger {fid} joins", flush=True)
                elif fid in ids_of:
                    host_join(fid, False)
                    print(f"palm_launch: t={t:.1f} s finger {fid} leaves its host", flush=True)
                elif leaving is not None:
                    # Not waited for here: reap() sends the SIGKILL if it is still there after
                    # LEAVE_GRACE_S, and the events of the others keep their times.
                    nodes.terminate(leaving, LEAVE_GRACE_S)
                    print(f"palm_launch: t={t:.1f} s finger {fid} leaves", flush=True)
                    if nodes.get(f"board:{fid}") is not None:
                        boards_to_stop.append((leaving, nodes.get(f"board:{fid}")))
            for finger, board in list(boards_to_stop):
                if not finger.running():
                    nodes.terminate(board, LEAVE_GRACE_S)
                    boards_to_stop.remove((finger, board))
            nodes.reap()
            time.sleep(0.02)
        status = 0
        if stop:
            print(f"palm_launch: {stop.name}: stopping every node", flush=True)
        elif world is not None:
            if world.running():
                print("palm_launch: the run did not finish within --timeout", file=sys.stderr)
                status = 1
            else:
                status = world.returncode
    finally:
        # The world first, so that it reports the run it saw (an object still held is not dropped by
        # fingers that went first), then every other node at once; also on an exception of the
        # launcher itself. A second signal only sets the flag again.
        t0 = time.monotonic()
        stuck = nodes.stop(first=[world], first_grace=WORLD_GRACE_S, grace=NODE_GRACE_S)
        if stop:
            # Stopped by SIGINT or SIGTERM (Ctrl-C): a success when every node stopped within its
            # grace and the world, told to stop, ended with its report (exit 0); the figures of what
            # it recorded are then drawn as after a full run.
            status = 0 if not stuck and (world is None or world.returncode == 0) else 1
        print(f"palm_launch: stopped every node in {time.monotonic() - t0:.1f} s"
              + (f"; still alive after SIGKILL: {', '.join(f'{c.name} (pid {c.pid})' for c in stuck)}"
                 if stuck else ""), flush=True)
        if a.network == "shm":
            # A node killed during the run (SIGKILL, a crash) leaves its shared-memory files.
            left = palm_proc.clean_shm(a.domain)
            if left:
                print(f"palm_launch: removed {len(left)} shared-memory file(s) of killed nodes "
                      f"from /dev/shm", flush=True)
    if world is not None:
        report_world(world)
    if a.plot and a.csv and status == 0:
        plot = os.path.join(HERE, "palm_plot") if INSTALLED else os.path.join(ROOT, "nodes/tools/plot/palm_plot.py")
        subprocess.run([sys.executable, plot, a.csv, "--out", a.plot],
                       check=False)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
