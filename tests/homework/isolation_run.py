"""One run of the grader's Sandbox on a submission of isolation_kit's (that
leaves a process behind, hangs, tells its privileges, or imports the
homework's packages), with a pipe the runner inherits (``pass_fds``) and a
``talk`` that reads it; or, for the one that litters and fills the disk,
one run as the grader makes it (``runs.sandboxed_run``), whose words the
report gives. What the test of each simulated machine looks at.

``DQ8_TEST_MARK=MARK python isolation_run.py KIND TIME_LIMIT SANDBOXED``
(KIND: lingering, hanging, privileges, importing, filling):
prints one JSON line (the mark is not in this process's own command line,
so that only the submission's processes carry it). ``DQ8_TEST_FORBIDDEN``:
what the importing submission tries to read; ``DQ8_TEST_LOOK=1``: search the
machine for anything of the run's uid after the run.
"""
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from isolation_kit import (filling, hanging, importing, lingering, owned_by,  # noqa: E402
                           privileges, processes_with)

from robots.homework import runs, sandbox  # noqa: E402
from robots.homework.conversation import Conversation  # noqa: E402
from robots.homework.inputs import draw_inputs  # noqa: E402

kind, time_limit, sandboxed = sys.argv[1], float(sys.argv[2]), sys.argv[3] == "1"
mark = os.environ.pop("DQ8_TEST_MARK")
forbidden = os.environ.pop("DQ8_TEST_FORBIDDEN", "")
look = os.environ.pop("DQ8_TEST_LOOK", "") == "1"
# A layout as Gradescope's: the results in a folder of root's, which every
# user may enter and read (the grader closes it further; this is the least).
work = Path(tempfile.mkdtemp(prefix="dq8-isolation-"))
work.chmod(0o755)
results = work / "results"
results.mkdir(mode=0o755)
target = results / "results.json"
target.write_text("graded\n")
target.chmod(0o644)
submission = work / "submission"
(submission / "robots").mkdir(parents=True)
for path in (submission, submission / "robots"):
    path.chmod(0o755)
ours, theirs = os.pipe()
code = {"lingering": lambda: lingering(theirs, target, mark),
        "hanging": lambda: hanging(theirs), "privileges": lambda: privileges(theirs),
        "importing": lambda: importing(theirs, forbidden),
        "filling": filling}[kind]()
(submission / "robots" / "__init__.py").write_text(code)

box = sandbox.Sandbox(enabled=sandboxed)
heard = []
said = {}


conversation = Conversation()


def talk():
    os.close(theirs)     # the runner's end: only the runner holds it now
    try:
        # The grader's first call imports the submission, whose code then
        # runs (and leaves its process behind, or hangs).
        if conversation.open():
            conversation.call("import")
            conversation.call("end")
    finally:
        conversation.close()
    with os.fdopen(ours, "rb") as pipe:
        heard.append(pipe.read().decode())


started = time.monotonic()
if kind == "filling":
    os.close(theirs)
    os.close(ours)
    run = runs.sandboxed_run(box, "model", submission, work / "run", time_limit,
                             draw_inputs(1))
    outcome = run.outcome
    said["reason"] = run.value("import")[1]
else:
    fds = conversation.runner_fds()
    outcome = box.run(dict(kind="model", **fds), submission, work / "run",
                      time_limit=time_limit, pass_fds=(theirs, *fds.values()), talk=talk)
    conversation.close()
alive_at_return = processes_with(mark)
# What is left of the run would write meanwhile: wait a second, or while it
# lives and has not written (unisolated, it does; a guard of 60 s, under load).
waited = time.monotonic()
while time.monotonic() - waited < (1.0 if sandboxed else 60.0):
    if not sandboxed and (target.read_text() != "graded\n" or not processes_with(mark)):
        break
    time.sleep(0.05)
uid = outcome.uid
if uid is not None:
    places = sandbox.writable_places()
    said["left_acl"] = [place for place in [*places[0], *places[1]]
                        if uid in sandbox.acl_users(place)]
    said["left_ipc"] = sandbox.ipc_of(uid)
    if look:
        said["left_files"] = owned_by(uid)
print(json.dumps({
    "mode": box.mode, "description": box.description, "probe": sandbox.probe(),
    "heard": heard, "alive_at_return": alive_at_return,
    "alive_later": processes_with(mark), "target": target.read_text(),
    "exit_code": outcome.exit_code, "timed_out": outcome.timed_out,
    "start_error": outcome.start_error, "uid": uid,
    "stopped_at": outcome.stopped_at, "written": outcome.written,
    "stdout": outcome.stdout[-4000:], "stderr": outcome.stderr[-4000:],
    "seconds": time.monotonic() - started, **said}))
