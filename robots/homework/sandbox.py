"""Where a submission runs: isolated as far as the machine allows, with limits.

At start the grader finds out what this machine allows (:func:`detect`) and
uses the strongest of these isolations (``Sandbox.mode``, and
``Sandbox.description``, the sentence every report carries):

``bubblewrap``
    Debian's ``bwrap``: its own mount, PID, network, IPC and UTS namespaces,
    in which only ``/usr``, the Python interpreter, the homework's packages
    (see below), a read-only fresh copy of the submission at
    ``/submission`` and the runner at ``/grader`` exist; a private ``/tmp``
    of the disk budget's size, the only place it can write; a private
    ``/proc`` and a minimal, read-only ``/dev`` (no ``/dev/shm``); no network.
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
    are out of its reach by ownership and mode. Every place on the machine
    every user may write to (found by a search, :func:`writable_places`)
    is closed to that uid while it runs (an ACL entry); what it writes in
    its own folder is watched and the run stopped at the disk budget
    (:class:`Budget`). Every process of that uid is killed after the run
    (``kill(-1)`` as that uid, then checked), everything it owns in those
    places and its System V IPC objects removed, and only then is anything
    read. Not isolated: the network, and whatever on the machine is
    readable by every user (the class folder and the reports must not be:
    :func:`open_folders_problem`).
``none``
    ``--no-sandbox`` only, asked for explicitly and warned about in every
    report: a plain subprocess in its own session, the same limits.

In every mode the runner sets the limits (memory, CPU time, file size,
processes, no POSIX message queue) on itself before it imports anything of
the submission; output goes to files capped by the file-size limit; every
wait has a timeout. What a run may write in all is the disk budget
(``Limits.disk``), in both bubblewrap modes and as an unprivileged user.

The submission sees only the homework's packages (``manifest.PACKAGES`` and
what they need), the ones the Gradescope bundle installs: its Python is a
view of the grader's environment (:func:`python_view`), a virtual
environment whose site-packages holds those distributions only (in bwrap
the rest of the environment is not even mounted). Where the run's uid could
not read a part of the grader's Python where it is (a checkout in a private
home, ``chmod -R o=``), the view holds a copy of it.

``Sandbox.run`` takes ``pass_fds`` (pipe ends the runner inherits, same
numbers, in every mode) and ``talk`` (called in the grader's process right
after the runner started, while the time limit is enforced; the caller
closes its copies of the runner's ends, e.g. first thing in ``talk``).
"""
import atexit
import contextlib
import ctypes
import errno
import fcntl
import functools
import importlib.metadata
import json
import os
import re
import select
import shlex
import shutil
import signal
import stat
import struct
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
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
#: The first of the unprivileged uids the runs take as root, one per run.
UID_BASE = 2_000_000_000


@dataclass(frozen=True)
class Limits:
    """What one run may use (each process, and the run as a whole)."""

    memory: int = 1 << 30        #: address space of each process [bytes]
    processes: int = 8           #: processes and threads at the same time
    file_size: int = 16 << 20    #: any file written, the output included [bytes]
    disk: int = 64 << 20         #: all the run writes: its /tmp, its folders [bytes]
    files: int = 10_000          #: files and folders it may have at a time

    def words(self, which, cpu=None):
        """The limit ``which`` in human words (``cpu``: the CPU-time limit [s])."""
        if which == "memory":
            return f"the memory limit ({self.memory / 2 ** 30:g} GiB a process)"
        if which == "processes":
            return f"the process limit ({self.processes} processes and threads at a time)"
        if which == "file_size":
            return f"the file-size limit ({self.file_size / 2 ** 20:g} MiB a file, output included)"
        if which == "disk":
            return f"the disk budget ({self.disk / 2 ** 20:g} MiB written in all, its files together)"
        if which == "files":
            return f"the file-count budget ({self.files} files and folders in all)"
        return f"the CPU-time limit ({cpu:g} s)"


