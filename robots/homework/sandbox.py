"""Where a submission runs: isolated as far as the machine allows, with limits.

At start the grader finds out what this machine allows (:func:`detect`) and
uses the strongest of these isolations (``Sandbox.mode``, and
``Sandbox.description``, the sentence every report carries):

``bubblewrap``
    Debian's ``bwrap``: its own mount, PID, network, IPC and UTS namespaces,
    in which only ``/usr``, the Python interpreter, the homework's packages
    (see below), a read-only fresh copy of the submission at
    ``/submission`` and the runner at ``/grader`` exist; a private ``/tmp``
    of limited size, a private ``/proc`` and a minimal ``/dev``; no network.
    As root the runner then becomes a fresh unprivileged uid of its own, one
    per run (root's processes escape RLIMIT_NPROC); as another user bwrap
    adds a user namespace.
``bubblewrap-rootless``
    The same inside a rootless container (a user namespace whose root is
    mapped, and which forbids ``setgroups``, or with no ``CAP_SYS_ADMIN``):
    bwrap in a user namespace of its own, and none of the calls the
    container forbids. Where the grader may still change uid, bwrap itself
    runs as the run's fresh uid, so that the process limit holds.
``unprivileged-user``
    Where no namespace can be made (Docker without ``CAP_SYS_ADMIN``, as on
    Gradescope): the runner runs as a fresh unprivileged uid and gid, no
    supplementary groups, from a private folder of its own (the submission's
    copy readable, not writable, by it); the grader's files and the results
    are out of its reach by ownership and mode. Every process of that uid is
    killed after the run (``kill(-1)`` as that uid, then checked), its files
    in the shared temporary folders removed, and only then is anything read.
    Not isolated: the network, and whatever on the machine is readable by
    every user.
``none``
    ``--no-sandbox`` only, asked for explicitly and warned about in every
    report: a plain subprocess in its own session, the same limits.

In every mode the runner sets the limits (memory, CPU time, file size,
processes) on itself before it imports anything of the submission; output
goes to files capped by the file-size limit; every wait has a timeout.

The submission sees only the homework's packages (``manifest.PACKAGES`` and
what they need), the ones the Gradescope bundle installs: its Python is a
view of the grader's environment (:func:`python_view`), a virtual
environment whose site-packages holds those distributions only (in bwrap
the rest of the environment is not even mounted).

``Sandbox.run`` takes ``pass_fds`` (pipe ends the runner inherits, same
numbers, in every mode) and ``talk`` (called in the grader's process right
after the runner started, while the time limit is enforced; the caller
closes its copies of the runner's ends, e.g. first thing in ``talk``).
"""
import atexit
import importlib.metadata
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from itertools import count
from pathlib import Path

from . import manifest

HERE = Path(__file__).resolve().parent
RUNNER, MANIFEST = HERE / "runner.py", HERE / "manifest.py"
#: Which bwrap to run; tests point it elsewhere to see the grader without one.
BWRAP = os.environ.get("DQ8_BWRAP") or shutil.which("bwrap") or "/usr/bin/bwrap"
INSTALL = ("install Debian's bubblewrap (as root: apt-get install bubblewrap), or run "
           "the grader as root (it then runs each submission as a user of its own), "
           "or grade without a sandbox with --no-sandbox")
#: The warning every report of an unsandboxed grading carries.
NO_SANDBOX_WARNING = (
    "WARNING: graded WITHOUT the sandbox (--no-sandbox): the submission ran with "
    "the grader's permissions; it could read the reference solution, the network "
    "and other files, and leave processes running. Grade untrusted code with the "
    "sandbox.")

#: Where things are inside the sandbox (PYTHON: the view of the grader's Python).
SUBMISSION, GRADER, TMP, PYTHON = "/submission", "/grader", "/tmp", "/python"
#: The temporary folders every user may write to: a run's files there are
#: removed after it, in the modes without a mount namespace.
SHARED_TMP = ("/tmp", "/var/tmp", "/dev/shm")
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
    """A uid (and gid) no account and no other run has: one per run."""
    return UID_BASE + (os.getpid() % 100_000) * 1000 + next(_uids) % 1000


class SandboxError(RuntimeError):
    """The grader's own environment cannot give the submission its Python."""


# ---------------------------------------------- the submission's Python --

def _key(name):
    return re.sub(r"[-_.]+", "-", name).lower()


