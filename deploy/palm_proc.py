"""palm_proc: the child processes of palm's launcher and benchmark scripts, started and ended by PID.

One module for deploy/palm_launch.py and bench/*.py (the launcher is deployed without bench/, so
the benchmark scripts import it from deploy/):

- StopFlag: SIGINT / SIGTERM set a flag and nothing else. A handler that raises can land between
  the start of a child and the line that records it, and that child is then never stopped; the
  main loop reads the flag and stops what it recorded.
- Child: one process with its own log file (stderr, and stdout unless it has an output file or a
  pipe of its own), in its own process group so that a Ctrl-C at the terminal reaches only the
  script, which then stops its children in the order it chooses.
- stop_all(): SIGTERM to every child at once, one overall bound for all of them, SIGKILL to what
  remains, every one by PID, and every one reaped.
- Group: the children of one run by name; stop() ends some first (the world, so that it reports
  the run it saw) and then all the others at once.
- wait_line() and json_lines(): read a child's output files (a log line that says it started, the
  JSON lines of its summary, found by their key).
- executable(): where a palm executable is, in a build tree (build/bin/) or an installed prefix.

Times are in seconds (time.monotonic()); a bound is never exceeded by more than one poll (10 ms).
"""

import fcntl
import json
import os
import re
import signal
import subprocess
import sys
import time

PIPE = subprocess.PIPE
POLL_S = 0.01  # poll period of every wait here [s]


def executable(name, build=None):
    """The path of palm's executable `name`: <build>/bin/<name> in a build tree (CMake puts every
    executable there), or <prefix>/bin/<name> beside the running program when build is None (an
    installed prefix). Raises FileNotFoundError naming the path and what to do when it is missing."""
    if build is None:
        path = os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), name)
        hint = "reinstall palm"
    else:
        path = os.path.join(build, "bin", name)
        hint = "build it first (cmake --build --preset default)"
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f"{path} is missing: {hint}")
    return path


class StopFlag:
    """Records the first stop signal; the handler neither raises nor does anything else."""

    def __init__(self):
        self.signum = None  # the first signal received, or None
        self.count = 0      # how many arrived

    def install(self, signals=(signal.SIGINT, signal.SIGTERM)):
        """Makes `signals` set this flag (main thread only, as Python requires). Returns self."""
        for s in signals:
            signal.signal(s, self._handle)
        return self

    def _handle(self, signum, frame):
        if self.signum is None:
            self.signum = signum
        self.count += 1

    def __bool__(self):
        return self.signum is not None

    @property
    def name(self):
        """The first signal's name ("SIGINT"), or "" when none arrived."""
        return signal.Signals(self.signum).name if self.signum is not None else ""


def _fifo(priority):
    """A preexec_fn that puts the child at SCHED_FIFO `priority` if the host lets it."""
    def apply():
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except OSError:
            pass  # the node says what it got once it runs
    return apply


class Child:
    """A process started with its own log; `pid` is what every signal goes to.

    Args:
      name: what the messages call it.
      argv: the command.
      log: file that takes its stderr, and its stdout unless `out` says otherwise.
      out: None (stdout to `log`), a path (stdout to a file of its own), or PIPE (`proc.stdout`,
        text, for a reader of the caller's).
      append: append to `log` and `out` instead of truncating them.
      env: the environment (default: this process's).
      rt_priority: start it at SCHED_FIFO of this priority (None: the launcher's own policy). A
        realtime node asks for SCHED_FIFO itself, but only once its libraries are loaded: started on
        the normal scheduler beside a set of SCHED_FIFO nodes that keep the CPUs busy, it gets the
        5 % the kernel leaves to normal tasks (sched_rt_runtime_us) and took 2-3 s to load and
        start, so that a finger meant to join at 2.5 s came in at 4.1-4.3 s, after the one it
        replaces had left. A host that refuses (no CAP_SYS_NICE) starts it normally.

    Raises:
      OSError: `log` or `out` cannot be opened, or `argv[0]` cannot be executed.
    """

    def __init__(self, name, argv, log, out=None, append=False, env=None, rt_priority=None):
        self.name = name
        self.argv = list(argv)
        self.log_path = log
        self.out_path = out if isinstance(out, str) else None
        mode = "a" if append else "w"
        self._files = [open(log, mode)]
        stdout = self._files[0]
        if out is PIPE:
            stdout = PIPE
        elif out is not None:
            self._files.append(open(out, mode))
            stdout = self._files[1]
        self.start_ns = time.monotonic_ns()  # just before the start [ns of time.monotonic_ns()]
        try:
            # process_group=0: a group of its own, out of reach of the terminal's Ctrl-C.
            self.proc = subprocess.Popen(self.argv, stdin=subprocess.DEVNULL, stdout=stdout,
                                         stderr=self._files[0], text=True, env=env, process_group=0,
                                         preexec_fn=_fifo(rt_priority) if rt_priority else None)
        except BaseException:
            self.close()
            raise
        self.pid = self.proc.pid
        self.kill_at = None  # set by Group.terminate(): when a SIGKILL follows [time.monotonic()]

    def running(self):
        """False once it ended (and then it is reaped, and its files are closed)."""
        if self.proc.poll() is None:
            return True
        self._close_files()
        return False

    @property
    def returncode(self):
        """Its exit code, -N when signal N ended it, None while it runs."""
        return self.proc.poll()

    def send(self, sig):
        """Sends `sig` to its PID unless it already ended and was reaped."""
        if self.running():
            try:
                os.kill(self.pid, sig)
            except ProcessLookupError:
                pass  # it ended between the poll and the signal: nothing to send to

    def wait(self, timeout, flag=None):
        """Waits up to `timeout` s for it to end, sooner when `flag` is set. Its exit code or None."""
        end = time.monotonic() + timeout
        while self.running():
            if (flag is not None and flag) or time.monotonic() >= end:
                return None
            time.sleep(POLL_S)
        return self.returncode

    def close(self):
        """Closes the files it writes to (its copies stay open in it while it runs) and the read end
        of its pipe."""
        self._close_files()
        if getattr(self, "proc", None) is not None and self.proc.stdout is not None:
            self.proc.stdout.close()

    def _close_files(self):
        for f in self._files:
            f.close()
        self._files = []