@dataclass
class Outcome:
    """What one run left behind."""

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
    stopped_at: str = None       #: the budget that stopped it ("disk", "files"), if one did
    written: int = 0             #: what it had written at the Budget's last look [bytes]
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
    """A virtual environment that holds, in its site-packages, only the
    homework's packages (``manifest.PACKAGES``): links to the grader's own
    files, or copies of those the run's user could not read (see
    :func:`python_view`)."""

    folder: Path        #: the view (pyvenv.cfg, bin/python, lib/pythonX.Y/site-packages)
    executable: Path    #: the interpreter bin/python points to
    prefix: Path        #: that interpreter's installation (its standard library)
    entries: tuple      #: the real site-packages entries the view links to
    copied: tuple = ()  #: the names of the entries copied into the view instead
    environment: tuple = ()   #: (name, value) the run's environment needs for it
    copied_bytes: int = 0     #: what was copied [bytes]
    linked_bytes: int = 0     #: what was hard-linked instead (no data copied) [bytes]
    seconds: float = 0.0      #: what making the view took [s]


#: Who runs the view: the grader's own user ("own"), a fresh uid inside
#: bubblewrap, which mounts each of the view's folders where it belongs
#: ("files": every file must be readable by every user), or a fresh uid
#: with no mount of its own ("reach": every file readable by every user and
#: every folder above it passable).
VIEW_NEEDS = ("own", "files", "reach")

#: What a run never needs of an interpreter's standard library: left out
#: of its copy (the test suite alone is 123 MB of pyenv's 3.11).
UNNEEDED = ("site-packages", "dist-packages", "test", "idlelib", "tkinter", "turtledemo",
            "ensurepip", "lib2to3", "__phello__")

_views, _views_lock = {}, threading.Lock()


def python_view(need="own"):
    """The view on the grader's base interpreter that a run of ``need``
    (see VIEW_NEEDS) can use, made once per grader process: where the run's
    user could not read a part of the grader's Python (a checkout under a
    0700 home, ``chmod -R o=``, pyenv under root's home), that part is
    copied (hard links where the file itself is readable) into a folder
    every user may read. Raises SandboxError if that cannot be done."""
    if need not in VIEW_NEEDS:
        raise ValueError(f"need is one of {VIEW_NEEDS}, not {need!r}")
    executable = Path(getattr(sys, "_base_executable", sys.executable))
    with _views_lock:
        if (executable, need) not in _views:
            _views[executable, need] = _make_view(executable, need)
        return _views[executable, need]


def passable_by_all(path):
    """Whether every user may pass through each folder above ``path``."""
    try:
        return all(parent.stat().st_mode & 0o001 for parent in Path(path).parents)
    except OSError:
        return False


def readable_by_all(path):
    """Whether every user may read ``path`` and, if it is a folder, all that
    is in it (links followed, as a run follows them)."""
    def readable(item, folder):
        try:
            mode = os.stat(item).st_mode
        except OSError:
            return False
        wanted = 0o005 if folder else 0o004
        return mode & wanted == wanted

    path = Path(path)
    if not readable(path, path.is_dir()):
        return False
    if path.is_dir():
        for top, folders, files in os.walk(path):
            for name in folders:
                if not readable(os.path.join(top, name), True):
                    return False
            for name in files:
                if not readable(os.path.join(top, name), False):
                    return False
    return True


def usable(path, need):
    """Whether a run of ``need`` can use ``path`` where it is."""
    if need == "own" or Path(path).is_relative_to("/usr"):
        return True
    return readable_by_all(path) and (need == "files" or passable_by_all(path))


def installation(executable):
    """(prefix, the parts of the interpreter's installation a run needs):
    the interpreter, its shared library, its standard library (without
    UNNEEDED)."""
    real = executable.resolve()
    prefix = real.parent.parent
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    stdlib = prefix / "lib" / version
    if not (stdlib / "os.py").is_file():
        raise SandboxError(f"the grader's Python ({real}) has no standard library at "
                           f"{stdlib}: use a Python installed in the usual layout")
    parts = [real, *sorted((prefix / "lib").glob(f"libpython{sys.version_info.major}*.so*"))]
    parts += [path for path in sorted(stdlib.iterdir())
              if path.name not in UNNEEDED and not path.name.startswith("config-")]
    return prefix, parts


