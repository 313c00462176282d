"""Where a submission runs: Debian's bubblewrap sandbox, with limits.

Each run of the runner (``runner.py``) happens in a fresh ``bwrap`` sandbox
in which only the submission and the Python environment exist:

- read-only: ``/usr`` and its links (``/bin``, ``/lib``...), the dynamic
  linker's cache, the Python installation the grader runs on (its base
  prefix and the virtual environment, each at its own path: the course's
  checkout around the ``.venv`` is not there, so the editable install's
  finder finds no ``robots`` package), a fresh copy of the submission at
  ``/submission``, and the runner with the manifest at ``/grader``;
- a private ``/tmp`` of limited size (the figures and the working folder),
  a private ``/proc`` and a minimal ``/dev``;
- no network, and its own PID, IPC and UTS namespaces: a process the
  submission starts cannot see or signal anything outside, and all of them
  die when the run ends (``--die-with-parent`` if the grader itself dies);
- ``python -I -B`` with a clean environment: no bytecode read from or
  written into the submission.

The runner sets the limits (memory, CPU time, file size, processes) on
itself before it imports anything of the submission. A root's processes
escape the process limit (RLIMIT_NPROC is not enforced for uid 0), so as
root the runner then becomes a fresh unprivileged uid of its own, one per
run; as another user, bwrap adds a user namespace, in which the limit
counts that namespace's processes only. Output goes to files capped by the
file-size limit; every wait has a timeout; after every run the processes
left in its PID namespace are looked for and killed.

Without bwrap (``--no-sandbox``) the runner runs as a plain subprocess in
its own session with the same limits; nothing else is isolated.
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from itertools import count
from pathlib import Path

HERE = Path(__file__).resolve().parent
RUNNER, MANIFEST = HERE / "runner.py", HERE / "manifest.py"
#: Which bwrap to run; tests point it elsewhere to see the grader without one.
BWRAP = os.environ.get("DQ8_BWRAP") or shutil.which("bwrap") or "/usr/bin/bwrap"
INSTALL = ("install Debian's bubblewrap (as root: apt-get install bubblewrap), "
           "or grade without a sandbox with --no-sandbox")
#: The warning every report of an unsandboxed grading carries.
NO_SANDBOX_WARNING = (
    "WARNING: graded WITHOUT the sandbox (--no-sandbox): the submission ran with "
    "the grader's permissions; it could read the reference solution, the network "
    "and other files, and leave processes running. Grade untrusted code with the "
    "sandbox.")

#: Where things are inside the sandbox.
SUBMISSION, GRADER, TMP = "/submission", "/grader", "/tmp"
#: The first of the unprivileged uids the runs take as root, one per run.
UID_BASE = 2_000_000_000


@dataclass(frozen=True)
class Limits:
    """What one run may use (each process, and the run as a whole)."""

    memory: int = 1 << 30        #: address space of each process [bytes]
    processes: int = 8           #: processes and threads at the same time
    file_size: int = 16 << 20    #: any file written, the output included [bytes]
    tmp_size: int = 64 << 20     #: the private /tmp [bytes]

    def words(self, which, cpu=None):
        """The limit ``which`` in human words (``cpu``: the CPU-time limit [s])."""
        if which == "memory":
            return f"the memory limit ({self.memory / 2 ** 30:g} GiB a process)"
        if which == "processes":
            return f"the process limit ({self.processes} processes and threads at a time)"
        if which == "file_size":
            return f"the file-size limit ({self.file_size / 2 ** 20:g} MiB a file, output included)"
        return f"the CPU-time limit ({cpu:g} s)"


@dataclass
class Outcome:
    """What one run left behind."""

    records: list = field(default_factory=list)   #: the record's JSON lines, parsed
    malformed: int = 0                             #: lines of the record that were not JSON
    stdout: str = ""
    stderr: str = ""
    output_cut: bool = False     #: stdout or stderr reached the file-size limit
    exit_code: int = None
    timed_out: bool = False
    seconds: float = 0.0
    namespace: int = None        #: the run's PID namespace (its inode), in the sandbox
    uid: int = None              #: the uid the submission ran as, if not the grader's
    leftover: int = 0            #: processes found after the run (and killed)
    processes_at_end: int = 0    #: the run's processes when the time limit stopped it
    start_error: str = None      #: why the run could not start at all
    started: float = None        #: when it started (seconds since the epoch)


_uids = count()


def fresh_uid():
    return UID_BASE + (os.getpid() % 100_000) * 1000 + next(_uids) % 1000


def python_roots():
    """The folders the grader's Python needs: its base prefix and its venv."""
    roots = []
    for prefix in (sys.base_prefix, sys.prefix):
        path = Path(prefix).resolve()
        if path != Path("/usr") and not path.is_relative_to("/usr") and path not in roots:
            roots.append(path)
    return roots


