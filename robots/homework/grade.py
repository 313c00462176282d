"""Grade DQ8 homework submissions: ``python -m robots.homework.grade FOLDER``.

A submission is a folder in the starter's layout (``python -m
robots.homework.starter``, the files of ``manifest.FILES``), or a zip of it.
``--each FOLDER`` grades every subfolder (or zip) of FOLDER, one student
each, ``--jobs`` runs at a time. The report prints one line per criterion,
PASS or FAIL with the reason; ``--out`` (default ``_build/grades``) receives
one JSON and one text report per submission and, with ``--each``,
``summary.csv`` and ``summary.json``.

How a submission is graded, and where each step lives:

1. It is taken in (``submissions.py``): copied fresh, without links,
   bytecode or tool folders, a zip checked before it is extracted.
2. The grader draws inputs the submission cannot know (``inputs.py``).
3. Five runs, each in its own sandbox (``sandbox.py``, ``runner.py``),
   answer the grader's calls (``conversation.py``, ``runs.py``): the model
   at the grader's configurations; for each part its DEFAULTS, its rows at
   the grader's configurations, and every step of the grader's own control
   loop (``loop.py``), each answer checked against the grader's own
   kinematics and rows before it is used; and each part's script, alone,
   with ``--figures DIR`` and parameters of the grader's.
4. Each criterion is judged from the grader's own runs with its own
   kinematics (``criteria.py``, ``rubric.py``, ``rows.py``, ``figures.py``);
   nothing a run says about a trajectory is believed. Every threshold comes
   from ``notebooks/solutions/homework_tolerances.py``, which the homework's
   statement quotes.
5. The report (``report.py``): one line per criterion, JSON, a class's summary.

This module is the entry point: one grading (:func:`grade`), a class
(:func:`grade_class`), and the command line.
"""
import argparse
import os
import shutil
import sys
import tempfile
import threading
import traceback
from concurrent.futures import ThreadPoolExecutor, as_completed
from pathlib import Path

from . import criteria, manifest, sandbox, submissions
from .inputs import draw_inputs
from .report import (all_failed, finish, format_report, grader_failure, metres, printable,
                     write_report, write_summary)
from .runs import KINDS, sandboxed_run

#: Wall-clock limit of each run [s]: a guard against a run that never ends;
#: the reference needs a few seconds alone, a minute on a loaded machine
#: (each step of the grader's loop is a call to the run).
DEFAULT_TIME_LIMIT = 300.0
#: How many runs go at the same time (one per core).
DEFAULT_JOBS = max(1, os.cpu_count() or 1)


class SandboxUnavailable(RuntimeError):
    """The sandbox cannot run here, and grading without it was not asked for."""


#: How often Python's threads may take turns [s]. Each step of a run's loop
#: waits for an answer and then needs the interpreter at once; at Python's
#: 5 ms a step would wait for the other run's thread that long.
SWITCH_INTERVAL = 1e-4