def _needs(distribution):
    """The names of the distributions ``distribution`` needs (no extras)."""
    from packaging.markers import Marker   # matplotlib's own dependency

    names = []
    for line in distribution.requires or ():
        requirement, _, marker = line.partition(";")
        if marker.strip() and not Marker(marker).evaluate({"extra": ""}):
            continue
        names.append(re.match(r"\s*([A-Za-z0-9_.-]+)", requirement)[1])
    return names


def distributions(names):
    """The installed distributions of ``names`` and all they need, by key."""
    found, todo = {}, list(names)
    while todo:
        name = todo.pop()
        if _key(name) in found:
            continue
        try:
            distribution = importlib.metadata.distribution(name)
        except importlib.metadata.PackageNotFoundError:
            raise SandboxError(
                f"the homework's package {name} is not installed in the grader's "
                f"Python ({sys.prefix}): install the course's requirements.txt") from None
        found[_key(name)] = distribution
        todo += _needs(distribution)
    return found


def site_entries(names):
    """The top-level files and folders of site-packages that make up
    ``names`` and what they need (no .pth file: those run code at start)."""
    entries = set()
    for distribution in distributions(names).values():
        for file in distribution.files or ():
            top = file.parts[0]
            if top in ("..", "__pycache__") or top.endswith(".pth"):
                continue
            entries.add(Path(distribution.locate_file(top)).absolute())
    return sorted(entries)


@dataclass(frozen=True)
class PythonView:
    """A virtual environment of symbolic links: the interpreter, and in its
    site-packages only the homework's packages (``manifest.PACKAGES``)."""

    folder: Path        #: the view (pyvenv.cfg, bin/python, lib/pythonX.Y/site-packages)
    executable: Path    #: the interpreter bin/python points to
    prefix: Path        #: that interpreter's installation (its standard library)
    entries: tuple      #: the real site-packages entries the view links to


_views, _views_lock = {}, threading.Lock()


def python_view(executable=None):
    """The view on ``executable`` (default: the grader's base interpreter),
    made once per grader process, readable by every user."""
    executable = Path(executable or getattr(sys, "_base_executable", sys.executable))
    with _views_lock:
        if executable not in _views:
            _views[executable] = _make_view(executable)
        return _views[executable]


def _make_view(executable):
    folder = Path(tempfile.mkdtemp(prefix="dq8-python-"))
    atexit.register(shutil.rmtree, folder, True)
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    site = folder / "lib" / f"python{version}" / "site-packages"
    site.mkdir(parents=True)
    (folder / "bin").mkdir()
    (folder / "bin" / "python").symlink_to(executable)
    (folder / "pyvenv.cfg").write_text(
        f"home = {executable.parent}\ninclude-system-site-packages = false\n"
        f"version = {version}\n")
    entries = tuple(site_entries(manifest.PACKAGES))
    for entry in entries:
        (site / entry.name).symlink_to(entry)
    for path in (folder, *folder.rglob("*")):
        if path.is_dir() and not path.is_symlink():
            path.chmod(0o755)
    return PythonView(folder, executable, executable.resolve().parent.parent, entries)


def reachable_by_all(path):
    """Whether every user may reach ``path`` (x on each folder above) and read it."""
    path = Path(path).resolve()
    try:
        if any(not parent.stat().st_mode & 0o001 for parent in path.parents):
            return False
        return bool(path.stat().st_mode & 0o004)
    except OSError:
        return False


def interpreter_for_all():
    """An interpreter of the grader's Python version that any uid can run:
    the grader's own if every user can reach it, else the system's."""
    own = Path(getattr(sys, "_base_executable", sys.executable))
    system = Path(f"/usr/bin/python{sys.version_info.major}.{sys.version_info.minor}")
    for candidate in (own, system):
        if reachable_by_all(candidate):
            return candidate
    return own     # the probe then says why it cannot run


def python_roots(view=None):
    """The folders outside /usr that the submission's Python needs: the
    interpreter's installation and the folders holding its packages."""
    view = view or python_view()
    roots = []
    for path in (view.prefix, *(entry.parent for entry in view.entries)):
        path = Path(path).resolve()
        if path != Path("/usr") and not path.is_relative_to("/usr") and path not in roots:
            roots.append(path)
    return roots


# -------------------------------------------------------------- bwrap ----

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