def system_binds():
    """/usr read-only, and /bin, /lib... as the links or folders they are here."""
    binds = ["--ro-bind", "/usr", "/usr"]
    for name in ("bin", "sbin", "lib", "lib32", "lib64", "libx32"):
        path = Path("/") / name
        if path.is_symlink():
            binds += ["--symlink", os.readlink(path), str(path)]
        elif path.is_dir():
            binds += ["--ro-bind", str(path), str(path)]
    for name in ("/etc/ld.so.cache", "/etc/ld.so.conf", "/etc/ld.so.conf.d", "/etc/localtime"):
        binds += ["--ro-bind-try", name, name]
    return binds


ENVIRONMENT = {"HOME": TMP, "PATH": "/usr/bin:/bin", "LANG": "C.UTF-8",
               "MPLBACKEND": "Agg", "MPLCONFIGDIR": f"{TMP}/matplotlib",
               "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1",
               "MKL_NUM_THREADS": "1", "PYTHONDONTWRITEBYTECODE": "1"}


def folders_for(destinations):
    """``--dir`` for every folder above the mount points, readable by all
    (bwrap would make them 0700, closed to the unprivileged user)."""
    made, options = set(), []
    for destination in destinations:
        for parent in reversed(Path(destination).parents):
            if str(parent) != "/" and parent not in made:
                made.add(parent)
                options += ["--perms", "0755", "--dir", str(parent)]
    return options


def bwrap_command(limits, submission, request, info_fd, status_fd):
    command = [BWRAP, "--die-with-parent", "--new-session",
               "--unshare-pid", "--unshare-net", "--unshare-ipc", "--unshare-uts",
               "--unshare-cgroup-try"]
    if os.geteuid() != 0:
        command += ["--unshare-user", "--disable-userns"]
    command += system_binds()
    command += ["--proc", "/proc", "--dev", "/dev",
                "--perms", "1777", "--size", str(limits.tmp_size), "--tmpfs", TMP]
    roots = python_roots()
    command += folders_for([*roots, f"{GRADER}/runner.py", SUBMISSION])
    for root in roots:
        command += ["--ro-bind", str(root), str(root)]
    command += ["--ro-bind", str(RUNNER), f"{GRADER}/runner.py",
                "--ro-bind", str(MANIFEST), f"{GRADER}/manifest.py",
                "--ro-bind", str(request), f"{GRADER}/request.json",
                "--ro-bind", str(submission), SUBMISSION,
                "--chdir", TMP, "--clearenv"]
    for name, value in ENVIRONMENT.items():
        command += ["--setenv", name, value]
    command += ["--info-fd", str(info_fd), "--json-status-fd", str(status_fd),
                "--", sys.executable, "-I", "-B", f"{GRADER}/runner.py",
                f"{GRADER}/request.json"]
    return command


_probe = {}


def probe():
    """None if the sandbox works here, else why not (cached)."""
    if "why" not in _probe:
        _probe["why"] = _try_sandbox()
    return _probe["why"]


def _try_sandbox():
    if not os.access(BWRAP, os.X_OK):
        return f"no bubblewrap at {BWRAP}"
    command = [BWRAP, "--die-with-parent", "--unshare-pid", "--unshare-net"]
    if os.geteuid() != 0:
        command += ["--unshare-user"]
    command += system_binds() + ["--proc", "/proc", "--dev", "/dev", "--tmpfs", TMP]
    for root in python_roots():
        command += ["--ro-bind", str(root), str(root)]
    command += ["--", sys.executable, "-I", "-c", "import numpy"]
    try:
        result = subprocess.run(command, capture_output=True, text=True, timeout=60,
                                stdin=subprocess.DEVNULL)
    except (OSError, subprocess.TimeoutExpired) as error:
        return f"bubblewrap did not run ({error})"
    if result.returncode != 0:
        detail = (result.stderr.strip().splitlines() or ["no message"])[-1]
        return f"bubblewrap cannot create its sandbox here ({detail})"
    return None