def grade(path, time_limit=DEFAULT_TIME_LIMIT, jobs=DEFAULT_JOBS, sandboxed=True,
          seed=None, slots=None, inputs=None):
    """Grade one submission (folder or zip); returns the report as a dict.

    :param time_limit: wall-clock limit of each run [s].
    :param jobs: how many of the five runs go at the same time.
    :param sandboxed: False only with the explicit ``--no-sandbox``; every
        report then carries :data:`sandbox.NO_SANDBOX_WARNING`.
    :param seed: draw the grader's inputs from it (to reproduce a grading).
    :param slots: a semaphore shared by the submissions graded at the same
        time, so that at most so many runs go at once.
    :raises SandboxUnavailable: if the sandbox is asked for and cannot run.
    """
    if sandboxed:
        why = sandbox.probe()
        if why:
            raise SandboxUnavailable(f"{why}: {sandbox.INSTALL}")
    inputs = inputs or draw_inputs(seed)
    sys.setswitchinterval(SWITCH_INTERVAL)
    report = {"submission": printable(path), "sandboxed": sandboxed,
              "warnings": [] if sandboxed else [sandbox.NO_SANDBOX_WARNING],
              "notes": [], "inputs": inputs.summary(), "runs": {}}
    report["notes"].append(
        "the grader's own targets: part 1 " + ", ".join(map(metres, inputs.plane_targets))
        + "; part 2 " + ", ".join(map(metres, inputs.sphere_targets)))
    slots = slots or threading.BoundedSemaphore(jobs)
    box = sandbox.Sandbox(enabled=sandboxed)
    # Which isolation (sandbox.py's mode and sentence), in every report.
    report["isolation"] = {"mode": box.mode, "description": box.description}
    with tempfile.TemporaryDirectory(prefix="dq8-grade-") as scratch:
        scratch = Path(scratch)
        try:
            intake = submissions.take_in(path, scratch)
        except submissions.Refused as refused:
            report["criteria"] = all_failed(str(refused))
            return finish(report)
        report["notes"] += [printable(note) for note in intake.notes]
        missing = [file.path for file in manifest.FILES if not (intake.folder / file.path).is_file()]
        if missing:
            report["notes"].append(f"missing files: {', '.join(missing)}")

        def one(kind):
            copy = scratch / kind / "submission"
            shutil.copytree(intake.folder, copy)     # a fresh copy for each run
            with slots:
                return sandboxed_run(box, kind, copy, scratch / kind / "run", time_limit,
                                     inputs, report.setdefault("grader_errors", []),
                                     None if sandboxed else str(copy))

        with ThreadPoolExecutor(max_workers=min(jobs, len(KINDS))) as pool:
            runs = dict(zip(KINDS, pool.map(one, KINDS)))
        report["runs"] = {kind: run.summary() for kind, run in runs.items()}
        for run in (runs["plane"], runs["sphere"]):     # the model's: criterion 1
            why = run.import_failure()
            if why:
                report["notes"].append(f"{run.label}: importing its files failed: {why}")
        kinematics = runs["model"].steps.get("kinematics")
        if kinematics is not None and not kinematics.get("ok"):
            text = str((kinematics.get("error") or {}).get("error", ""))
            for kind, run in runs.items():
                if kind != "model":
                    run.model_failure = text or None
        checks = criteria.checks(runs, inputs)
        judged = []
        for number, key, description in manifest.CRITERIA:
            try:
                passed, reason = checks[key]()
            except Exception as error:  # noqa: BLE001 - the grader must not crash
                passed, reason = False, (
                    f"the grader could not check this ({type(error).__name__}: "
                    f"{error}); please report it with the submission")
                report.setdefault("grader_errors", []).append(traceback.format_exc())
            if missing and not passed:
                reason += f" [missing files: {', '.join(missing)}]"
            judged.append({"number": number, "key": key, "criterion": description,
                           "passed": bool(passed), "reason": printable(reason)})
        report["criteria"] = judged
    return finish(report)


def grade_class(folder, out, time_limit, jobs, sandboxed, seed=None):
    """Grade every entry of a class folder, ``jobs`` runs at a time; reports
    are printed as they are done, and every entry is in the summary.

    :raises SandboxUnavailable: if a run could read the class folder or the
        reports (sandbox.open_folders_problem).
    """
    if sandboxed:
        private_folder(out)
        why = sandbox.open_folders_problem([folder, out], sandbox.detect())
        if why:
            raise SandboxUnavailable(why)
    entries = submissions.class_entries(folder)
    slots = threading.BoundedSemaphore(jobs)
    reports = {}

    def one(entry):
        try:
            return grade(entry.path, time_limit, jobs, sandboxed, seed, slots)
        except SandboxUnavailable:
            raise
        except Exception as error:  # noqa: BLE001 - one submission must not stop the rest
            return grader_failure(entry.path.name, error)

    graded = [entry for entry in entries if entry.skipped is None]
    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        futures = {pool.submit(one, entry): entry for entry in graded}
        for future in as_completed(futures):
            entry = futures[future]
            report = reports[entry.name] = future.result()
            print(format_report(report) + "\n", flush=True)
            write_report(report, out, entry.name)
    rows = [(entry, reports.get(entry.name)) for entry in entries]
    write_summary(rows, out)
    for entry, report in rows:
        shown = printable(entry.path.name)
        if report is None:
            print(f"{shown:30} skipped: {entry.skipped}")
        else:
            print(f"{shown:30} {report['passed']}/{report['total']}  ({entry.name}.txt)")
    return rows


