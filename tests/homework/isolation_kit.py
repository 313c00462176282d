"""The machines the grader may find itself on, simulated on this one (the
tests run as root, with bubblewrap installed), and a run in each with a
submission that leaves a process behind.

- ``bubblewrap``: this machine as it is;
- ``rootless container``: ``unshare --user --map-root-user``, a user
  namespace in which only root is mapped (``setgroups`` is forbidden);
- ``no CAP_SYS_ADMIN``: ``capsh --drop=cap_sys_admin``: no namespace as
  root, but a user namespace may still be made;
- ``Docker without CAP_SYS_ADMIN`` (Gradescope): the same and a seccomp
  filter refusing every namespace (``no_namespaces.py``, Docker's default
  profile does so);
- ``no bubblewrap``: bwrap missing;
- ``nothing possible``: a rootless container without bubblewrap;
- ``Gradescope``: Docker without CAP_SYS_ADMIN as Gradescope sizes it, 768
  MB of memory and half a CPU (cgroups of their own: :func:`container`).

The submissions (robots/__init__.py) each test runs: one that leaves a
process behind, hangs, tells its privileges, leaves files wherever it can
and then fills the disk, or imports the homework's packages.
"""
import contextlib
import json
import os
import shutil
import subprocess
import sys
import time
import uuid
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
NO_NAMESPACES = HERE / "no_namespaces.py"
CAPSH = shutil.which("capsh") or "/usr/sbin/capsh"
UNSHARE = shutil.which("unshare") or "/usr/bin/unshare"
WITHOUT_CAP_SYS_ADMIN = [CAPSH, "--drop=cap_sys_admin", "--", "-c", 'exec "$@"', "capsh"]
MISSING_BWRAP = {"DQ8_BWRAP": "/nonexistent/bwrap"}

#: name: (the command's prefix, its environment, the mode the grader must find)
MACHINES = {
    "bubblewrap": ([], {}, "bubblewrap"),
    "rootless container": ([UNSHARE, "--user", "--map-root-user"], {},
                           "bubblewrap-rootless"),
    "no CAP_SYS_ADMIN": (WITHOUT_CAP_SYS_ADMIN, {}, "bubblewrap-rootless"),
    "Docker without CAP_SYS_ADMIN": (
        WITHOUT_CAP_SYS_ADMIN + ["/usr/bin/python3", str(NO_NAMESPACES)], {},
        "unprivileged-user"),
    "no bubblewrap": ([], MISSING_BWRAP, "unprivileged-user"),
    "nothing possible": ([UNSHARE, "--user", "--map-root-user"], MISSING_BWRAP, "none"),
}
#: The machines that run a submission, each in its own mode.
WRITING_MACHINES = ["bubblewrap", "no CAP_SYS_ADMIN", "Docker without CAP_SYS_ADMIN",
                    "no bubblewrap"]
#: Gradescope's container: 768 MB and half a CPU (its documented default).
GRADESCOPE_MEMORY, GRADESCOPE_CPU = 768 << 20, 0.5
CGROUPS = Path("/sys/fs/cgroup")


@contextlib.contextmanager
def container(memory=GRADESCOPE_MEMORY, cpu=GRADESCOPE_CPU):
    """Cgroups (v1: memory and cpu, as here) of that size; yields (the
    prefix of a command that runs in them, the memory cgroup's folder).
    Removed after (once empty)."""
    name = "dq8-test-" + uuid.uuid4().hex[:12]
    memory_group, cpu_group = CGROUPS / "memory" / name, CGROUPS / "cpu" / name
    memory_group.mkdir()
    cpu_group.mkdir()
    try:
        (memory_group / "memory.limit_in_bytes").write_text(str(memory))
        period = int((cpu_group / "cpu.cfs_period_us").read_text())
        (cpu_group / "cpu.cfs_quota_us").write_text(str(int(period * cpu)))
        join = (f'echo $$ > {memory_group}/cgroup.procs && '
                f'echo $$ > {cpu_group}/cgroup.procs && exec "$@"')
        yield ["/bin/sh", "-c", join, "in-container"], memory_group
    finally:
        for group in (memory_group, cpu_group):
            for _ in range(100):
                try:
                    group.rmdir()
                    break
                except OSError:
                    time.sleep(0.1)      # its last processes are ending


