"""One run of the grader's Sandbox on a submission that leaves a process
behind (or hangs), with a pipe the runner inherits (``pass_fds``) and a
``talk`` that reads it: what the test of each simulated machine looks at.

``DQ8_TEST_MARK=MARK python isolation_run.py lingering|hanging|privileges TIME_LIMIT
SANDBOXED``: prints one JSON line (the mark is not in this process's own
command line, so that only the submission's processes carry it).
"""
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from isolation_kit import hanging, lingering, privileges, processes_with  # noqa: E402

from robots.homework import conversation, sandbox  # noqa: E402

kind, time_limit, sandboxed = sys.argv[1], float(sys.argv[2]), sys.argv[3] == "1"
mark = os.environ.pop("DQ8_TEST_MARK")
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
        "hanging": lambda: hanging(theirs), "privileges": lambda: privileges(theirs)}[kind]()
(submission / "robots" / "__init__.py").write_text(code)

box = sandbox.Sandbox(enabled=sandboxed)
heard = []


conversation = conversation.Conversation()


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


fds = conversation.runner_fds()
started = time.monotonic()
outcome = box.run(dict(kind="model", **fds), submission, work / "run", time_limit=time_limit,
                  pass_fds=(theirs, *fds.values()), talk=talk)
conversation.close()
alive_at_return = processes_with(mark)
# What is left of the run would write meanwhile: wait a second, or while it
# lives and has not written (unisolated, it does; a guard of 60 s, under load).
waited = time.monotonic()
while time.monotonic() - waited < (1.0 if sandboxed else 60.0):
    if not sandboxed and (target.read_text() != "graded\n" or not processes_with(mark)):
        break
    time.sleep(0.05)
print(json.dumps({
    "mode": box.mode, "description": box.description, "probe": sandbox.probe(),
    "heard": heard, "alive_at_return": alive_at_return,
    "alive_later": processes_with(mark), "target": target.read_text(),
    "exit_code": outcome.exit_code, "timed_out": outcome.timed_out,
    "start_error": outcome.start_error, "uid": outcome.uid,
    "seconds": time.monotonic() - started, "records": outcome.records}))