class Copier:
    """Copies files into the view, a hard link for a file every user may
    read already (no data copied; where it cannot be made, a copy), else a
    copy readable by every user (never a change to the grader's own files)."""

    def __init__(self):
        self.copied = self.linked = 0

    def __call__(self, source, destination):
        info = os.stat(source)
        if info.st_mode & 0o004:
            try:
                os.link(source, destination)
                self.linked += info.st_size
                return destination
            except OSError:
                pass      # another file system, or links refused: copy it
        self.copied += info.st_size
        shutil.copyfile(source, destination)
        os.chmod(destination, 0o755 if info.st_mode & 0o111 else 0o644)
        return destination

    def place(self, source, destination):
        """``source`` (a file or a folder) at ``destination``."""
        destination.parent.mkdir(parents=True, exist_ok=True)
        if source.is_dir():
            shutil.copytree(source, destination, symlinks=True, copy_function=self)
        else:
            self(source, destination)


def _make_view(executable, need):
    started = time.monotonic()
    folder = Path(tempfile.mkdtemp(prefix="dq8-python-"))
    atexit.register(shutil.rmtree, folder, True)
    folder.chmod(0o755)
    if need == "reach" and not passable_by_all(folder / "bin"):
        raise SandboxError(
            f"the grader cannot prepare a Python every user can read: the temporary "
            f"folder {folder.parent} is closed to other users; run the grader with "
            f"TMPDIR set to a folder every user may pass through (e.g. TMPDIR=/var/tmp)")
    version = f"{sys.version_info.major}.{sys.version_info.minor}"
    site = folder / "lib" / f"python{version}" / "site-packages"
    site.mkdir(parents=True)
    (folder / "bin").mkdir()
    copier, environment = Copier(), ()
    prefix, parts = installation(executable) if need != "own" else (None, ())
    if not all(usable(part, need) for part in parts):
        # The interpreter's installation, copied: its shared library is found
        # by the path built into the interpreter unless LD_LIBRARY_PATH says.
        base = folder / "base"
        for part in parts:
            copier.place(part, base / part.relative_to(prefix))
        executable, prefix = base / executable.resolve().relative_to(prefix), base
        environment = (("LD_LIBRARY_PATH", str(base / "lib")),)
    (folder / "bin" / "python").symlink_to(executable)
    (folder / "pyvenv.cfg").write_text(
        f"home = {executable.parent}\ninclude-system-site-packages = false\n"
        f"version = {version}\n")
    entries, copied = [], []
    for entry in site_entries(manifest.PACKAGES):
        if usable(entry, need):
            (site / entry.name).symlink_to(entry)
            entries.append(entry)
        else:
            copier.place(entry, site / entry.name)
            copied.append(entry.name)
    for path in (folder, *folder.rglob("*")):
        if path.is_dir() and not path.is_symlink():
            path.chmod(0o755)
    return PythonView(folder, executable, executable.resolve().parent.parent, tuple(entries),
                      tuple(copied), environment, copier.copied, copier.linked,
                      time.monotonic() - started)


def grader_files():
    """(runner.py, manifest.py) where every user may read them, as a run in
    bubblewrap does after it became its fresh uid: the grader's own, or
    copies (made once per grader process) if the checkout is closed."""
    with _views_lock:
        if "grader" not in _views:
            if all(readable_by_all(path) for path in (RUNNER, MANIFEST)):
                _views["grader"] = RUNNER, MANIFEST
            else:
                folder = Path(tempfile.mkdtemp(prefix="dq8-grader-"))
                atexit.register(shutil.rmtree, folder, True)
                folder.chmod(0o755)
                for source in (RUNNER, MANIFEST):
                    shutil.copyfile(source, folder / source.name)
                    (folder / source.name).chmod(0o644)
                _views["grader"] = folder / RUNNER.name, folder / MANIFEST.name
        return _views["grader"]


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
    # /dev read-only: its /dev/shm would be a second place to write, in RAM
    # and beyond the disk budget (the devices themselves still work).
    command += ["--proc", "/proc", "--dev", "/dev", "--remount-ro", "/dev",
                "--perms", "1777", "--size", str(limits.disk), "--tmpfs", TMP]
    command += python_binds(view)
    command += folders_for(files)
    for destination, source in files.items():
        command += ["--ro-bind", str(source), destination]
    command += ["--chdir", TMP, "--clearenv"]
    for name, value in dict(ENVIRONMENT, **dict(view.environment)).items():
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

    @property
    def need(self):
        """What the runs' Python must allow (see VIEW_NEEDS)."""
        if self.as_uid:
            return "reach"
        if self.mode == "bubblewrap" and os.geteuid() == 0:
            return "files"      # the runner becomes a fresh uid inside
        return "own"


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


