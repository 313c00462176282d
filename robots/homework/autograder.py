"""The homework's Gradescope autograder.

``python -m robots.homework.autograder build [FOLDER]`` (``make autograder``)
writes ``FOLDER/autograder.zip`` (default ``_build/autograder``), to upload
as a Gradescope programming assignment's autograder. It holds:

- ``setup.sh``: run once by Gradescope to build the image, on its Ubuntu
  22.04 or 24.04 base image: bubblewrap, a Python of 3.11 or newer (the
  image's own where it has one, as 24.04's 3.12; else Python 3.12 from the
  deadsnakes archive, as on 22.04, whose 3.10 has no wheels of the pins),
  and in a virtual environment exactly the packages a submission may import
  (``manifest.PACKAGES``, pinned as in the course's ``requirements.txt``),
  the ones the local sandbox shows; then matplotlib's font list for every
  grading (``autograder fonts``: ``FONT_LIST``);
- ``run_autograder``: run for each submission: grades
  ``/autograder/submission`` and writes ``/autograder/results/results.json``
  in Gradescope's format, one test per criterion;
- ``grader/``: this package's grader and the homework's numbers
  (``homework_tolerances.py``). Not the reference solution, not the
  course's robot models, not the starter generator;
- ``README.txt``: the upload steps.

``python -m robots.homework.autograder run [--root ROOT]`` is what
``run_autograder`` calls. It isolates each run as the container allows
(:func:`robots.homework.sandbox.detect`: on Gradescope, Docker without
``CAP_SYS_ADMIN``, that is a fresh unprivileged user per run), says which in
the output and in ``extra_data``, closes all of ``/autograder`` but the venv
to other users before any run, and writes ``results.json`` only once every
process of every run is dead. Where no isolation is possible it grades
nothing: it never runs a submission as root unisolated.
"""
import argparse
import json
import os
import re
import sys
import textwrap
import zipfile
from pathlib import Path

from . import grade, manifest, report as reports, sandbox
from .fonts import load_font_list, save_font_list

HERE = Path(__file__).resolve().parent
#: The modules of this package the bundle carries: those that grade, and this one.
GRADER_FILES = manifest.GRADER_MODULES + ("autograder.py",)
#: What the bundle installs: the packages a submission may import (the
#: grader needs no other).
PACKAGES = manifest.PACKAGES
#: The criteria that judge the grader's hidden inputs (its configurations,
#: targets, cube, sphere, gain and figure parameters): ``build --after-due-date`` shows them to
#: students only after the due date.
HIDDEN_INPUT_CRITERIA = ("model", "plane_rows", "cube", "cube_ends", "plane_figures",
                         "sphere_row", "sphere", "sphere_targets", "sphere_figures")
#: What of /autograder other users may still read once grading starts: the
#: venv, the runs' Python. All else (the grader in source/, the submission,
#: results/, submission_metadata.json with the students' names) is root's.
OPEN = ("venv",)
#: matplotlib's font list as the runs see the fonts, built once by setup.sh
#: (``autograder fonts``) in source/: without it, every grading builds it
#: again in a run of its own (about 3.5 s here, twice that on half a CPU).
FONT_LIST = "font-list.json"

STUB_INIT = '''"""The DQ8 homework's grader, alone: this bundle has none of the course's
robot models (a submission brings its own ``robots`` package)."""
'''

SETUP = """#!/usr/bin/env bash
# Gradescope runs this once, as root, to build the autograder's image (Ubuntu
# 22.04 or 24.04): bubblewrap, a Python >= 3.11 and the homework's packages.
# (DQ8_AUTOGRADER_ROOT lets the course's tests run it in a simulated layout.)
set -euo pipefail
ROOT="${DQ8_AUTOGRADER_ROOT:-/autograder}"
cd "$ROOT/source"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq python3 python3-venv bubblewrap

# The first Python of 3.11 or newer on PATH (the pins have no wheels for 3.10).
find_python() {
    local candidate
    for candidate in python3 python3.13 python3.12 python3.11; do
        if command -v "$candidate" >/dev/null &&
                "$candidate" -c 'import sys; sys.exit(sys.version_info < (3, 11))'; then
            echo "$candidate"
            return 0
        fi
    done
    return 1
}

if ! PYTHON=$(find_python); then
    # Ubuntu 22.04: Python 3.10. Python 3.12 (24.04's own) from deadsnakes.
    echo "setup.sh: $(python3 -V 2>&1) is too old for the pins: installing Python 3.12 from ppa:deadsnakes/ppa"
    apt-get install -y -qq software-properties-common
    add-apt-repository -y ppa:deadsnakes/ppa
    apt-get update -qq
    apt-get install -y -qq python3.12 python3.12-venv
    PYTHON=$(find_python) || { echo "setup.sh: no Python >= 3.11 after installing python3.12" >&2; exit 1; }
fi
if ! "$PYTHON" -c 'import ensurepip' 2>/dev/null; then
    apt-get install -y -qq "$PYTHON-venv"
fi
echo "setup.sh: $("$PYTHON" -V 2>&1) ($(command -v "$PYTHON"))"
"$PYTHON" -m venv "$ROOT/venv"
"$ROOT/venv/bin/python" -m pip install --quiet --upgrade pip
"$ROOT/venv/bin/python" -m pip install --quiet -r requirements.txt
# matplotlib's font list, built once for every grading (a grading without
# it builds its own: a few seconds of each submission's time).
(cd "$ROOT/source/grader" && "$ROOT/venv/bin/python" -m robots.homework.autograder fonts --root "$ROOT") ||
    echo "setup.sh: no font list built here: each grading will build its own"
"""