def pid_namespace(pid):
    """(device, inode) of the PID namespace of ``pid``, or None."""
    try:
        found = os.stat(f"/proc/{pid}/ns/pid")
    except OSError:
        return None
    return found.st_dev, found.st_ino


def running(pid):
    """Whether ``pid`` is a live process (a zombie has ended: it holds nothing)."""
    try:
        with open(f"/proc/{pid}/stat") as handle:
            state = handle.read().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def processes_in(namespace=None, group=None, uid=None):
    """Pids of the live processes in a PID namespace ((device, inode), its
    init included), a process group, or of a uid."""
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or not running(int(entry)):
            continue
        pid = int(entry)
        try:
            if ((namespace is not None and pid_namespace(pid) == namespace)
                    or (group is not None and os.getpgid(pid) == group)
                    or (uid is not None and os.stat(f"/proc/{pid}").st_uid == uid)):
                found.append(pid)
        except OSError:
            continue   # it ended while we looked
    return found


def kill_all(settle=2.0, grace=5.0, **which):
    """Make sure nothing of a run is left (``which``: see processes_in). The
    end of a PID namespace kills its processes; what is still alive after
    ``settle`` seconds is killed. Returns how many had to be killed."""
    deadline = time.monotonic() + settle
    found = processes_in(**which)
    while found and time.monotonic() < deadline:
        time.sleep(0.05)
        found = processes_in(**which)
    left = len(found)
    deadline = time.monotonic() + grace
    while found and time.monotonic() < deadline:
        for pid in found:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        time.sleep(0.05)
        found = processes_in(**which)
    return left


def read_capped(path, limit):
    try:
        with open(path, "rb") as handle:
            data = handle.read(limit + 1)
    except OSError:
        return "", False
    return data[:limit].decode("utf-8", errors="replace"), len(data) >= limit