#: What a probe runs: as the runs do, it becomes the run's uid first, then
#: uses numpy (a folder it cannot read would import as an empty namespace).
_PROBE_CODE = ("import os\nif {uid}:\n    os.setgroups([]); os.setgid({uid}); os.setuid({uid})\n"
               "import numpy\nnumpy.zeros(1)\n")


def _chosen(mode, tried, as_uid=False, description=None):
    """The isolation ``mode``, its sentence saying why no stronger one (never
    a silent fall-back)."""
    description = description or DESCRIPTIONS[mode]
    if tried:
        description += " (stronger isolation failed here: " + "; ".join(tried) + ")"
    return Isolation(mode, description, as_uid, tuple(tried))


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
            return _chosen("bubblewrap-rootless", tried, as_uid, description)
        tried.append(f"bubblewrap in a user namespace: {why}")
    if root:
        why = _probe_uid()
        if why is None:
            return _chosen("unprivileged-user", tried, as_uid=True)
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
    try:
        view = python_view("reach" if as_uid else "files" if drop else "own")
    except SandboxError as error:
        return str(error)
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
        view = python_view("reach")
        result = subprocess.run([str(view.folder / "bin" / "python"), "-I", "-c",
                                 _PROBE_CODE.format(uid=0)], capture_output=True, text=True,
                                timeout=60, stdin=subprocess.DEVNULL, cwd="/",
                                env={"PATH": "/usr/bin:/bin", **dict(view.environment)},
                                **_as_uid(fresh_uid()))
    except SandboxError as error:
        return str(error)
    except OSError as error:
        if error.filename == str(view.folder / "bin" / "python"):
            return (f"another uid cannot start the runs' Python {error.filename} "
                    f"({error.strerror})")
        return f"it cannot start a process as another uid ({error.strerror})"
    except subprocess.SubprocessError as error:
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


# ------------------------------------------------ where a run could write --
# Without a mount namespace of its own, a run as a fresh uid could write
# wherever every user may: its own folder, each folder writable by all
# (/tmp, /var/tmp, /dev/shm, /run/lock, whatever this machine has), each
# file writable by all; and the System V IPC objects it makes outlive it.
# So for such a run the grader finds those places (writable_places), closes
# them to its uid while it runs (closed_to), stops it when what it has
# written in all reaches the disk budget (Budget), and afterwards removes
# everything the uid owns (remove_all_of).

#: Never searched for writable places: the kernel's views (no run can make
#: a file there).
NOT_SEARCHED = ("/proc", "/sys")

_places, _places_lock = {}, threading.Lock()


def walk(top, descend=lambda path, info: True):
    """(path, stat) of everything below ``top``, links not followed, and
    below each folder for which ``descend(path, stat)`` is true; what cannot
    be read (gone meanwhile, closed) is passed over. ``os.walk`` stats every
    entry again and follows no such rule, so it does not serve here."""
    stack = [top]
    while stack:
        try:
            listing = os.scandir(stack.pop())
        except OSError:
            continue
        with listing:
            for entry in listing:
                try:
                    info = entry.stat(follow_symlinks=False)
                except OSError:
                    continue
                yield entry.path, info
                if stat.S_ISDIR(info.st_mode) and descend(entry.path, info):
                    stack.append(entry.path)


def _search(top, folders, files):
    """Add to ``folders`` and ``files`` what under ``top`` every user may
    write to and reach (a folder no other user may pass through is not
    opened: nothing below it is within their reach)."""
    def reachable(path, info):
        return path not in NOT_SEARCHED and info.st_mode & 0o001

    for path, info in walk(top, reachable):
        if stat.S_ISDIR(info.st_mode):
            if reachable(path, info) and info.st_mode & 0o002:
                folders.append(path)
        elif stat.S_ISREG(info.st_mode) and info.st_mode & 0o002:
            files.append(path)