RUN = """#!/usr/bin/env bash
# Gradescope runs this for each submission: it grades /autograder/submission
# into /autograder/results/results.json. (DQ8_AUTOGRADER_ROOT and
# DQ8_AUTOGRADER_PYTHON let the course's tests run it in a simulated layout.)
set -euo pipefail
ROOT="${DQ8_AUTOGRADER_ROOT:-/autograder}"
PYTHON="${DQ8_AUTOGRADER_PYTHON:-$ROOT/venv/bin/python}"
cd "$ROOT/source/grader"
exec "$PYTHON" -m robots.homework.autograder run --root "$ROOT" OPTIONS
"""

README = """DQ8 homework: the Gradescope autograder

1. On Gradescope, create a Programming Assignment (Autograder) with
   {total} points, one a criterion.
2. In its Configure Autograder page, choose the base image Ubuntu 24.04
   (22.04 works too: setup.sh then installs Python 3.12), upload this zip
   as it is (setup.sh and run_autograder at its root), and build the image
   (a few minutes: bubblewrap, Python and the packages of
   requirements.txt).
3. Test it with the starter, which must score 0, and with a correct
   submission: a zip of the folder, or its files with the robots/ folder.
4. Students upload their folder (or its zip). Each run is isolated as the
   container allows (on Gradescope: a fresh unprivileged user per run); the
   output's first line and extra_data.isolation say which.

{imports}
"""

class BundleError(ValueError):
    """The autograder cannot be written (a package missing from the pins)."""


def requirements():
    """The bundle's requirements.txt: the homework's packages at the course's
    pins, and what they need at the versions installed here, so that
    Gradescope installs the very distributions the local sandbox shows."""
    pins = {}
    for line in (manifest.ROOT / "requirements.txt").read_text().splitlines():
        match = re.match(r"^([A-Za-z0-9_.-]+)==(\S+)", line.strip())
        if match:
            pins[sandbox._key(match[1])] = match[2]
    missing = [name for name in PACKAGES if sandbox._key(name) not in pins]
    if missing:
        raise BundleError(f"requirements.txt pins none of {', '.join(missing)}")
    try:
        found = sandbox.distributions(PACKAGES)
    except sandbox.SandboxError as error:
        raise BundleError(str(error)) from None
    lines = []
    for key, distribution in sorted(found.items()):
        version = distribution.version
        if key in pins and pins[key] != version:
            raise BundleError(f"{key} {version} is installed, requirements.txt pins "
                              f"{pins[key]}: run make setup")
        lines.append(f"{distribution.metadata['Name']}=={version}\n")
    return "".join(lines)


def _add(bundle, name, data, executable=False):
    entry = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
    entry.external_attr = (0o755 if executable else 0o644) << 16
    bundle.writestr(entry, data, zipfile.ZIP_DEFLATED)


def imports_line():
    """The packages a submission may import, by their import names."""
    return ", ".join(manifest.IMPORT_NAMES[name] for name in PACKAGES)


