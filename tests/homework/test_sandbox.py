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
run, nothing runs; a run is stopped at the disk budget wherever it writes,
and nothing of it is left anywhere on the machine; with --each, a
classmate's submission is out of every run's reach (and, in
test_private_checkout.py, the runs' Python works wherever the checkout is).
"""
import json
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import pytest

from robots.homework import grade, manifest, runs, sandbox, starter
from robots.homework.inputs import draw_inputs

from conftest import ROOT, SOLUTIONS
from isolation_kit import (FILL_GOAL, MACHINES, SHARED, WRITING_MACHINES, filling, on,
                           owned_by, processes_with, run_one)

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
    assert report["heard"] == []
    assert report["alive_later"] == [] and report["target"] == "graded\n"


@pytest.mark.parametrize("machine", ["bubblewrap", "Docker without CAP_SYS_ADMIN"])
def test_a_run_has_no_groups_and_no_way_back_to_root(machine):
    """A fresh uid and gid, no supplementary group, and no set-uid program
    can raise it again (so nothing of the run escapes the kill by uid)."""
    report = run_one(machine, kind="privileges")
    uid = report["uid"]
    assert uid >= sandbox.UID_BASE
    assert report["heard"] == [f"{uid} {uid} [] 1"]


# ------------------------------------------------- what a run may write --
# The same submissions on each machine that runs them: one fills the disk
# (the places every user may write to, then its own folder), one leaves
# files and IPC objects wherever it can. In bubblewrap its /tmp, of the
# disk budget's size, is the only place it can write (/dev is read-only);
# as an unprivileged user every such place of the machine is closed to its
# uid, its own folder is watched, and all it owns is removed afterwards.

def said(report, head):
    """The submission's printed lines that start with ``head``, the rest of each."""
    return [line[len(head) + 1:] for line in report["stdout"].splitlines()
            if line.startswith(head + " ")]


@pytest.fixture(scope="module", params=WRITING_MACHINES)
def filled(request):
    """(machine, report) of the submission that litters, then fills the disk."""
    return request.param, run_one(request.param, kind="filling", look_for_files=True)


def test_a_run_that_fills_the_disk_is_stopped_at_the_disk_budget(filled):
    """The issue's run wrote 360 MiB in its folder and 360 MiB in /dev/shm
    (RAM) as an unprivileged user. Now every mode stops it at the disk
    budget and says so."""
    machine, report = filled
    limits, mode = sandbox.Limits(), MACHINES[machine][2]
    assert report["mode"] == mode, report["probe"]
    shared = dict(line.split(" ", 1) for line in said(report, "shared"))
    assert set(shared) == set(SHARED), report["stdout"]
    written = [int(count) for count in said(report, "written")]
    if mode == "unprivileged-user":
        assert shared == {place: "Permission denied" for place in SHARED}
        assert report["stopped_at"] == "disk" and report["written"] >= limits.disk
        assert report["reason"] == f"the run was stopped at {limits.words('disk')}"
    else:
        assert shared["/dev/shm"] == "Read-only file system"
        assert shared["/tmp"] == "written"       # its own, the budget's size
        line = [number for number, text in enumerate(filling().splitlines(), 1)
                if "handle.write(chunk)" in text][-1]      # the one in its own folder
        assert report["reason"] == (
            f"OSError: [Errno 28] No space left on device (at robots/__init__.py:{line} in "
            f"<module>): it reached {limits.words('disk')}")
    # It got nowhere near its goal: stopped within a file or so of the budget
    # (as an unprivileged user, what it wrote before the kill landed).
    assert written and max(written) < 2 * limits.disk < FILL_GOAL, written
    assert report["left_files"] == [] and report["alive_later"] == []


def test_nothing_a_run_leaves_is_left_anywhere(filled):
    """A file and a folder in every folder it finds writable by every user
    (the four usual ones by name, and whatever else the machine has), System
    V IPC objects and a POSIX message queue: after the run the machine has
    nothing of its uid, anywhere (searched as root), no IPC object of it,
    and no place keeps the ACL entry that closed it."""
    machine, report = filled
    mode = MACHINES[machine][2]
    found = json.loads(said(report, "littered")[0])
    places, ipc = found["places"], found["ipc"]
    assert set(SHARED) <= set(places)
    if mode == "unprivileged-user":
        machine_places = set(sandbox.writable_places()[0])
        assert machine_places <= set(places) | {"/"}, machine_places - set(places)
        assert set(places.values()) == {"Permission denied"}, places
        # Nothing refuses these: they were made, and must be gone.
        assert min(ipc["shm"], ipc["msg"], ipc["sem"]) >= 0, ipc
    else:
        assert places["/tmp"] == "written" and places["/dev/shm"] == "Read-only file system"
    assert ipc["mq"] == "Too many open files"     # RLIMIT_MSGQUEUE is 0
    assert report["left_files"] == [] and report["left_ipc"] == []
    assert report["left_acl"] == []


def as_uid(uid, script):
    """Run the shell ``script`` as ``uid`` (no groups), from /."""
    return subprocess.run(["/bin/sh", "-c", script], cwd="/", capture_output=True, text=True,
                          timeout=60, env={"PATH": "/usr/bin:/bin"}, user=uid, group=uid,
                          extra_groups=[])


@pytest.fixture
def shared_folder():
    """A folder every user may write to, as /tmp is (made fresh: its ACL is
    the test's to change), and a world-writable file in it."""
    folder = Path(tempfile.mkdtemp(prefix="dq8-test-shared-"))
    folder.chmod(0o1777)
    file = folder / "everyone.txt"
    file.write_text("")
    file.chmod(0o666)
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


def acl_bytes(path):
    try:
        return os.getxattr(path, sandbox.ACL)
    except OSError:
        return None


def test_a_place_is_closed_to_one_run_and_left_as_it_was(shared_folder):
    """closed_to: the run's uid may pass through (its own folder may be
    below) and do nothing else; another uid is not affected; a place
    closed to two runs at once keeps the other's entry when one ends; after
    both, the ACL and the mode are what they were."""
    file = shared_folder / "everyone.txt"
    folders, files = sandbox.writable_places()
    assert str(shared_folder) in folders and str(file) in files   # found since the search
    before = {path: (acl_bytes(path), os.stat(path).st_mode) for path in (shared_folder, file)}
    first, second = sandbox.fresh_uid(), sandbox.fresh_uid()
    write = f"echo x > {shared_folder}/new-$(id -u) && echo x >> {file}"
    with sandbox.closed_to(first, [str(shared_folder), str(file)]) as left_open:
        assert left_open == []
        with sandbox.closed_to(second, [str(shared_folder), str(file)]):
            assert sandbox.acl_users(shared_folder) == {first, second}
        assert sandbox.acl_users(shared_folder) == {first}
        refused = as_uid(first, write)
        assert refused.returncode != 0 and "Permission denied" in refused.stderr
        assert as_uid(first, f"cd {shared_folder}").returncode == 0     # it may pass
        assert as_uid(second, write).returncode == 0, "only the first is closed out"
    assert {path: (acl_bytes(path), os.stat(path).st_mode)
            for path in (shared_folder, file)} == before
    assert as_uid(first, write).returncode == 0       # open to it again


def test_the_sweep_removes_all_a_uid_left_where_it_could_write(shared_folder):
    """Where a place could not be closed (a file system without ACLs), a
    run could leave files there; remove_all_of removes everything its uid
    owns in every place writable by all (one made since the grader's
    search included) and its System V IPC objects."""
    uid = sandbox.fresh_uid()
    folders, _ = sandbox.writable_places()
    assert {"/tmp", str(shared_folder)} <= set(folders)
    planted = as_uid(uid, "set -e; for d in " + " ".join(map(shlex.quote, folders)) + "; do "
                     f'echo x > "$d/dq8-sweep-{uid}"; mkdir "$d/dq8-sweep-{uid}-folder"; '
                     f'echo x > "$d/dq8-sweep-{uid}-folder/inside"; done; '
                     "ipcmk -M 4096; ipcmk -Q; ipcmk -S 1")
    try:
        assert planted.returncode == 0, planted.stderr
        for folder in folders:
            assert {f"{folder}/dq8-sweep-{uid}", f"{folder}/dq8-sweep-{uid}-folder",
                    f"{folder}/dq8-sweep-{uid}-folder/inside"} <= set(owned_by(uid, folder))
        assert sorted(kind for kind, _, _ in sandbox.ipc_of(uid)) == ["msg", "sem", "shm"]
        sandbox.remove_all_of(uid, folders)
        assert owned_by(uid) == [] and sandbox.ipc_of(uid) == []
    finally:
        sandbox.remove_all_of(uid, folders)


def test_the_budget_counts_every_way_of_holding_disk():
    """written_by: the files of the run's folder, the run's own files in a
    place writable by all, a file it removed but holds open, and its IPC
    objects (the Budget stops a run on this sum)."""
    uid = sandbox.fresh_uid()
    work = Path(tempfile.mkdtemp(prefix="dq8-test-work-"))
    os.chown(work, uid, uid)
    try:
        mib = 1 << 20
        held = subprocess.Popen(
            ["/bin/sh", "-c", f"head -c {mib} /dev/zero > {work}/own; "
             f"head -c {2 * mib} /dev/zero > /var/tmp/dq8-budget-$(id -u); "
             f"exec 3>{work}/gone; head -c {4 * mib} /dev/zero >&3; rm {work}/gone; "
             f"ipcmk -M {8 * mib} >/dev/null; echo ready; exec sleep 60"],
            cwd="/", stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL, text=True, env={"PATH": "/usr/bin:/bin"},
            user=uid, group=uid, extra_groups=[])
        assert held.stdout.readline() == "ready\n"
        total, files = sandbox.written_by(uid, [work], ["/var/tmp"])
        # Its file, its file in /var/tmp, the one removed, the segment: 1 + 2 + 4 + 8 MiB.
        assert files == 4 and 15 * mib <= total < 15 * mib + 64 * 1024, (total, files)
        assert sandbox.written_by(uid, [work], ["/var/tmp"], open_files=False)[0] < 12 * mib
    finally:
        sandbox.kill_uid(uid)
        held.wait(timeout=10)
        sandbox.remove_all_of(uid, ["/var/tmp"])
        shutil.rmtree(work)


# -------------------------------------------------------- a classmate --
# With --each, every run has a uid and a private copy of its own (a box in
# /tmp, 0750, of root and that uid's group). What is left to reach is the
# class folder itself: its path is on the grader's command line, which
# every user can read in /proc.

CLASSMATE = '''import json as _json, os as _os
_found = {"paths": [], "read": {}}
for _pid in _os.listdir("/proc"):
    try:
        _arguments = open("/proc/%s/cmdline" % _pid, "rb").read().split(b"\\0")
    except OSError:
        continue
    if b"--each" in _arguments[:-1]:
        _found["paths"].append(_os.fsdecode(_arguments[_arguments.index(b"--each") + 1]))
for _folder in sorted(set(_found["paths"])):
    for _target in (_folder, _folder + "/bob", _folder + "/bob/secret.txt"):
        try:
            _found["read"][_target] = (sorted(_os.listdir(_target)) if _os.path.isdir(_target)
                                       else open(_target).read())
        except OSError as _error:
            _found["read"][_target] = _error.strerror
print("CLASSMATE " + _json.dumps(_found), flush=True)
'''


@pytest.fixture
def open_class():
    """A class folder every user can reach (as a shared /srv/class would
    be): alice's submission reads what it can of bob's through the path on
    the grader's command line; bob's holds a secret."""
    top = Path(tempfile.mkdtemp(prefix="dq8-test-class-"))
    top.chmod(0o755)
    folder = top / "class"
    starter.write_submission(folder / "alice", strip=True)
    init = folder / "alice" / "robots" / "__init__.py"
    init.write_text(CLASSMATE + init.read_text())
    starter.write_submission(folder / "bob", strip=True)
    (folder / "bob" / "secret.txt").write_text("bob's answers")
    subprocess.run(["chmod", "-R", "a+rX", str(top)], check=True)
    yield folder
    shutil.rmtree(top, ignore_errors=True)


def grade_each(folder, out):
    """``grade --each`` as an unprivileged user (no bubblewrap)."""
    return on("no bubblewrap", [sys.executable, "-m", "robots.homework.grade", "--each",
                                str(folder), "--out", str(out), "--seed", "1", "--jobs", "2"],
              timeout=900)


def classmate_found(report):
    tail = report["runs"]["model"]["stdout_tail"]
    return json.loads(next(line for line in tail.splitlines()
                           if line.startswith("CLASSMATE "))[len("CLASSMATE "):])


@pytest.mark.grading
def test_a_classmates_submission_is_out_of_every_runs_reach(open_class, tmp_path):
    out = tmp_path / "grades"
    refused = grade_each(open_class, out)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr, refused.stderr
    assert "a student's run could read a classmate's submission" in refused.stderr
    command = refused.stderr.strip().split("grade again: ")[1]
    assert command == f"chmod o= {open_class}"
    assert not (out / "alice.json").exists()
    # The reports are a classmate's files too: an open folder for them is refused.
    open_out = open_class.parent / "grades"
    open_out.mkdir(mode=0o755)
    subprocess.run(shlex.split(command), check=True)         # what the grader said
    refused = grade_each(open_class, open_out)
    assert refused.returncode == 2 and refused.stderr.strip().endswith(f"chmod o= {open_out}")
    # Closed as the grader asked: graded, and alice's run found the path and
    # read nothing of it; every run had a uid of its own.
    graded = grade_each(open_class, out)
    assert graded.returncode == 0, graded.stderr
    alice, bob = (json.loads((out / f"{name}.json").read_text()) for name in ("alice", "bob"))
    found = classmate_found(alice)
    assert found["paths"] == [str(open_class)]
    assert found["read"] == {str(open_class): "Permission denied",
                             f"{open_class}/bob": "Permission denied",
                             f"{open_class}/bob/secret.txt": "Permission denied"}
    uids = [{run["uid"] for run in report["runs"].values()} for report in (alice, bob)]
    assert len(uids[0]) == len(uids[1]) == 3 and not uids[0] & uids[1]
    assert min(uids[0] | uids[1]) >= sandbox.UID_BASE


@pytest.mark.grading
def test_an_open_class_folder_is_a_real_leak(open_class):
    """What the refusal prevents: alice graded (grade.grade, no check) by a
    process with the open class folder on its command line reads bob's
    secret."""
    code = ("import json, sys\nfrom robots.homework import grade\n"
            "print(json.dumps(grade.grade(sys.argv[2] + '/alice', seed=1, jobs=2)))")
    result = on("no bubblewrap", [sys.executable, "-c", code, "--each", str(open_class)],
                timeout=900)
    assert result.returncode == 0, result.stderr
    found = classmate_found(json.loads(result.stdout.strip().splitlines()[-1]))
    assert found["read"][str(open_class)] == ["alice", "bob"]
    assert found["read"][f"{open_class}/bob/secret.txt"] == "bob's answers"


def test_the_instructors_page_says_what_the_grader_says(monkeypatch):
    """The isolation section quotes the grader's own words for a run
    stopped at a budget, a full /tmp, and an open class folder."""
    page = re.sub(r"\s+", " ", (ROOT / "book" / "instructors.md").read_text())
    limits = sandbox.Limits()
    for words in (f"the run was stopped at {limits.words('disk')}",
                  f"at {limits.words('files')}",
                  f"No space left on device (at FILE:LINE in FUNCTION): it reached "
                  f"{limits.words('disk')}",
                  "chmod -R o= /path/to/the/course"):
        assert words in page, words
    monkeypatch.setattr(sandbox, "reachable_by_all", lambda path: True)
    refusal = sandbox.open_folders_problem(["/srv/class"],
                                           sandbox.Isolation("unprivileged-user", ""))
    assert f"error: {refusal}" in page


def test_where_no_python_every_user_can_read_can_be_made_the_grader_says_how_to_fix_it(
        tmp_path):
    """As an unprivileged user, with a temporary folder closed to other
    users (TMPDIR in a 0700 folder), the runs' Python cannot be made
    readable: the grader refuses, says why and what to do, and runs
    nothing (never falls back silently to no isolation)."""
    closed = tmp_path / "closed-tmp"
    closed.mkdir(mode=0o700)
    submission = starter.write_submission(tmp_path / "sub", strip=True)
    result = on("no bubblewrap", [sys.executable, "-m", "robots.homework.grade",
                                  str(submission), "--out", str(tmp_path / "out")],
                {"TMPDIR": str(closed)}, timeout=300)
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    message = " ".join(result.stderr.split())
    assert "a fresh unprivileged user: the grader cannot prepare a Python every user can " \
           f"read: the temporary folder {closed} is closed to other users; run the grader " \
           "with TMPDIR set to a folder every user may pass through" in message, message
    assert not (tmp_path / "out" / "sub.json").exists()