def private_folder(path):
    """Make the reports' folder, closed to other users, if it is not there yet."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.mkdir(mode=0o700, exist_ok=True)


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m robots.homework.grade",
        description="Grade DQ8 homework submissions, each in a sandbox: one line per "
                    "criterion, PASS or FAIL with the reason, and a JSON report.")
    parser.add_argument("submission", nargs="?", type=Path,
                        help="one submission: a folder in the starter's layout, or its zip")
    parser.add_argument("--each", metavar="FOLDER", type=Path,
                        help="grade every subfolder or zip of FOLDER, one student each")
    parser.add_argument("--out", type=Path, default=manifest.ROOT / "_build" / "grades",
                        help="where the reports go (default: _build/grades)")
    parser.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT,
                        metavar="SECONDS",
                        help="wall-clock limit of each run (default: %(default)g)")
    parser.add_argument("--jobs", type=int, default=DEFAULT_JOBS, metavar="N",
                        help="runs at the same time, over the students of --each "
                             "(default: %(default)s, the number of cores)")
    parser.add_argument("--seed", type=int, metavar="N",
                        help="draw the grader's own inputs from N (to reproduce a "
                             "grading; by default they are fresh each time)")
    parser.add_argument("--no-sandbox", action="store_true",
                        help="run the submissions WITHOUT the sandbox, with your "
                             "permissions (every report then says so)")
    args = parser.parse_args(argv)
    if (args.submission is None) == (args.each is None):
        parser.error("give one submission folder, or --each FOLDER (not both)")
    if not args.time_limit > 0:
        parser.error("--time-limit must be > 0")
    if args.jobs < 1:
        parser.error("--jobs must be at least 1")
    if args.each is not None and not args.each.is_dir():
        parser.error(f"--each {args.each}: not a folder")
    if args.submission is not None and not (args.submission.exists()
                                            or args.submission.is_symlink()):
        parser.error(f"{args.submission}: no such file or folder")
    if not args.no_sandbox:
        why = sandbox.probe()
        if why:
            parser.exit(2, f"error: the grader runs every submission in a sandbox, but "
                           f"{why}: {sandbox.INSTALL}\n")
    else:
        print(sandbox.NO_SANDBOX_WARNING, file=sys.stderr)
    sandboxed = not args.no_sandbox
    try:
        if args.each is not None:
            try:
                grade_class(args.each, args.out, args.time_limit, args.jobs, sandboxed,
                            args.seed)
            except SandboxUnavailable as error:
                parser.exit(2, f"error: {error}\n")
        else:
            if sandboxed:
                private_folder(args.out)
                why = sandbox.open_folders_problem([args.out], sandbox.detect())
                if why:
                    parser.exit(2, f"error: {why}\n")
            try:
                report = grade(args.submission, args.time_limit, args.jobs, sandboxed,
                               args.seed)
            except SandboxUnavailable:
                raise
            except Exception as error:  # noqa: BLE001 - report it, as for a class
                report = grader_failure(args.submission, error)
            print(format_report(report), flush=True)
            name = submissions.report_name(args.submission)
            write_report(report, args.out, name)
    except OSError as error:
        sys.exit(f"error: cannot write the reports into {args.out} ({error.strerror})")
    print(f"reports written to {args.out}")


if __name__ == "__main__":
    main()