def writable_places():
    """(folders, files) that a fresh uid may write to on this machine: the
    folders it may make files in, the regular files it may write. The whole
    tree is searched once per grader process (1.2 s for 313,000 entries
    here); inside the folders found, again before every run, for one made
    since."""
    with _places_lock:
        if "found" not in _places:
            folders, files = [], []
            _search("/", folders, files)
            _places["found"] = (tuple(folders), tuple(files))
        folders, files = _places["found"]
    more_folders, more_files = [], []
    for folder in folders:
        _search(folder, more_folders, more_files)
    return (sorted(path for path in {*folders, *more_folders} if os.path.isdir(path)),
            sorted(path for path in {*files, *more_files} if os.path.isfile(path)))


# A place is closed to one uid by an entry of its access ACL (POSIX.1e, the
# kernel's xattr format: a version, then (tag, permissions, id) entries,
# sorted): the uid may pass through a folder (its own folder may be below)
# and nothing else. The entry of another user, or of the owner, is kept.
ACL = "system.posix_acl_access"
_USER_OBJ, _USER, _GROUP_OBJ, _GROUP, _MASK, _OTHER = 0x01, 0x02, 0x04, 0x08, 0x10, 0x20
_NO_ID = 0xFFFFFFFF


def _acl(path):
    """The access ACL of ``path``: {(tag, id): permissions}."""
    try:
        data = os.getxattr(path, ACL, follow_symlinks=False)
    except OSError as error:
        if error.errno != errno.ENODATA:
            raise
        mode = os.lstat(path).st_mode
        return {(_USER_OBJ, _NO_ID): mode >> 6 & 7, (_GROUP_OBJ, _NO_ID): mode >> 3 & 7,
                (_OTHER, _NO_ID): mode & 7}
    return {(tag, ident): permissions
            for tag, permissions, ident in struct.iter_unpack("<HHI", data[4:])}


def acl_users(path):
    """The uids named in the access ACL of ``path`` (the runs it is closed to)."""
    try:
        return {ident for tag, ident in _acl(path) if tag == _USER}
    except OSError:
        return set()


def _set_acl(path, entries):
    """Write ``entries``; with no entry for a named user or group left (and
    no mask other than the group's), none at all: the mode alone, as before."""
    named = any(tag in (_USER, _GROUP) for tag, _ in entries)
    group = entries[(_GROUP_OBJ, _NO_ID)]
    if not named and entries.get((_MASK, _NO_ID), group) == group:
        try:
            os.removexattr(path, ACL, follow_symlinks=False)
        except OSError as error:
            if error.errno != errno.ENODATA:
                raise
        return
    # The mask is the group's own permissions: the mode does not change.
    entries.setdefault((_MASK, _NO_ID), group)
    data = struct.pack("<I", 2) + b"".join(
        struct.pack("<HHI", tag, permissions, ident)
        for (tag, ident), permissions in sorted(entries.items()))
    os.setxattr(path, ACL, data, follow_symlinks=False)