def wait_all(children, timeout):
    """Waits until every one of `children` ended, `timeout` s at most; returns those still running."""
    end = time.monotonic() + timeout
    while True:
        left = [c for c in children if c.running()]
        if not left or time.monotonic() >= end:
            return left
        time.sleep(POLL_S)


def stop_all(children, grace=3.0, kill_wait=2.0):
    """Ends `children` by PID: SIGTERM to all at once, `grace` s for all of them together, then
    SIGKILL to the rest and up to `kill_wait` s for them to be reaped. Closes their files.

    Returns:
      The children still alive after the SIGKILL (empty unless one is stuck in the kernel).
    """
    for c in children:
        c.send(signal.SIGTERM)
    left = wait_all(children, grace)
    for c in left:
        c.send(signal.SIGKILL)
    left = wait_all(left, kill_wait)
    for c in children:
        c.close()
    return left


def stop(child, grace=3.0, kill_wait=2.0):
    """stop_all() of one child; returns its exit code (None if it survived the SIGKILL)."""
    stop_all([child], grace, kill_wait)
    return child.returncode


class Group:
    """The children of one run, in the order they started (a name may be started again)."""

    def __init__(self):
        self.children = []

    def start(self, name, argv, log, out=None, append=False, env=None, rt_priority=None):
        """Starts a Child (same arguments) and records it before anything else can happen."""
        c = Child(name, argv, log, out=out, append=append, env=env, rt_priority=rt_priority)
        self.children.append(c)
        return c

    def get(self, name):
        """The last child started under `name`, or None."""
        for c in reversed(self.children):
            if c.name == name:
                return c
        return None

    def running(self):
        return [c for c in self.children if c.running()]

    def terminate(self, child, grace=3.0):
        """SIGTERM to `child` without waiting; reap() sends the SIGKILL `grace` s later if needed."""
        child.send(signal.SIGTERM)
        child.kill_at = time.monotonic() + grace

    def reap(self):
        """SIGKILL to the children terminate()d whose grace ran out; reaps the ones that ended."""
        now = time.monotonic()
        for c in self.children:
            if c.kill_at is not None and now >= c.kill_at:
                c.send(signal.SIGKILL)
                c.kill_at = None
            c.running()

    def stop(self, first=(), first_grace=5.0, grace=3.0, kill_wait=2.0):
        """Ends every child: those in `first` (children) alone with `first_grace` s to end, then
        all the others at once with `grace` s for all (see stop_all()).

        Returns:
          The children still alive after the SIGKILL.
        """
        first = [c for c in first if c is not None]
        for c in first:
            c.send(signal.SIGTERM)
        wait_all(first, first_grace)
        return stop_all(self.children, grace, kill_wait)


def wait_line(path, pattern, timeout, child=None, flag=None):
    """The first line of the file `path` that contains `pattern`, waiting up to `timeout` s for it
    to be written; None when the time runs out, `child` ended without writing it, or `flag` is set.
    """
    end = time.monotonic() + timeout
    while True:
        ended = child is not None and not child.running()
        try:
            with open(path, errors="replace") as f:
                for line in f:
                    if pattern in line and line.endswith("\n"):
                        return line.rstrip("\n")
        except FileNotFoundError:
            pass
        if ended or (flag is not None and flag) or time.monotonic() >= end:
            return None
        time.sleep(POLL_S)


