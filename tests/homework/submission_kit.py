"""What the homework tests share: submissions made from the reference by one
change, and a grading that also checks what every report must be.

A seeded submission is the reference solution in the starter's layout with
one text substitution, so it follows the reference when the reference
changes (a substitution that no longer applies fails loudly). Every grading
here draws the grader's own inputs from SEED, so that the outcome is
repeatable; ``test_grader.py`` checks that without a seed they are fresh.
"""
import re
import subprocess

from robots.homework import grade, report as reports, starter
from robots.homework.manifest import CRITERIA, PART_OF

#: The seed of the grader's own inputs in the tests.
SEED = 2026
ALL = {number for number, _, _ in CRITERIA}
NUMBER = {key: number for number, key, _ in CRITERIA}


def criteria(*keys):
    return {NUMBER[key] for key in keys}


#: The criteria of each part: a part's files that fail as a whole fail these.
PLANE_RUN = criteria(*(key for key, part in PART_OF.items() if part == "plane"))
SPHERE_RUN = criteria(*(key for key, part in PART_OF.items() if part == "sphere"))


def reference(folder):
    """The reference solution in the starter's layout."""
    return starter.write_submission(folder, strip=False)


def seed(folder, file, old, new=None):
    """Substitute ``new`` for ``old`` in ``file`` (or each pair of the list ``old``)."""
    path = folder / file
    text = path.read_text()
    for before, after in (old if new is None else [(old, new)]):
        assert text.count(before) == 1, (
            f"the reference changed: {before!r} is not found once in {file}")
        text = text.replace(before, after)
    path.write_text(text)
    return folder


def failed(report):
    return {c["number"] for c in report["criteria"] if not c["passed"]}


def reasons(report):
    return {c["number"]: c["reason"] for c in report["criteria"]}


CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f\x80-\x9f\u200e\u200f\u202a-\u202e\u2066-\u2069]")


def alive(report):
    """Processes still running from the report's runs, as ps sees them: by
    the unprivileged uid each sandboxed run had, unique to it. (Not by the
    run's PID namespace: once a namespace is gone its inode is given to the
    next one, maybe another test's; the grader holds each namespace open
    while it checks it, see sandbox.py.)"""
    uids = {str(run["uid"]) for run in report["runs"].values() if run["uid"]}
    listing = subprocess.run(["ps", "-e", "-o", "pid=,uid=,stat=,args="],
                             capture_output=True, text=True, check=True).stdout
    found = []
    for line in listing.splitlines():
        pid, uid, state = (line.split() + ["", "", ""])[:3]
        if uid in uids and not state.startswith("Z"):    # a zombie has ended
            found.append(line)
    return found


def graded(path, **options):
    """``grade.grade(path)`` with the tests' seed, and what every report must be:
    no control character, no scratch path of the grader, nothing left running."""
    options.setdefault("seed", SEED)
    options.setdefault("jobs", 3)
    report = grade.grade(path, **options)
    text = reports.format_report(report)
    assert not CONTROL.search(text), text
    assert "dq8-grade-" not in text, text
    assert [c["number"] for c in report["criteria"]] == sorted(ALL)
    for run in report["runs"].values():
        assert run["left_running"] == 0, run
    assert alive(report) == [], alive(report)
    return report