@contextlib.contextmanager
def _acl_lock():
    """One change of an ACL at a time, in every grader process on the
    machine (they change the same places' ACLs): a lock on /, which
    nothing else locks."""
    fd = os.open("/", os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


@contextlib.contextmanager
def closed_to(uid, places):
    """Each of ``places`` closed to ``uid`` while the block runs; yields
    those that could not be (a file system without ACLs), which the run's
    Budget then watches."""
    closed, left_open = [], []
    with _acl_lock():
        for place in places:
            try:
                entries = _acl(place)
                entries[(_USER, uid)] = 0o1 if os.path.isdir(place) else 0
                _set_acl(place, entries)
                closed.append(place)
            except OSError:
                left_open.append(place)
    try:
        yield left_open
    finally:
        with _acl_lock():
            for place in closed:
                try:
                    entries = _acl(place)
                    entries.pop((_USER, uid), None)
                    _set_acl(place, entries)
                except OSError:
                    pass     # it was removed meanwhile


#: The System V IPC objects a run can make (they outlive it): the file of
#: each kind in /proc/sysvipc, its id column, and its size column.
IPC_KINDS = {"shm": ("shmid", "size"), "msg": ("msqid", "cbytes"), "sem": ("semid", None)}


def ipc_of(uid):
    """[(kind, id, bytes)] of the System V IPC objects ``uid`` made or owns."""
    found = []
    for kind, (id_column, size_column) in IPC_KINDS.items():
        try:
            lines = Path(f"/proc/sysvipc/{kind}").read_text().splitlines()
        except OSError:
            continue
        names = lines[0].split() if lines else []
        for line in lines[1:]:
            row = dict(zip(names, line.split()))
            if str(uid) in (row.get("uid"), row.get("cuid")):
                found.append((kind, int(row[id_column]),
                              int(row[size_column]) if size_column else 0))
    return found


#: ipcrm's option for each kind of object.
IPCRM = {"shm": "-m", "msg": "-q", "sem": "-s"}


def remove_ipc_of(uid):
    """Remove the System V IPC objects of ``uid`` (:func:`ipc_of`). As that
    uid, as kill_uid does: its owner or maker may always remove an object,
    root only with CAP_SYS_ADMIN, which Docker does not give."""
    found = ipc_of(uid)
    if not found:
        return
    command = ["ipcrm"]
    for kind, ident, _ in found:
        command += [IPCRM[kind], str(ident)]
    try:
        subprocess.run(command, cwd="/", env={"PATH": "/usr/bin:/bin"},
                       stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, timeout=10, **_as_uid(uid))
    except (OSError, subprocess.SubprocessError):
        pass     # a test of what is left shows it (tests/homework/test_sandbox.py)


def _tree(path, add, folder_seen=None):
    """``add(stat)`` for everything below ``path`` (links not followed);
    ``folder_seen(path)`` for ``path`` and each folder below it."""
    if folder_seen is not None:
        folder_seen(path)
    for found, info in walk(path):
        add(info)
        if folder_seen is not None and stat.S_ISDIR(info.st_mode):
            folder_seen(found)


def written_by(uid, folders, places=(), open_files=True, folder_seen=None):
    """(bytes, files) that ``uid`` holds: everything in ``folders`` (its own),
    what it owns in ``places`` (folders writable by all), its System V IPC
    objects and, with ``open_files``, the files its processes hold open that
    no folder shows (removed, or memfd). A file counts its size or the disk
    it takes, whichever is more. ``folder_seen``: called with each folder
    looked into."""
    seen, total = set(), [0, 0]

    def add(info):
        if (info.st_dev, info.st_ino) not in seen:
            seen.add((info.st_dev, info.st_ino))
            total[0] += max(info.st_size, info.st_blocks * 512)
            total[1] += 1

    for folder in folders:
        _tree(folder, add, folder_seen)
    for place in places:
        if folder_seen is not None:
            folder_seen(place)
        try:
            listing = list(os.scandir(place))
        except OSError:
            continue
        for entry in listing:
            try:
                info = entry.stat(follow_symlinks=False)
            except OSError:
                continue
            if info.st_uid == uid:
                add(info)
                if stat.S_ISDIR(info.st_mode):
                    _tree(entry.path, add, folder_seen)
    for pid in processes_in(uid=uid) if open_files else ():
        try:
            descriptors = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in descriptors:
            try:
                info = os.stat(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if stat.S_ISREG(info.st_mode) and (info.st_nlink == 0 or info.st_uid == uid):
                add(info)
    for _, _, size in ipc_of(uid):
        total[0] += size
        total[1] += 1
    return total[0], total[1]


class Writes:
    """inotify(7) on folders: a descriptor that becomes readable when
    something in them is written, made, or moved in (nothing is read of
    the events: they only wake the Budget)."""

    MASK = 0x002 | 0x080 | 0x100     # IN_MODIFY, IN_MOVED_TO, IN_CREATE

    def __init__(self):
        self._libc = ctypes.CDLL(None, use_errno=True)
        self.fd = self._libc.inotify_init1(os.O_NONBLOCK | os.O_CLOEXEC)
        if self.fd < 0:
            raise OSError(ctypes.get_errno(), "inotify_init1 failed")

    def watch(self, folder):
        # Watching a folder again is cheap and harmless; past the machine's
        # number of watches it fails, and the Budget's regular look remains.
        self._libc.inotify_add_watch(self.fd, os.fsencode(folder), self.MASK)

    def drain(self):
        try:
            while os.read(self.fd, 1 << 16):
                pass
        except BlockingIOError:
            pass

    def close(self):
        os.close(self.fd)


class Budget:
    """Watches what a run as ``uid`` has written in all (:func:`written_by`)
    and calls ``stop("disk")`` (or ``stop("files")``) once it reaches
    ``limits.disk`` (``limits.files``). It looks at once when something is
    written in the run's folders (:class:`Writes`), and every ``interval``
    seconds in any case, then also at the files its processes hold open
    (a look at every process on the machine). How far past the budget a
    run gets before it is stopped depends on how fast it writes: measured
    in tests/homework/test_sandbox.py."""

    def __init__(self, uid, folders, places, limits, stop, interval=0.1):
        self.uid, self.folders, self.places = uid, folders, places
        self.limits, self.stop, self.interval = limits, stop, interval
        self.written = 0
        self._wake, self._woken = os.pipe()
        self._thread = threading.Thread(target=self._watch, daemon=True)

    def start(self):
        self._thread.start()

    def end(self):
        os.write(self._woken, b"x")
        self._thread.join()
        os.close(self._wake)
        os.close(self._woken)

    def _watch(self):
        try:
            writes = Writes()
        except OSError:
            writes = None     # no inotify here: only the regular look
        listen = [self._wake] + ([writes.fd] if writes else [])
        last_full = time.monotonic()
        try:
            while True:
                # A look first (it also sets the watches on the folders)...
                if writes is not None:
                    writes.drain()
                full = time.monotonic() - last_full >= self.interval
                if full:
                    last_full = time.monotonic()
                # The folders first, a quick look: the open files are a look
                # at every process on the machine (a while on a busy one),
                # and the run writes on meanwhile.
                for open_files in (False, True) if full else (False,):
                    self.written, files = written_by(
                        self.uid, self.folders, self.places, open_files=open_files,
                        folder_seen=writes.watch if writes else None)
                    if self.written >= self.limits.disk or files >= self.limits.files:
                        self.stop("disk" if self.written >= self.limits.disk else "files")
                        return
                # ... then wait for a write, the next regular look, or the end.
                if self._wake in select.select(listen, [], [], self.interval)[0]:
                    return
        finally:
            if writes is not None:
                writes.close()


def remove_all_of(uid, folders):
    """Remove what ``uid`` owns in ``folders`` (the folders every user may
    write to: writable_places), and its System V IPC objects."""
    for folder in folders:
        try:
            entries = list(os.scandir(folder))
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
    remove_ipc_of(uid)


def reachable_by_all(path):
    """Whether every user may reach what is in ``path``: each folder from /
    to it, itself included, passable by all."""
    path = Path(path).resolve()
    try:
        return all(folder.stat().st_mode & 0o001 for folder in (path, *path.parents))
    except OSError:
        return False


def open_folders_problem(folders, isolation):
    """Why grading cannot start while ``folders`` (the class's submissions,
    the reports) are open to every user, or None: without a mount namespace
    a run as a fresh uid reaches whatever every user can, and the class
    folder's path is on the grader's command line, which every user can
    read in /proc. Says what to run to close them."""
    if isolation.mode != "unprivileged-user":
        return None
    exposed = [Path(folder).resolve() for folder in folders if reachable_by_all(folder)]
    if not exposed:
        return None
    names = ", ".join(map(str, exposed))
    return (f"every user on this machine can reach {names}, and here each run is only a "
            f"user of its own, without namespaces (isolation unprivileged-user): a "
            f"student's run could read a classmate's submission or report there (the "
            f"class folder's path is on the grader's command line, which every user can "
            f"read). Close {'it' if len(exposed) == 1 else 'them'} to other users, then "
            f"grade again: chmod o= {' '.join(shlex.quote(str(path)) for path in exposed)}")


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
        after every process of the run is dead and, as an unprivileged user,
        all its files are gone. Never raises for what the submission does."""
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
            view = python_view(isolation.need)
            if isolation.as_uid:
                box = UserBox(uid, submission)
            run = functools.partial(self._run, request, submission, folder, time_limit,
                                    pass_fds, talk, outcome, box, view, bwrap)
            if box is None or bwrap:
                return run()
            folders, files = writable_places()
            with closed_to(uid, folders + files) as left_open:
                return run(folders, left_open)
        except SandboxError as error:
            outcome.start_error = str(error)
            return outcome
        finally:
            if box is not None:
                box.remove()

    def _run(self, request, submission, folder, time_limit, pass_fds, talk, outcome,
             box, view, bwrap, shared=None, left_open=()):
        """The run itself; ``shared``: the folders every user may write to,
        for a run as a fresh uid without bubblewrap (``left_open``: those
        not closed to it)."""
        uid, mode = outcome.uid, self.mode
        info_path, status_path = folder / "info", folder / "status"
        if bwrap:
            request.update(submission=SUBMISSION, figures=f"{TMP}/figures", workdir=TMP)
        elif box is not None:
            request.update(submission=str(box.submission), figures=str(box.work / "figures"),
                           workdir=str(box.work))
        else:
            (folder / "work").mkdir()
            request.update(submission=str(submission), figures=str(folder / "figures"),
                           workdir=str(folder / "work"))
        with open(folder / "stdout", "wb") as out, open(folder / "stderr", "wb") as err, \
                open(info_path, "wb") as info, open(status_path, "wb") as status:
            (folder / "request.json").write_text(json.dumps(request))
            if box is not None:
                box.request.write_text(json.dumps(request))
            python = [str(view.folder / "bin" / "python"), "-I", "-B"]
            if bwrap:
                runner, manifest_file = grader_files()
                files = {f"{GRADER}/runner.py": runner, f"{GRADER}/manifest.py": manifest_file,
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
                environment = dict(ENVIRONMENT, HOME=str(box.work), TMPDIR=str(box.work),
                                   MPLCONFIGDIR=str(box.work / "matplotlib"),
                                   **dict(view.environment))
                cwd = box.work
            else:
                command = python + [str(RUNNER), str(folder / "request.json")]
                environment = dict(ENVIRONMENT, HOME=str(folder / "work"),
                                   MPLCONFIGDIR=str(folder / "work" / "matplotlib"),
                                   **dict(view.environment))
                cwd = folder / "work"
            start = time.monotonic()
            deadline = start + time_limit
            outcome.started = time.time()
            try:
                process = subprocess.Popen(
                    command, cwd=cwd, env=environment, stdin=subprocess.DEVNULL,
                    stdout=out, stderr=err, start_new_session=True,
                    pass_fds=(info.fileno(), status.fileno(), *pass_fds),
                    **(_as_uid(uid) if box is not None else {}))
            except OSError as error:
                outcome.start_error = f"the grader could not start the run ({error})"
                return outcome
            # Hold the run's PID namespace open: while it is held, its inode
            # names this run's processes only (a freed one is reused).
            held = self._hold_namespace(process, info_path, deadline) if bwrap else None
            stop = threading.Lock()

            def end(why):
                """Stop the run: at the time limit ("time") or a budget."""
                with stop:
                    if process.poll() is None and not (outcome.timed_out or outcome.stopped_at):
                        if why == "time":
                            outcome.timed_out = True
                        else:
                            outcome.stopped_at = why
                        # Frozen first: counting its processes reads every
                        # process on the machine, a while on a busy one, and
                        # a run stopped at a budget must not write on meanwhile.
                        self._freeze(process)
                        outcome.processes_at_end = self._count(process, held, uid)
                        self._kill(process, uid if box is not None else None)

            watchdog = threading.Timer(max(0.0, deadline - time.monotonic()), end, ("time",))
            watchdog.daemon = True
            watchdog.start()
            budget = None
            if shared is not None:
                budget = Budget(uid, [box.work], left_open, self.limits, end)
                budget.start()
            try:
                if talk is not None:
                    talk()
                process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                end("time")
            finally:
                watchdog.cancel()
                if budget is not None:
                    budget.end()
                    outcome.written = budget.written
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
                        if shared is not None:
                            remove_all_of(uid, shared)
                finally:
                    if held is not None:
                        os.close(held[0])
        limit = self.limits.file_size
        outcome.stdout, cut_out = read_capped(folder / "stdout", limit)
        outcome.stderr, cut_err = read_capped(folder / "stderr", limit)
        outcome.output_cut = cut_out or cut_err
        if box is not None:      # the run's private folder is no one's business
            outcome.stdout, outcome.stderr = (part.replace(str(box.submission), SUBMISSION)
                                              for part in (outcome.stdout, outcome.stderr))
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
    def _freeze(process):
        try:
            os.killpg(process.pid, signal.SIGSTOP)   # bwrap (or the runner) and its group
        except OSError:
            pass   # it ended just now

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
