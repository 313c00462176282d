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
- ``nothing possible``: a rootless container without bubblewrap.
"""
import json
import os
import shutil
import subprocess
import sys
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


def on(machine, command, environment=None, **options):
    """Run ``command`` on the simulated ``machine``."""
    prefix, own, _ = MACHINES[machine]
    env = dict(os.environ, **own, **(environment or {}))
    return subprocess.run(prefix + command, env=env, capture_output=True, text=True,
                          **{"cwd": ROOT, **options})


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


def run_one(machine, kind="lingering", time_limit=60, sandboxed=True):
    """One run of the runner on ``machine`` (see isolation_run.py); its report."""
    mark = token()
    result = on(machine, [sys.executable, str(HERE / "isolation_run.py"), kind,
                          str(time_limit), "1" if sandboxed else "0"],
                {"DQ8_TEST_MARK": mark}, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    report = json.loads(result.stdout.strip().splitlines()[-1])
    report["mark"] = mark
    return report