def build(folder, after_due_date=False):
    """Write ``folder/autograder.zip``; returns its path. ``after_due_date``:
    the criteria on hidden inputs are shown only after the due date."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    archive = folder / "autograder.zip"
    options = "--after-due-date" if after_due_date else ""
    with zipfile.ZipFile(archive, "w") as bundle:
        _add(bundle, "setup.sh", SETUP, executable=True)
        _add(bundle, "run_autograder", RUN.replace("OPTIONS", options).replace(
            ' --root "$ROOT" \n', ' --root "$ROOT"\n'), executable=True)
        _add(bundle, "requirements.txt", requirements())
        _add(bundle, "README.txt", README.format(
            total=len(manifest.CRITERIA), imports=textwrap.fill(
                f"Students may import only {imports_line()} and the standard "
                f"library (what the bundle installs).", 76)))
        _add(bundle, "grader/robots/__init__.py", STUB_INIT)
        for name in GRADER_FILES:
            _add(bundle, f"grader/robots/homework/{name}", (HERE / name).read_bytes())
        _add(bundle, "grader/" + manifest.TOLERANCES.relative_to(manifest.ROOT).as_posix(),
             manifest.TOLERANCES.read_bytes())
    return archive


def results(report, header, isolation, after_due_date=False):
    """Gradescope's results.json (its documented format): the score, one
    test per criterion (score, max_score, status, name, number, output,
    visibility), and the isolation in ``extra_data``."""
    tests = []
    for c in report["criteria"]:
        hidden = after_due_date and c["key"] in HIDDEN_INPUT_CRITERIA
        tests.append({"name": f"{c['number']} {c['key']}: {c['criterion']}",
                      "number": str(c["number"]),
                      "score": 1 if c["passed"] else 0, "max_score": 1,
                      "status": "passed" if c["passed"] else "failed",
                      "output": c["reason"],
                      "visibility": "after_due_date" if hidden else "visible"})
    output = header + report.get("warnings", []) + [
        f"note: {note}" for note in report.get("notes", [])]
    return {"score": report["passed"], "output": "\n".join(output),
            "visibility": "visible", "stdout_visibility": "hidden",
            "extra_data": {"isolation": isolation.mode,
                           "isolation_description": isolation.description},
            "tests": tests}


def close_to_others(root):
    """Everything in ``root`` but OPEN readable by root only, ``root``
    itself only to pass through."""
    root.chmod(root.stat().st_mode & ~0o007 | 0o001)
    for path in root.iterdir():
        if path.name not in OPEN and not path.is_symlink():
            path.chmod(path.stat().st_mode & ~0o007)


def run(root, after_due_date=False):
    """Grade ``root/submission`` into ``root/results/results.json``."""
    root = Path(root)
    out = root / "results"
    out.mkdir(parents=True, exist_ok=True)
    isolation = sandbox.detect()
    header = [f"isolation: {isolation.mode}: {isolation.description}"]
    if os.geteuid() == 0:
        close_to_others(root)
    # For the instructor (Gradescope shows the autograder's stdout to them only).
    fonts_from_setup = load_font_list(root / "source" / FONT_LIST, isolation.mode)
    print("font list: " + ("the one setup.sh built" if fonts_from_setup else
                           "built for this grading (setup.sh built none for this isolation)"))
    if isolation.mode == "none":
        # Never run a submission as root without isolation.
        reason = (f"not graded: the autograder cannot isolate a submission in this "
                  f"container ({isolation.description}); tell your instructor")
        report = {"submission": "submission", "warnings": [], "notes": [],
                  "criteria": reports.all_failed(reason)}
        reports.finish(report)
    else:
        try:
            report = grade.grade(root / "submission")
        except Exception as error:  # noqa: BLE001 - the student must get a result
            report = reports.grader_failure("submission", error)
        report["submission"] = "submission"
    # Every run's processes are dead by now (Sandbox.run returns only then):
    # nothing of the submission's can rewrite what is written next.
    written = out / ".results.json.part"
    written.write_text(json.dumps(results(report, header, isolation, after_due_date),
                                  indent=2))
    written.replace(out / "results.json")
    print("\n".join(header + [reports.format_report(report)]))
    return report


def fonts(root):
    """Build the font list for the runs of this machine into
    ``root/source/FONT_LIST`` (setup.sh does, once)."""
    isolation = sandbox.detect()
    if isolation.mode == "none":
        sys.exit(f"no font list: the autograder cannot isolate a run here "
                 f"({isolation.description})")
    mode = save_font_list(Path(root) / "source" / FONT_LIST,
                                sandbox.Sandbox(isolation=isolation), grade.DEFAULT_TIME_LIMIT)
    if mode is None:
        sys.exit("no font list: its run gave none")
    print(f"wrote the font list for the isolation {mode}")


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m robots.homework.autograder",
        description="The DQ8 homework's Gradescope autograder: build its zip, or "
                    "run it on a submission.")
    commands = parser.add_subparsers(dest="command", required=True)
    make = commands.add_parser("build", help="write autograder.zip")
    make.add_argument("folder", nargs="?", type=Path,
                      default=manifest.ROOT / "_build" / "autograder",
                      help="where to write it (default: _build/autograder)")
    grade_one = commands.add_parser("run", help="grade ROOT/submission into "
                                                "ROOT/results/results.json")
    grade_one.add_argument("--root", type=Path, default=Path(
        os.environ.get("DQ8_AUTOGRADER_ROOT", "/autograder")),
        help="Gradescope's folder (default: /autograder)")
    for command in (make, grade_one):
        command.add_argument("--after-due-date", action="store_true",
                             help="show the criteria on the grader's hidden inputs "
                                  "only after the due date")
    font_list = commands.add_parser("fonts", help="build matplotlib's font list for "
                                                  "every grading (setup.sh does)")
    font_list.add_argument("--root", type=Path, default=Path(
        os.environ.get("DQ8_AUTOGRADER_ROOT", "/autograder")),
        help="Gradescope's folder (default: /autograder)")
    args = parser.parse_args(argv)
    if args.command == "fonts":
        return fonts(args.root)
    if args.command == "build":
        try:
            archive = build(args.folder, args.after_due_date)
        except (BundleError, OSError) as error:
            sys.exit(f"error: cannot write the autograder: {error}")
        print(f"wrote {archive}")
    else:
        run(args.root, args.after_due_date)


if __name__ == "__main__":
    main()
