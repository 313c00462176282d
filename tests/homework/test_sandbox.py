"""The sandbox every run happens in (robots.homework.sandbox), seen from
inside: a submission whose package, when imported, looks around and prints
what it finds, run by the grader's own Sandbox and runner.

What it must find: only itself and Python (no course, no reference, no
other files of the machine), no network, a read-only copy of itself in
which no bytecode is written, an unprivileged uid, no process of the
grader's, a clean environment, only the homework's packages; and the
limits the runner set.

Then the same Sandbox on each machine it may find (simulated here, see
isolation_kit.py): a process the submission leaves behind is dead before
the run returns and cannot touch the results; where nothing can isolate a
run, nothing runs.
"""
import json
import os
import signal
import socket
import sys
import threading
from pathlib import Path

import pytest

from robots.homework import manifest, runs, sandbox
from robots.homework.inputs import draw_inputs

from conftest import ROOT, SOLUTIONS
from isolation_kit import MACHINES, processes_with, run_one

#: What a submission may import (the homework's list), by import name.
IMPORTS = list(manifest.IMPORT_NAMES.values())

PROBE = f'''
import json, os, resource, socket
found = {{}}
def attempt(name, action):
    try:
        found[name] = ["ok", repr(action())]
    except Exception as error:
        found[name] = [type(error).__name__, str(error)]
attempt("read the reference", lambda: open({str(SOLUTIONS / "vs050_common.py")!r}).read(20))
attempt("list the course", lambda: os.listdir({str(ROOT)!r}))
attempt("import the course's model", lambda: __import__("robots.vs050"))
attempt("import scipy", lambda: __import__("scipy"))
attempt("import jupyter's kernel", lambda: __import__("ipykernel"))
for name in ALLOWED_NAMES:
    attempt("import " + name, lambda: __import__(name).__name__)
attempt("write into the submission", lambda: open("/submission/new.py", "w").write("x"))
attempt("connect to the test's server", lambda: socket.create_connection(("127.0.0.1", PORT), timeout=2))
attempt("connect outside", lambda: socket.create_connection(("1.1.1.1", 53), timeout=2))
found["uid"] = os.getuid()
found["root"] = sorted(os.listdir("/"))
found["processes"] = sorted(int(p) for p in os.listdir("/proc") if p.isdigit())
found["environment"] = sorted(os.environ)
found["limits"] = {{name: resource.getrlimit(getattr(resource, "RLIMIT_" + name))[0]
                   for name in ("AS", "FSIZE", "NPROC", "CPU")}}
found["bytecode"] = os.path.exists("/submission/robots/__pycache__")
print("PROBE " + json.dumps(found))
'''