def python_binds(view):
    """The submission's Python in bwrap: the interpreter's installation, each
    of the homework's packages at its own path (nothing else of the
    environment), and the view at /python."""
    entries = [entry for entry in view.entries if not entry.is_relative_to("/usr")]
    binds = folders_for([*python_roots(view), *entries, PYTHON])
    prefix = view.prefix
    if not prefix.is_relative_to("/usr"):
        binds += ["--ro-bind", str(prefix), str(prefix)]
    for entry in entries:
        binds += ["--ro-bind", str(entry), str(entry)]
    return binds + ["--ro-bind", str(view.folder), PYTHON]


def bwrap_command(limits, view, files, info_fd, status_fd, user_namespace, program):
    """The bwrap command of a run: ``files`` maps /grader/runner.py,
    /grader/manifest.py, /grader/request.json and /submission to the
    grader's copies; ``program``: the arguments after /python/bin/python."""
    command = [BWRAP, "--die-with-parent", "--new-session",
               "--unshare-pid", "--unshare-net", "--unshare-ipc", "--unshare-uts",
               "--unshare-cgroup-try"]
    if user_namespace:
        command += ["--unshare-user", "--disable-userns"]
    command += system_binds()
    command += ["--proc", "/proc", "--dev", "/dev",
                "--perms", "1777", "--size", str(limits.tmp_size), "--tmpfs", TMP]
    command += python_binds(view)
    command += folders_for(files)
    for destination, source in files.items():
        command += ["--ro-bind", str(source), destination]
    command += ["--chdir", TMP, "--clearenv"]
    for name, value in ENVIRONMENT.items():
        command += ["--setenv", name, value]
    if info_fd is not None:
        command += ["--info-fd", str(info_fd), "--json-status-fd", str(status_fd)]
    return command + ["--", f"{PYTHON}/bin/python", "-I", "-B", *program]


# ------------------------------------------------ what the machine allows --

DESCRIPTIONS = {
    "bubblewrap": (
        "bubblewrap sandbox: its own mount, PID, network and IPC namespaces, only the "
        "submission and the homework's packages visible, a fresh unprivileged uid for "
        "each run; memory, CPU, file-size and process limits"),
    "bubblewrap-rootless": (
        "bubblewrap sandbox in a user namespace (a rootless container): its own "
        "mount, PID, network and IPC namespaces, only the submission and the "
        "homework's packages visible; memory, CPU, file-size and process limits"),
    "unprivileged-user": (
        "no namespaces on this machine: each run as a fresh unprivileged user without "
        "groups, which cannot reach the results or the grader's files, every process "
        "of it killed before results are written; memory, CPU, file-size and process "
        "limits; the network is NOT isolated"),
    "none": "no isolation (--no-sandbox): the submission ran with the grader's permissions",
}


@dataclass(frozen=True)
class Isolation:
    """What the machine allows: the mode, its sentence, and how runs start."""

    mode: str                  #: a key of DESCRIPTIONS
    description: str           #: one sentence for every report
    as_uid: bool = False       #: the run is started as a fresh uid (not made one inside)
    tried: tuple = ()          #: the stronger modes that failed here, and why


NO_SANDBOX = Isolation("none", DESCRIPTIONS["none"])

_detected, _detect_lock = {}, threading.Lock()


def detect():
    """The strongest isolation this machine allows (found once per process)."""
    with _detect_lock:
        if "isolation" not in _detected:
            _detected["isolation"] = _detect()
        return _detected["isolation"]


def probe():
    """None if submissions can be isolated here, else why not."""
    isolation = detect()
    return None if isolation.mode != "none" else isolation.description


_PROBE_CODE = "import numpy, os\nif {uid}:\n    os.setgroups([]); os.setgid({uid}); os.setuid({uid})\n"