def serving_port(log, runner, bound_s):
    """The port in palm_foxglove's "serving ws://127.0.0.1:PORT" line of its log `log`, waited for
    up to `bound_s` s while `runner` (a Popen: the launcher) runs; None when it never came."""
    end = time.monotonic() + bound_s
    while time.monotonic() < end and runner.poll() is None:
        if os.path.exists(log):
            with open(log, errors="replace") as f:
                m = re.search(r"serving ws://127\.0\.0\.1:(\d+)", f.read())
            if m:
                return int(m.group(1))
        time.sleep(POLL_S)
    return None


def json_lines(text, key):
    """The JSON objects of the lines of `text` that have `key` at their top level, in order."""
    found = []
    for line in text.splitlines():
        line = line.strip()
        if not line.startswith("{"):
            continue
        try:
            obj = json.loads(line)
        except ValueError:
            continue
        if isinstance(obj, dict) and key in obj:
            found.append(obj)
    return found


def finger_pid(domain, fid):
    """The PID of the palm_finger started with --domain DOMAIN --id FID (None when there is none)."""
    for pid in domain_pids(domain):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                argv = f.read().split(b"\0")
        except OSError:
            continue
        if os.path.basename(argv[0]) == b"palm_finger" and b"--id" in argv and \
                argv.index(b"--id") + 1 < len(argv) and argv[argv.index(b"--id") + 1] == str(fid).encode():
            return pid
    return None


def domain_pids(domain):
    """PIDs of the processes on this machine started with `--domain DOMAIN` (a run's nodes), from
    /proc; never the calling process. For tests that check that no process of their run is left."""
    pids = []
    for d in os.listdir("/proc"):
        if not d.isdigit() or int(d) == os.getpid():
            continue
        try:
            with open(f"/proc/{d}/cmdline", "rb") as f:
                argv = f.read().split(b"\0")
        except OSError:
            continue
        if b"--domain" in argv and argv.index(b"--domain") + 1 < len(argv) and \
                argv[argv.index(b"--domain") + 1] == str(domain).encode():
            pids.append(int(d))
    return pids


SHM_DIR = "/dev/shm"
SHM_SEGMENT = re.compile(r"fastrtps_[0-9a-f]{16}")  # a participant's segment ("_el": its lock)


def domain_ports(domain):
    """The UDP/SHM port numbers of a DDS domain by the RTPS mapping (7400 + 250 * domain, 250 wide)."""
    return range(7400 + 250 * domain, 7400 + 250 * (domain + 1))


def shm_port(name):
    """The port of a Fast DDS shared-memory port file of /dev/shm (the port, its "_el" lock, its
    "sem.*_mutex"), None for any other name."""
    m = re.fullmatch(r"(?:sem\.)?fastrtps_port(\d+)(?:_el|_mutex)?", name)
    return int(m.group(1)) if m else None


def _lock_free(path):
    """True when nobody holds the lock file `path` (Fast DDS's owner of a segment or a port keeps a
    lock on its "_el" file while it lives; the lock ends with its process, even killed)."""
    try:
        fd = os.open(path, os.O_RDWR)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return True
    except OSError:
        return False
    finally:
        os.close(fd)


def _ancestors():
    """The PIDs of the calling process's parents (a `timeout` or a shell that started it)."""
    out, pid = set(), os.getppid()
    while pid > 1 and pid not in out:
        out.add(pid)
        try:
            with open(f"/proc/{pid}/stat") as f:
                pid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            break
    return out


def clean_shm(domain):
    """Removes what Fast DDS's shared-memory transport left in /dev/shm for `domain` once none of
    its processes runs (a participant that ends cleanly removes its files; a killed one leaves its
    ports, their semaphores and lock files): every port file of domain_ports(domain), and every
    participant segment whose lock nobody holds (a segment in use by any live process on the
    machine is kept). Returns the names removed."""
    if set(domain_pids(domain)) - _ancestors():
        return []
    ports = domain_ports(domain)
    removed = []
    try:
        names = os.listdir(SHM_DIR)
    except OSError:
        return []
    for name in sorted(names):
        if shm_port(name) in ports:
            victims = [name]
        elif SHM_SEGMENT.fullmatch(name) and _lock_free(os.path.join(SHM_DIR, name + "_el")):
            victims = [name, name + "_el"]
        else:
            continue
        for v in victims:
            try:
                os.remove(os.path.join(SHM_DIR, v))
                removed.append(v)
            except FileNotFoundError:
                pass
    return removed


def read_text(path):
    """The text of the file `path`, "" when it does not exist."""
    try:
        with open(path, errors="replace") as f:
            return f.read()
    except FileNotFoundError:
        return ""