@pytest.fixture(scope="module")
def server():
    """A TCP server on the machine's loopback that counts its connections."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen()
    connections = []

    def accept():
        while True:
            try:
                connections.append(listener.accept())
            except OSError:
                return
    threading.Thread(target=accept, daemon=True).start()
    yield listener.getsockname()[1], connections
    listener.close()


@pytest.fixture(scope="module")
def probed(tmp_path_factory, server):
    port, connections = server
    folder = tmp_path_factory.mktemp("probe")
    submission = folder / "submission"
    (submission / "robots").mkdir(parents=True)
    (submission / "robots" / "__init__.py").write_text(
        PROBE.replace("PORT", str(port)).replace("ALLOWED_NAMES", repr(IMPORTS)))
    box = sandbox.Sandbox()
    outcome = runs.sandboxed_run(box, "model", submission, folder / "run", 60,
                                  draw_inputs(1)).outcome
    line = next(line for line in outcome.stdout.splitlines() if line.startswith("PROBE "))
    return json.loads(line[len("PROBE "):]), outcome, submission, connections


def test_the_course_and_its_reference_are_not_there(probed):
    found = probed[0]
    assert found["read the reference"][0] == "FileNotFoundError"
    # Of the checkout, only the virtual environment is there, at its own path.
    venv = Path(sys.prefix).resolve()
    if venv.is_relative_to(ROOT):
        assert found["list the course"] == ["ok", repr([venv.relative_to(ROOT).parts[0]])]
    else:
        assert found["list the course"][0] == "FileNotFoundError"
    assert found["import the course's model"][0] == "ModuleNotFoundError"
    # The root holds the system, Python's own folders (wherever this
    # checkout and its interpreter live) and the run's folders, nothing else.
    python_tops = {root.parts[1] for root in sandbox.python_roots()}
    assert set(found["root"]) <= {"bin", "dev", "grader", "lib", "lib32", "lib64", "libx32",
                                  "proc", "python", "sbin", "submission", "tmp", "usr",
                                  "etc"} | python_tops, found["root"]


def test_only_the_homework_packages_can_be_imported(probed):
    """The packages Gradescope's bundle installs, and no other of the
    course's environment (scipy, Jupyter's): the same list in both places."""
    found = probed[0]
    assert set(manifest.IMPORT_NAMES) == set(manifest.PACKAGES)
    for name in IMPORTS:
        assert found["import " + name][0] == "ok", found["import " + name]
    for name in ("scipy", "jupyter's kernel"):
        assert found["import " + name][0] == "ModuleNotFoundError", found["import " + name]


def test_no_network(probed):
    found, _, _, connections = probed
    assert found["connect to the test's server"][0] in ("ConnectionRefusedError", "OSError")
    assert found["connect outside"][0] in ("OSError", "TimeoutError")
    assert connections == []


def test_the_copy_is_read_only_and_gets_no_bytecode(probed):
    found, _, submission, _ = probed
    assert found["write into the submission"][0] == "OSError"
    assert "Read-only file system" in found["write into the submission"][1]
    assert found["bytecode"] is False
    assert not list(submission.rglob("__pycache__"))


def test_an_unprivileged_uid_alone_in_its_namespace_with_its_limits(probed):
    found, outcome, _, _ = probed
    assert found["uid"] == outcome.uid and found["uid"] >= sandbox.UID_BASE
    assert found["processes"] == [1, 2], "only bwrap's init and the runner"
    limits = sandbox.Limits()
    assert found["limits"] == {"AS": limits.memory, "FSIZE": limits.file_size,
                               "NPROC": limits.processes, "CPU": 61}
    assert set(found["environment"]) <= set(sandbox.ENVIRONMENT) | {"PWD", "LC_CTYPE"}
    assert outcome.exit_code == 0 and outcome.leftover == 0 and not outcome.timed_out


def test_the_cpu_time_limit_is_named(tmp_path):
    """A process killed by SIGXCPU, the CPU-time limit's signal (here the
    submission lowers its own limit, to hit it in a second)."""
    submission = tmp_path / "submission"
    (submission / "robots").mkdir(parents=True)
    (submission / "robots" / "__init__.py").write_text(
        "import resource\nresource.setrlimit(resource.RLIMIT_CPU, (1, 60))\n"
        "while True:\n    pass\n")
    box = sandbox.Sandbox()
    run = runs.sandboxed_run(box, "model", submission, tmp_path / "run", 60,
                              draw_inputs(1))
    outcome = run.outcome
    assert outcome.exit_code == 128 + 24
    assert run.value("fkm") == (None, "the run was killed (SIGXCPU): it reached the "
                                      "CPU-time limit (61 s)")


# ------------------------------------------- on every machine it may find --
# Each test runs the grader's Sandbox in a simulated machine
# (isolation_kit.MACHINES), on a submission that leaves a process behind,
# in a session of its own, which keeps writing into a results file of the
# layout Gradescope has (root's, readable by all).

LINGERING_MACHINES = [name for name in MACHINES if MACHINES[name][2] != "none"]


@pytest.mark.parametrize("machine", LINGERING_MACHINES)
def test_a_process_left_behind_is_dead_before_the_run_returns(machine):
    report = run_one(machine)
    assert report["mode"] == MACHINES[machine][2], report["probe"]
    assert report["description"] == sandbox.Sandbox(
        isolation=sandbox.Isolation(report["mode"], report["description"])).description
    assert report["start_error"] is None and report["exit_code"] == 0, report
    # It was there (it said so on the pipe the runner inherits, read by talk)...
    uid = report["uid"]
    if uid is not None:
        assert uid >= sandbox.UID_BASE
    else:
        assert machine == "rootless container"   # only root is mapped there
        uid = 0                                  # root of its own user namespace
    assert report["heard"] == [f"left behind as uid {uid}\nthe runner goes on\n"]
    # ... and it is gone when the run returns, having changed nothing.
    assert report["alive_at_return"] == [] and report["alive_later"] == []
    assert report["target"] == "graded\n"


def test_without_the_sandbox_the_same_process_rewrites_the_results():
    """The attack of the test above is real: unisolated, it outlives the run
    (its own session escapes the kill of the run's process group, and it
    holds none of the run's pipes) and rewrites the results."""
    report = run_one("bubblewrap", sandboxed=False)
    try:
        assert report["mode"] == "none"
        assert report["alive_later"], "the process left behind is gone"
        assert report["target"] == "tampered\n"
    finally:
        for pid in processes_with(report["mark"]):
            os.kill(pid, signal.SIGKILL)


@pytest.mark.parametrize("machine", ["bubblewrap", "Docker without CAP_SYS_ADMIN"])
def test_talk_returns_when_the_time_limit_ends_a_run(machine):
    """A run that holds its pipe open and never ends: the time limit kills
    it while talk reads, the pipe breaks, talk returns."""
    report = run_one(machine, kind="hanging", time_limit=5)
    assert report["mode"] == MACHINES[machine][2]
    assert report["timed_out"] and report["exit_code"] == 128 + signal.SIGKILL
    assert report["heard"] == ["hanging\n"]
    assert report["alive_at_return"] == []


def test_where_nothing_can_isolate_a_run_nothing_runs():
    """A rootless container without bubblewrap: no namespace, no other uid.
    The submission is not run (never as root unisolated), and why is said."""
    report = run_one("nothing possible")
    assert report["mode"] == "none"
    assert "no bubblewrap at /nonexistent/bwrap" in report["probe"]
    assert "cannot start a process as another uid" in report["probe"]
    assert report["start_error"].startswith("the grader cannot isolate the submission here")
    assert report["heard"] == [] and report["records"] == []
    assert report["alive_later"] == [] and report["target"] == "graded\n"


@pytest.mark.parametrize("machine", ["bubblewrap", "Docker without CAP_SYS_ADMIN"])
def test_a_run_has_no_groups_and_no_way_back_to_root(machine):
    """A fresh uid and gid, no supplementary group, and no set-uid program
    can raise it again (so nothing of the run escapes the kill by uid)."""
    report = run_one(machine, kind="privileges")
    uid = report["uid"]
    assert uid >= sandbox.UID_BASE
    assert report["heard"] == [f"{uid} {uid} [] 1"]