def _detect():
    tried = []
    root = os.geteuid() == 0
    if not os.access(BWRAP, os.X_OK):
        tried.append(f"no bubblewrap at {BWRAP}")
    elif not root:
        why = _probe_bwrap(user_namespace=True)
        if why is None:
            return Isolation("bubblewrap", DESCRIPTIONS["bubblewrap"])
        tried.append(f"bubblewrap: {why}")
    else:
        why = _probe_bwrap(user_namespace=False, drop=True)
        if why is None:
            return Isolation("bubblewrap", DESCRIPTIONS["bubblewrap"])
        tried.append(f"bubblewrap as root: {why}")
        as_uid = _probe_uid() is None
        why = _probe_bwrap(user_namespace=True, as_uid=as_uid)
        if why is None:
            description = DESCRIPTIONS["bubblewrap-rootless"] + (
                ", bwrap itself started as a fresh unprivileged uid for each run" if as_uid
                else "; the process limit holds only if the container's root is an "
                     "unprivileged user of the host")
            return Isolation("bubblewrap-rootless", description, as_uid, tuple(tried))
        tried.append(f"bubblewrap in a user namespace: {why}")
    if root:
        why = _probe_uid()
        if why is None:
            return Isolation("unprivileged-user", DESCRIPTIONS["unprivileged-user"], True,
                             tuple(tried))
        tried.append(f"a fresh unprivileged user: {why}")
    else:
        tried.append("not root, so it cannot run submissions as a user of their own")
    return Isolation("none", "no isolation is possible here (" + "; ".join(tried) + ")",
                     tried=tuple(tried))


def _last_line(result):
    return (result.stderr.strip().splitlines() or ["no message"])[-1][:200]


def _as_uid(uid):
    """Popen's arguments that start a process as ``uid``, with no groups."""
    return {"user": uid, "group": uid, "extra_groups": []}


def _probe_bwrap(user_namespace, drop=False, as_uid=False):
    view = python_view(interpreter_for_all() if as_uid else None)
    uid = fresh_uid()
    code = _PROBE_CODE.format(uid=uid if drop else 0)
    command = bwrap_command(Limits(), view, {}, None, None, user_namespace, ["-c", code])
    try:
        result = subprocess.run(command, capture_output=True, text=True, timeout=60,
                                stdin=subprocess.DEVNULL, cwd="/",
                                **(_as_uid(uid) if as_uid else {}))
    except (OSError, subprocess.SubprocessError) as error:
        return f"it did not run ({error})"
    if result.returncode != 0:
        return f"it cannot create its sandbox here ({_last_line(result)})"
    return None


def _probe_uid():
    """None if a fresh uid can run the submission's Python here, else why not."""
    try:
        view = python_view(interpreter_for_all())
        result = subprocess.run([str(view.folder / "bin" / "python"), "-I", "-c",
                                 "import numpy"], capture_output=True, text=True,
                                timeout=60, stdin=subprocess.DEVNULL, cwd="/",
                                env={"PATH": "/usr/bin:/bin"}, **_as_uid(fresh_uid()))
    except OSError as error:
        return f"it cannot start a process as another uid ({error.strerror})"
    except (subprocess.SubprocessError, SandboxError) as error:
        return f"it did not run ({error})"
    if result.returncode != 0:
        return f"its Python did not start as another uid ({_last_line(result)})"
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


def kill_uid(uid, grace=5.0):
    """Kill every process of ``uid``: ``kill(-1, SIGKILL)`` sent as that uid
    reaches all of them at once (a process forking meanwhile included),
    repeated until none is left. Returns how many there were."""
    found = processes_in(uid=uid)
    left = len(found)
    deadline = time.monotonic() + grace
    while found and time.monotonic() < deadline:
        try:
            subprocess.run(["/bin/sh", "-c", "kill -9 -1 2>/dev/null; exit 0"], cwd="/",
                           env={"PATH": "/usr/bin:/bin"}, stdin=subprocess.DEVNULL,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           timeout=10, **_as_uid(uid))
        except (OSError, subprocess.SubprocessError):
            pass
        time.sleep(0.02)
        found = processes_in(uid=uid)
    return left


def remove_files_of(uid, places=SHARED_TMP):
    """Remove what ``uid`` left in the folders every user may write to."""
    for place in places:
        try:
            entries = list(os.scandir(place))
        except OSError:
            continue
        for entry in entries:
            try:
                if entry.stat(follow_symlinks=False).st_uid != uid:
                    continue
                if entry.is_dir(follow_symlinks=False):
                    shutil.rmtree(entry.path, ignore_errors=True)
                else:
                    os.unlink(entry.path)
            except OSError:
                pass