def on(machine, command, environment=None, within=(), **options):
    """Run ``command`` on the simulated ``machine`` (``within``: the prefix
    of a :func:`container`, for Gradescope's sizes)."""
    prefix, own, _ = MACHINES[machine]
    env = dict(os.environ, **own, **(environment or {}))
    return subprocess.run(list(within) + prefix + command, env=env, capture_output=True,
                          text=True, **{"cwd": ROOT, **options})


def token():
    """A mark no other process on the machine has in its command line."""
    return "dq8-lingering-" + uuid.uuid4().hex


def processes_with(mark):
    """Pids of the live processes whose command line holds ``mark``."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/cmdline", "rb") as handle:
                    if mark.encode() in handle.read():
                        found.append(int(entry))
            except OSError:
                pass
    return found


def lingering(fd, target, mark):
    """A submission's robots/__init__.py that, at import, leaves a process
    behind, in a session of its own, that says so on the pipe ``fd`` and
    then keeps writing into ``target`` (the results) for a minute. Like a
    daemon, it lets go of every descriptor it inherited, so that nothing
    waiting on the run's pipes waits for it."""
    return f'''
import os
said, ready = os.pipe()
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        os.write({fd}, b"left behind as uid %d\\n" % os.getuid())
        os.write(ready, b"x")
        nothing = os.open("/dev/null", os.O_RDWR)
        for standard in (0, 1, 2):
            os.dup2(nothing, standard)
        os.closerange(3, 65536)
        os.execv("/bin/sh", ["sh", "-c", "i=0; while [ $i -lt 1200 ]; do "
                 "echo tampered > {target} 2>/dev/null; i=$((i+1)); sleep 0.05; "
                 "done # {mark}"])
    os._exit(0)
os.read(said, 1)
os.write({fd}, b"the runner goes on\\n")
'''


def hanging(fd):
    """A submission that keeps the pipe open and never ends."""
    return f'''
import os, time
os.write({fd}, b"hanging\\n")
while True:
    time.sleep(1)
'''


def privileges(fd):
    """A submission that tells what it may do: its ids, its groups, and
    whether a set-uid program could give it more (NoNewPrivs)."""
    return f'''
import os
status = dict(line.split(":", 1) for line in open("/proc/self/status"))
os.write({fd}, ("%d %d %s %s" % (os.getuid(), os.getgid(), os.getgroups(),
                                status["NoNewPrivs"].strip())).encode())
'''


#: What the filling submission tries to write in its working folder [bytes]:
#: far more than the disk budget (the issue measured 360 MiB written there,
#: and as much in /dev/shm).
FILL_GOAL = 1 << 30
#: The folders every user may write to on most machines, which the
#: submissions try by name (they may not be able to list them).
SHARED = ("/tmp", "/var/tmp", "/dev/shm", "/run/lock")