class Sandbox:
    """Runs the runner on a submission, sandboxed unless ``enabled`` is False."""

    def __init__(self, enabled=True, limits=Limits()):
        self.enabled, self.limits = enabled, limits

    def run(self, request, submission, folder, time_limit, pass_fds=(), talk=None):
        """Run the runner with ``request`` (a dict) on ``submission`` (a folder,
        copied fresh for this run by the caller); its files go into ``folder``.
        Never raises for what the submission does.

        :param pass_fds: more of the grader's file descriptors (pipe ends) the
            runner inherits, with the same numbers.
        :param talk: called here (no arguments) once the runner has started,
            while the time limit holds: at the limit the run is killed, its
            pipes break, and ``talk`` must return then (EOF, BrokenPipeError).
        """
        folder.mkdir(parents=True)
        uid = fresh_uid() if self.enabled and os.geteuid() == 0 else None
        record_path, info_path, status_path = (folder / "record", folder / "info",
                                               folder / "status")
        request = dict(request, limits={
            "memory": self.limits.memory, "cpu": int(time_limit) + 1,
            "file_size": self.limits.file_size, "processes": self.limits.processes},
            uid=uid)
        if self.enabled:
            request.update(submission=SUBMISSION, figures=f"{TMP}/figures",
                           workdir=TMP)
        else:
            (folder / "work").mkdir()
            request.update(submission=str(submission), figures=str(folder / "figures"),
                           workdir=str(folder / "work"))
        outcome = Outcome(uid=uid)
        with open(record_path, "wb") as record, open(folder / "stdout", "wb") as out, \
                open(folder / "stderr", "wb") as err, open(info_path, "wb") as info, \
                open(status_path, "wb") as status:
            request["record_fd"] = record.fileno()
            (folder / "request.json").write_text(json.dumps(request))
            if self.enabled:
                command = bwrap_command(self.limits, submission, folder / "request.json",
                                        info.fileno(), status.fileno())
                environment = {"PATH": "/usr/bin:/bin"}
                cwd = "/"
            else:
                command = [sys.executable, "-I", "-B", str(RUNNER),
                           str(folder / "request.json")]
                environment = dict(ENVIRONMENT, HOME=str(folder / "work"),
                                   MPLCONFIGDIR=str(folder / "work" / "matplotlib"))
                cwd = folder / "work"
            start = time.monotonic()
            outcome.started = time.time()
            try:
                process = subprocess.Popen(
                    command, cwd=cwd, env=environment, stdin=subprocess.DEVNULL,
                    stdout=out, stderr=err, start_new_session=True,
                    pass_fds=(record.fileno(), info.fileno(), status.fileno(),
                              *pass_fds))
            except OSError as error:
                outcome.start_error = f"the grader could not start the run ({error})"
                return outcome
            # Hold the run's PID namespace open: while it is held, its inode
            # names this run's processes only (a freed one is reused).
            held = self._hold_namespace(process, info_path, start + time_limit)
            talking = self._talk(talk, start + time_limit)
            try:
                try:
                    process.wait(timeout=max(0.0, start + time_limit - time.monotonic()))
                except subprocess.TimeoutExpired:
                    outcome.timed_out = True
                    outcome.processes_at_end = self._count(process, held, uid)
                    self._kill(process)
                outcome.seconds = time.monotonic() - start
                outcome.exit_code = self._exit_code(process, status_path)
                if held is not None:
                    outcome.namespace = held[2]
                    outcome.leftover = kill_all(namespace=held[1:])
                elif not self.enabled:
                    outcome.leftover = kill_all(settle=0.0, group=process.pid)
                if uid is not None:
                    outcome.leftover += kill_all(settle=0.0, uid=uid)
            finally:
                if held is not None:
                    os.close(held[0])
                if talking is not None:
                    talking.join(30)   # its pipes are broken now: it ends at once
        limit = self.limits.file_size
        outcome.stdout, cut_out = read_capped(folder / "stdout", limit)
        outcome.stderr, cut_err = read_capped(folder / "stderr", limit)
        outcome.output_cut = cut_out or cut_err
        text, _ = read_capped(record_path, limit)
        for line in text.splitlines():
            try:
                outcome.records.append(json.loads(line))
            except ValueError:
                outcome.malformed += 1
        return outcome

    def _hold_namespace(self, process, info_path, deadline):
        """(fd, device, inode) of the run's PID namespace, held open; None
        without the sandbox, or if the run ended before bwrap told its pid."""
        if not self.enabled:
            return None
        while time.monotonic() < deadline and process.poll() is None:
            try:
                child = int(json.loads(info_path.read_text())["child-pid"])
            except (OSError, ValueError, KeyError, TypeError):
                time.sleep(0.01)
                continue
            try:
                fd = os.open(f"/proc/{child}/ns/pid", os.O_RDONLY)
            except OSError:
                return None    # it has ended: so has its namespace
            found = os.fstat(fd)
            return fd, found.st_dev, found.st_ino
        return None

    @staticmethod
    def _talk(talk, deadline):
        """``talk()`` in a thread of its own, waited for until the deadline;
        the thread, or None. If it still talks then, the time limit kills
        the run below, which breaks its pipes, and it is waited for again."""
        if talk is None:
            return None
        thread = threading.Thread(target=talk, daemon=True)
        thread.start()
        thread.join(max(0.0, deadline - time.monotonic()))
        return thread

    @staticmethod
    def _count(process, held, uid):
        """The run's processes when the time limit stops it (its init left out)."""
        if held is not None:
            return max(0, len(processes_in(namespace=held[1:])) - 1)
        if uid is not None:
            return len(processes_in(uid=uid))
        return len(processes_in(group=process.pid))

    @staticmethod
    def _kill(process):
        try:
            os.killpg(process.pid, signal.SIGKILL)   # bwrap (or the runner) and its group
        except OSError:
            pass   # it ended just now
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass

    @staticmethod
    def _exit_code(process, status_path):
        """The runner's exit status: 128 + N when signal N ended it."""
        try:
            for line in status_path.read_text().splitlines():
                status = json.loads(line)
                if "exit-code" in status:
                    return int(status["exit-code"])
        except (OSError, ValueError):
            pass
        code = process.returncode
        if code is None:
            return None
        return 128 - code if code < 0 else code