class UserBox:
    """The private folder of a run started as a fresh uid: the runner, the
    manifest, the request and the submission's copy are root's and readable
    by the run's group only (so not writable by it, nor readable by another
    run); its work folder is its own. Nothing of the grader's is reachable
    from here."""

    def __init__(self, uid, submission):
        self.uid = uid
        self.root = Path(tempfile.mkdtemp(prefix="dq8-run-"))
        self.submission = self.root / "submission"
        self.grader = self.root / "grader"
        self.work = self.root / "work"
        shutil.copytree(submission, self.submission, symlinks=True)
        self.grader.mkdir()
        for source in (RUNNER, MANIFEST):
            shutil.copyfile(source, self.grader / source.name)
        self.request = self.grader / "request.json"
        self.request.write_text("{}")
        for path in (self.root, *self.root.rglob("*")):
            if not path.is_symlink():
                os.chown(path, 0, uid)
                path.chmod(0o750 if path.is_dir() else 0o640)
        self.work.mkdir(mode=0o700)
        os.chown(self.work, uid, uid)

    def remove(self):
        shutil.rmtree(self.root, ignore_errors=True)


class Sandbox:
    """Runs the runner on a submission, isolated as :func:`detect` found
    possible, or not at all if ``enabled`` is False (``--no-sandbox``)."""

    def __init__(self, enabled=True, limits=Limits(), isolation=None):
        self.enabled, self.limits = enabled, limits
        self.isolation = (isolation or detect()) if enabled else NO_SANDBOX

    @property
    def mode(self):
        return self.isolation.mode

    @property
    def description(self):
        return self.isolation.description

    def run(self, request, submission, folder, time_limit, pass_fds=(), talk=None):
        """Run the runner with ``request`` (a dict) on ``submission`` (a folder,
        copied fresh for this run by the caller); its files go into ``folder``.

        ``pass_fds``: descriptors the runner inherits, with the same numbers.
        ``talk``: called once the runner has started, while the time limit
        still holds (past it the run is killed, so its pipes break). Returns
        after every process of the run is dead. Never raises for what the
        submission does."""
        folder.mkdir(parents=True)
        mode, isolation = self.mode, self.isolation
        if self.enabled and mode == "none":
            return Outcome(start_error=f"the grader cannot isolate the submission here: "
                                       f"{isolation.description}")
        bwrap = mode in ("bubblewrap", "bubblewrap-rootless")
        # As root in bubblewrap, the runner makes itself a fresh uid; in the
        # other modes that can, the run is started as one.
        inside = mode == "bubblewrap" and os.geteuid() == 0
        uid = fresh_uid() if inside or isolation.as_uid else None
        request = dict(request, limits={
            "memory": self.limits.memory, "cpu": int(time_limit) + 1,
            "file_size": self.limits.file_size, "processes": self.limits.processes},
            uid=uid if inside else None)
        outcome = Outcome(uid=uid)
        box = None
        try:
            if isolation.as_uid:
                box = UserBox(uid, submission)
            view = python_view(interpreter_for_all() if isolation.as_uid else None)
            return self._run(request, submission, folder, time_limit, pass_fds, talk,
                             outcome, box, view, bwrap)
        except SandboxError as error:
            outcome.start_error = str(error)
            return outcome
        finally:
            if box is not None:
                box.remove()

    def _run(self, request, submission, folder, time_limit, pass_fds, talk, outcome,
             box, view, bwrap):
        uid, mode = outcome.uid, self.mode
        record_path, info_path, status_path = (folder / "record", folder / "info",
                                               folder / "status")
        if bwrap:
            request.update(submission=SUBMISSION, figures=f"{TMP}/figures", workdir=TMP)
        elif box is not None:
            request.update(submission=str(box.submission), figures=str(box.work / "figures"),
                           workdir=str(box.work))
        else:
            (folder / "work").mkdir()
            request.update(submission=str(submission), figures=str(folder / "figures"),
                           workdir=str(folder / "work"))
        with open(record_path, "wb") as record, open(folder / "stdout", "wb") as out, \
                open(folder / "stderr", "wb") as err, open(info_path, "wb") as info, \
                open(status_path, "wb") as status:
            request["record_fd"] = record.fileno()
            (folder / "request.json").write_text(json.dumps(request))
            if box is not None:
                box.request.write_text(json.dumps(request))
            python = [str(view.folder / "bin" / "python"), "-I", "-B"]
            if bwrap:
                files = {f"{GRADER}/runner.py": RUNNER, f"{GRADER}/manifest.py": MANIFEST,
                         f"{GRADER}/request.json": folder / "request.json",
                         SUBMISSION: submission}
                if box is not None:
                    files = {f"{GRADER}/runner.py": box.grader / "runner.py",
                             f"{GRADER}/manifest.py": box.grader / "manifest.py",
                             f"{GRADER}/request.json": box.request,
                             SUBMISSION: box.submission}
                command = bwrap_command(
                    self.limits, view, files, info.fileno(), status.fileno(),
                    user_namespace=mode == "bubblewrap-rootless" or os.geteuid() != 0,
                    program=[f"{GRADER}/runner.py", f"{GRADER}/request.json"])
                environment, cwd = {"PATH": "/usr/bin:/bin"}, "/"
            elif box is not None:
                command = python + [str(box.grader / "runner.py"), str(box.request)]
                environment = dict(ENVIRONMENT, HOME=str(box.work),
                                   MPLCONFIGDIR=str(box.work / "matplotlib"))
                cwd = box.work
            else:
                command = python + [str(RUNNER), str(folder / "request.json")]
                environment = dict(ENVIRONMENT, HOME=str(folder / "work"),
                                   MPLCONFIGDIR=str(folder / "work" / "matplotlib"))
                cwd = folder / "work"
            start = time.monotonic()
            deadline = start + time_limit
            outcome.started = time.time()
            try:
                process = subprocess.Popen(
                    command, cwd=cwd, env=environment, stdin=subprocess.DEVNULL,
                    stdout=out, stderr=err, start_new_session=True,
                    pass_fds=(record.fileno(), info.fileno(), status.fileno(), *pass_fds),
                    **(_as_uid(uid) if box is not None else {}))
            except OSError as error:
                outcome.start_error = f"the grader could not start the run ({error})"
                return outcome
            # Hold the run's PID namespace open: while it is held, its inode
            # names this run's processes only (a freed one is reused).
            held = self._hold_namespace(process, info_path, deadline) if bwrap else None
            stop = threading.Lock()

            def time_is_up():
                with stop:
                    if process.poll() is None and not outcome.timed_out:
                        outcome.timed_out = True
                        outcome.processes_at_end = self._count(process, held, uid)
                        self._kill(process, uid if box is not None else None)

            watchdog = threading.Timer(max(0.0, deadline - time.monotonic()), time_is_up)
            watchdog.daemon = True
            watchdog.start()
            try:
                if talk is not None:
                    talk()
                process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                time_is_up()
            finally:
                watchdog.cancel()
                with stop:
                    pass    # a kill under way has finished
                if process.poll() is None:       # talk raised: end the run
                    self._kill(process, uid if box is not None else None)
                outcome.seconds = time.monotonic() - start
                outcome.exit_code = self._exit_code(process, status_path)
                try:
                    if held is not None:
                        outcome.namespace = held[2]
                        outcome.leftover = kill_all(namespace=held[1:])
                    elif not self.enabled:
                        outcome.leftover = kill_all(settle=0.0, group=process.pid)
                    if uid is not None:
                        outcome.leftover += kill_uid(uid)
                        if not bwrap:
                            remove_files_of(uid)
                finally:
                    if held is not None:
                        os.close(held[0])
        limit = self.limits.file_size
        outcome.stdout, cut_out = read_capped(folder / "stdout", limit)
        outcome.stderr, cut_err = read_capped(folder / "stderr", limit)
        outcome.output_cut = cut_out or cut_err
        text, _ = read_capped(record_path, limit)
        if box is not None:      # the run's private folder is no one's business
            outcome.stdout, outcome.stderr, text = (
                part.replace(str(box.submission), SUBMISSION)
                for part in (outcome.stdout, outcome.stderr, text))
        for line in text.splitlines():
            try:
                outcome.records.append(json.loads(line))
            except ValueError:
                outcome.malformed += 1
        return outcome

    @staticmethod
    def _hold_namespace(process, info_path, deadline):
        """(fd, device, inode) of the run's PID namespace, held open; None
        if the run ended before bwrap told its pid."""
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
    def _count(process, held, uid):
        """The run's processes when the time limit stops it (its init left out)."""
        if held is not None:
            return max(0, len(processes_in(namespace=held[1:])) - 1)
        if uid is not None:
            return len(processes_in(uid=uid))
        return len(processes_in(group=process.pid))

    @staticmethod
    def _kill(process, uid=None):
        try:
            os.killpg(process.pid, signal.SIGKILL)   # bwrap (or the runner) and its group
        except OSError:
            pass   # it ended just now
        if uid is not None:
            kill_uid(uid)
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