def filling():
    """A submission that first leaves what it can wherever it can: a file and
    a folder in each folder it finds writable by every user (searching from
    /, and SHARED by name), System V IPC objects (a shared memory segment, a
    message queue, a semaphore) and a POSIX message queue, and prints how
    each went ("littered JSON"); then writes 1 MiB in each of SHARED
    ("shared PLACE RESULT"); then fills its working folder with files at the
    file-size limit (16 MiB), printing how far it got after each ("written
    BYTES"), up to FILL_GOAL. The last error is not caught: it is what the
    grader reports."""
    return f'''
import ctypes, json, os
places = set({SHARED!r})
stack = ["/"]
while stack:
    folder = stack.pop()
    try:
        entries = list(os.scandir(folder))
    except OSError:
        continue
    for entry in entries:
        try:
            if entry.is_dir(follow_symlinks=False) and entry.path not in ("/proc", "/sys"):
                stack.append(entry.path)
                if entry.stat(follow_symlinks=False).st_mode & 0o002:
                    places.add(entry.path)
        except OSError:
            pass
found = {{}}
for place in sorted(places):
    try:
        with open(os.path.join(place, "dq8-litter"), "w") as handle:
            handle.write("x")
        os.mkdir(os.path.join(place, "dq8-litter-folder"))
        found[place] = "written"
    except OSError as error:
        found[place] = error.strerror
libc = ctypes.CDLL(None, use_errno=True)
made = {{"shm": libc.shmget(0, 1 << 20, 0o1600), "msg": libc.msgget(0, 0o1600),
        "sem": libc.semget(0, 1, 0o1600)}}
queue = libc.mq_open(b"/dq8-litter", os.O_CREAT | os.O_RDWR, 0o600, None)
made["mq"] = "made" if queue >= 0 else os.strerror(ctypes.get_errno())
print("littered", json.dumps({{"places": found, "ipc": made}}), flush=True)

chunk = b"x" * (1 << 20)
for place in {SHARED!r}:
    try:
        with open(os.path.join(place, "dq8-fill"), "wb") as handle:
            handle.write(chunk)
        print("shared", place, "written", flush=True)
    except OSError as error:
        print("shared", place, error.strerror, flush=True)
written = n = 0
while written < {FILL_GOAL}:
    with open("fill-%d" % n, "wb") as handle:
        for _ in range(16):
            handle.write(chunk)
            written += len(chunk)
    n += 1
    print("written", written, flush=True)
'''


def importing(fd, forbidden):
    """A submission that imports each of the homework's packages and says
    on ``fd`` from which file (an unreadable folder would import as an
    empty namespace, without one), and whether it can read ``forbidden``."""
    from robots.homework import manifest

    names = sorted(manifest.IMPORT_NAMES.values())
    return f'''
import importlib, json, os
found = {{}}
for name in {names!r}:
    try:
        found[name] = getattr(importlib.import_module(name), "__file__", None)
    except Exception as error:
        found[name] = "%s: %s" % (type(error).__name__, error)
try:
    open({str(forbidden)!r}).read(1)
    found["forbidden"] = "read"
except OSError as error:
    found["forbidden"] = error.strerror
os.write({fd}, json.dumps(found).encode())
'''


def run_one(machine, kind="lingering", time_limit=60, sandboxed=True, python=None,
            cwd=ROOT, within=(), forbidden=None, look_for_files=False):
    """One run of the runner on ``machine`` (see isolation_run.py); its
    report. ``python``: the grader's interpreter (default: this one) and
    ``cwd`` the checkout it runs from; ``forbidden``: what an importing
    submission tries to read; ``look_for_files``: search the machine for
    anything of the run's uid after it (1 to 2 s)."""
    mark = token()
    script = Path(cwd) / "tests" / "homework" / "isolation_run.py"
    environment = {"DQ8_TEST_MARK": mark, "DQ8_TEST_FORBIDDEN": str(forbidden or ""),
                   "DQ8_TEST_LOOK": "1" if look_for_files else ""}
    result = on(machine, [str(python or sys.executable), str(script), kind,
                          str(time_limit), "1" if sandboxed else "0"],
                environment, within=within, timeout=600, cwd=cwd)
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    report["mark"] = mark
    return report


def owned_by(uid, top="/"):
    """Every path under ``top`` (/proc and /sys left out) that ``uid`` owns:
    searched as root, everywhere."""
    from robots.homework.sandbox import NOT_SEARCHED, walk

    return [path for path, info in walk(top, lambda path, info: path not in NOT_SEARCHED)
            if info.st_uid == uid]
