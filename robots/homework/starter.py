"""The homework's starter files, generated from the reference solution.

Run ``python -m robots.homework.starter [FOLDER]`` (or ``make starter``): it writes
the folder ``dq8_homework_starter`` and its zip into FOLDER (default
``_build/starter``). Students fill in the folder and hand it back; the grader
(``python -m robots.homework.grade``) expects the same layout.

The reference files mark the student's work with comment pairs::

    # BEGIN SOLUTION: what to write, in one line
    ... reference code ...
    # END SOLUTION

In the starter a marked region inside a function becomes
``raise NotImplementedError("<function>: <what to write>")``; a region at
module level is dropped. ``# STARTER: code`` lines inside a region give the
starter's code instead (as comments, they do nothing in the reference).
``# BEGIN REFERENCE ONLY`` ... ``# END REFERENCE ONLY`` regions are dropped
from every file, also from those handed out otherwise unchanged. A
module docstring that explains the solution is cut after its "The task."
paragraph, and every docstring gets a "What you write" list of the stubs.

Why a small script rather than nbgrader or otter-grader: those target
notebooks, with their own assignment formats and servers, and the homework
is four plain Python files; the markers are all this needs.
"""
import argparse
import ast
import re
import shutil
import sys
import textwrap
import zipfile
from pathlib import Path

from . import manifest, selfcheck_build

STARTER_NAME = "dq8_homework_starter"

#: robots/__init__.py of a submission: the scripts' ``from robots import
#: VS050RobotDH`` then finds the student's model, not the course's.
PACKAGE_INIT = '''"""Your model of the DQ8 homework. The scripts next to this folder import
``VS050RobotDH`` from here (``from robots import VS050RobotDH``), so run them
from the folder that holds this ``robots`` folder."""
from robots.vs050 import VS050RobotDH

__all__ = ["VS050RobotDH"]
'''

#: Paragraphs of a reference module docstring that the starter keeps: the
#: task and the interface the grader calls. The rest explains the solution.
KEPT = ("The task.", "What the grader calls")


def pinned(name):
    """``name==version`` as requirements.txt pins it (the course's tested
    release), or just ``name`` if it is not pinned there."""
    requirements = manifest.ROOT / "requirements.txt"
    if requirements.is_file():
        for line in requirements.read_text().splitlines():
            if line.split("==")[0].strip().lower() == name:
                return line.split("#")[0].strip()
    return name


def criteria_lines(t):
    """One line per criterion of the grader (manifest.CRITERIA, in its order),
    with the numbers it judges by."""
    window = f"{t.SMOOTHNESS_WINDOW} steps ({1e3 * t.SMOOTHNESS_WINDOW * t.TAU:.0f} ms)"
    figures = (f"each curve with one point per sample (at least {t.FIGURE_POINTS} points), "
               f"showing what the grader's own run shows within {t.FIGURE_TOLERANCE:.0%} "
               f"of its largest value, whatever the plot type; the grader runs the script "
               f"alone, with --gain, --damping and --vfi-gain of its own, and compares the "
               f"figures with its own run for those values;")
    smooth = (f"on the homework's own targets, no joint velocity changes by more than "
              f"{t.MAX_VELOCITY_CHANGE:g} rad/s within any {window}, the changes of each "
              f"step added up (the steps where a new target takes over left out);")
    return [
        f"the model: fkm(q) and pose_jacobian(q) within {t.GEOMETRY_TOLERANCE:g} m of the "
        f"DH table with the 20 cm shaft, at random configurations (write pi as numpy's pi);",
        f"part 1, the planes: six faces of the cube with inward unit normals, to "
        f"{t.GEOMETRY_TOLERANCE:g} m;",
        f"part 1, the rows: plane_constraint, called with a robot, a cube and a VFI gain of "
        f"the grader's, at configurations of its own, gives one VFI row per plane, in any "
        f"order and each scaled by any positive factor, to {t.ROW_TOLERANCE:g} per entry of "
        f"a row scaled to unit length;",
        f"part 1, the cube: the tip's signed distance to each face never below "
        f"-{1e3 * t.CONSTRAINT_TOLERANCE:g} mm;",
        f"part 1, reached: every segment ends with the tip within "
        f"{1e3 * t.END_POINT_TOLERANCE:g} mm of its target, or of the cube's point nearest "
        f"to it when the target lies outside the cube;",
        f"part 1, the figures: {figures}",
        f"part 1, smooth: {smooth}",
        f"part 2, the row: sphere_constraint, called the same way with a sphere of the "
        f"grader's, gives the line-to-point VFI row on the squared distance, to the same "
        f"{t.ROW_TOLERANCE:g};",
        f"part 2, the sphere: the shaft's line must come within the 5 mm sphere (find out "
        f"whether it starts inside; if not, it must first enter); once inside, it never "
        f"passes more than {1e3 * t.CONSTRAINT_TOLERANCE:g} mm beyond the 5 mm radius, and "
        f"its point nearest p2 lies on the 20 cm shaft;",
        f"part 2, reached: every segment ends with the tip within "
        f"{1e3 * t.END_POINT_TOLERANCE:g} mm of its target;",
        f"part 2, the figures: {figures}",
        f"part 2, smooth: {smooth[:-1]}.",
    ]


def readme():
    """The starter's README: the files, how to install and run them, and
    every number the grader judges with, taken from homework_tolerances.py."""
    t = manifest.load_tolerances()
    files = "\n".join(f"  {file.path:<34}{file.what}" for file in manifest.FILES)
    runs = "\n".join(f"  python {part.script} --figures figures"
                      for part in manifest.PARTS.values())
    criteria = criteria_lines(t)
    listed = "\n".join(textwrap.fill(f"- {text}", 76, subsequent_indent="  ")
                        for text in criteria)
    hidden = textwrap.fill(
        f"Every criterion on a motion is judged on the homework's targets and, but "
        f"for smooth, also on four targets of the grader's own, drawn afresh for "
        f"each grading, in the grader's own control loop: at every step it asks your "
        f"model for the pose and its Jacobian and your constraint for its rows, checks "
        f"each answer against its own computation (a mismatch stops that run, and says "
        f"at which step and in which call), and moves the robot with your DEFAULTS. "
        f"For part 1 the targets lie anywhere within {t.PLANE_TARGET_HALF_SIDE:g} m "
        f"of the cube's centre in each coordinate; for part 2 the first is the "
        f"homework's first, then three in the plane y = 0 with x from "
        f"{t.SPHERE_TARGET_X[0]:g} to {t.SPHERE_TARGET_X[1]:g} m and z from "
        f"{t.SPHERE_TARGET_Z[0]:g} to {t.SPHERE_TARGET_Z[1]:g} m. A motion that does not "
        f"approach its targets (each segment ending within "
        f"{1e3 * t.END_POINT_TOLERANCE:g} mm of where it should, or at most "
        f"{t.APPROACH_FRACTION:g} times as far from it as it started) earns no criterion "
        f"about its motion. Each part is judged on its own: a mistake in one part costs "
        f"nothing in the other.", 76)
    margins = textwrap.fill(
        "The rows are the VFIs as the homework states them: d_safe = 0 on each face of "
        "the cube, d_safe = the radius given for the sphere. A margin on d_safe (a "
        "smaller safe zone) is not part of the answer: the row criteria name it as a "
        "mistake, and the tolerances above already allow for the small crossings of "
        "discrete time that a margin would take away.", 76)
    check = textwrap.fill(
        "Check your work with python check.py, in this folder. It judges your files with "
        "the grader's own judge and numbers, criterion by criterion, on public inputs: "
        "your model at public configurations, your rows for the homework's cube and "
        "sphere and for moved ones with other VFI gains, your figures for public "
        "parameters, each against the values the grader's own code gives there (in "
        "dq8_check/, which holds no solution); and your motion, with your DEFAULTS on the "
        "homework's targets and on other public targets, as your own control loop runs "
        "it. What it does not check: the grader's own inputs, drawn afresh for each "
        "grading, nor the motion in the grader's own loop, which moves the robot by its "
        "own arithmetic with your gains (so a loop of yours that goes wrong costs the "
        "motion here, only the figures there). It builds your rows with your own robot, "
        "so fix criterion 1 first. You need not hand dq8_check/ in.", 76)
    install = " ".join(pinned(name) for name in ("dqrobotics", "dqrobotics-pyplot",
                                                  "quadprog", "numpy", "matplotlib"))
    return f"""DQ8 homework: starter files
===========================

The task is stated at the end of the lesson "Optimization-based robot
control" and in the docstring of each file. Fill in every place that raises
NotImplementedError (each says what to write). Keep the names and
signatures: the grader calls them (each part's docstring says which, and
how).

Choose the three parameters in vs050_common.py (DEFAULTS) yourself, and
justify them in the comment above DEFAULTS from what you measured: run your
choice and a few others, and compare what the criteria below measure.

{files}

Install (Python 3.11 or newer: the pinned numpy, matplotlib and quadprog
need it; the course is tested on 3.11). dqrobotics for Python 3.11 and
later exists only as pre-releases, so pip needs --pre:

  python3 -m venv .venv
  . .venv/bin/activate
  pip install --pre {install}

Run each part from this folder:

{runs}

{textwrap.fill("You may import " + ", ".join(manifest.IMPORT_NAMES.values()) + " and Python's standard library, nothing else: the grader has no other package.", 76)}

How it is graded
----------------

The grader runs your files in a sandbox (only your folder and Python: no
network, no course files) and judges {len(criteria)} criteria with these numbers,
all from homework_tolerances.py:

{listed}

{hidden}

{margins}

{check}

Hand in this whole folder (zipped), with the same file names.
"""


BEGIN = re.compile(r"^(?P<indent>[ \t]*)# BEGIN SOLUTION(?::\s*(?P<task>.*?))?\s*$")
END = re.compile(r"^[ \t]*# END SOLUTION\s*$")
STARTER_LINE = re.compile(r"^[ \t]*# STARTER: ?(?P<code>.*)$")
DEFINITION = re.compile(r"^(?P<indent>[ \t]*)(?:async\s+)?(?:def|class)\s+(?P<name>\w+)")


REFERENCE_BEGIN = re.compile(r"^[ \t]*# BEGIN REFERENCE ONLY\b")
REFERENCE_END = re.compile(r"^[ \t]*# END REFERENCE ONLY\s*$")


class StarterError(ValueError):
    """The starter cannot be generated: malformed markers, or missing reference files."""


def assigned_name(lines):
    """The name a module-level stub assigns (``DEFAULTS`` of ``DEFAULTS =
    ...``): its first line of code, comments skipped."""
    for line in lines:
        code = line.strip()
        if code and not code.startswith("#"):
            return code.split("=")[0].strip()
    raise StarterError(f"a module-level STARTER region assigns nothing: {lines!r}")


def enclosing_name(lines, index, indent):
    """Dotted name of the def/class around line ``index`` (``Class.method``)."""
    names, level = [], len(indent)
    for line in reversed(lines[:index]):
        match = DEFINITION.match(line)
        if match and len(match["indent"]) < level:
            names.append(match["name"])
            level = len(match["indent"])
            if level == 0:
                break
    return ".".join(reversed(names))


def strip_solution(text, source="file"):
    """The starter version of a reference file's text.

    :returns: (starter text, list of (name, task) of the stubbed regions).
    :raises StarterError: unbalanced or nested markers, or a stub without a task.
    """
    lines = text.splitlines(keepends=True)
    out, stubs = [], []
    index = 0
    while index < len(lines):
        begin = BEGIN.match(lines[index])
        if END.match(lines[index]):
            raise StarterError(f"{source}:{index + 1}: END SOLUTION without BEGIN")
        if not begin:
            out.append(lines[index])
            index += 1
            continue
        start, indent, task = index, begin["indent"], begin["task"]
        replacement = []
        index += 1
        while index < len(lines) and not END.match(lines[index]):
            if BEGIN.match(lines[index]):
                raise StarterError(f"{source}:{index + 1}: nested BEGIN SOLUTION")
            starter = STARTER_LINE.match(lines[index])
            if starter:
                replacement.append(f"{indent}{starter['code']}\n")
            index += 1
        if index == len(lines):
            raise StarterError(f"{source}:{start + 1}: BEGIN SOLUTION without END")
        index += 1  # the END line
        name = enclosing_name(lines, start, indent)
        if not task:
            raise StarterError(f"{source}:{start + 1}: say what to write: "
                              f"'# BEGIN SOLUTION: <task>'")
        if not replacement and name:
            message = f"{name}: {task} (not written yet)"
            replacement = [f"{indent}raise NotImplementedError({message!r})\n"]
        if replacement:  # a region dropped from the module is no work to list
            stubs.append((name or assigned_name(replacement), task))
        out.extend(replacement)
    return "".join(out), stubs


def strip_reference(text, source="file"):
    """``text`` without its ``# BEGIN REFERENCE ONLY`` ... ``# END REFERENCE
    ONLY`` regions, lines that the grader and instructors read but students
    are not handed (the reference's parameter ranges in
    homework_tolerances.py). Applies to every file of the starter, also to
    those handed out otherwise unchanged.

    :raises StarterError: unbalanced or nested markers.
    """
    out, inside = [], None
    for number, line in enumerate(text.splitlines(keepends=True), start=1):
        if REFERENCE_BEGIN.match(line):
            if inside:
                raise StarterError(f"{source}:{number}: nested BEGIN REFERENCE ONLY")
            inside = number
        elif REFERENCE_END.match(line):
            if not inside:
                raise StarterError(f"{source}:{number}: END REFERENCE ONLY without BEGIN")
            inside = None
        elif not inside:
            out.append(line)
    if inside:
        raise StarterError(f"{source}:{inside}: BEGIN REFERENCE ONLY without END")
    return "".join(out)


def task_docstring(docstring, stubs):
    """The starter's module docstring: the reference's, cut after its task
    statement and the interface the grader calls (the paragraphs that start
    with one of KEPT) if it has them, and a list of the stubs."""
    paragraphs = docstring.strip("\n").split("\n\n")
    kept = [number for number, paragraph in enumerate(paragraphs)
            if paragraph.startswith(KEPT)]
    if kept:
        paragraphs = paragraphs[:kept[-1] + 1]
    if stubs:
        work = [textwrap.fill("What you write (a function raises NotImplementedError "
                              "until you write it; keep the names and signatures, "
                              "the grader calls them):", 76)]
        work += [textwrap.fill(f"- {name}: {task}", 76, subsequent_indent="  ")
                 for name, task in stubs]
        paragraphs.append("\n".join(work))
    return "\n\n".join(paragraphs) + "\n"


def starter_text(text, source="file"):
    """The whole starter version of one reference file."""
    stripped, stubs = strip_solution(text, source)
    tree = ast.parse(stripped)
    first = tree.body[0] if tree.body else None
    if not (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)):
        raise StarterError(f"{source}: no module docstring to state the task in")
    lines = stripped.splitlines(keepends=True)
    docstring = task_docstring(first.value.value, stubs)
    if '"""' in docstring:
        raise StarterError(f'{source}: the docstring may not contain """')
    return ("".join(lines[:first.lineno - 1]) + f'"""{docstring}"""\n'
            + "".join(lines[first.end_lineno:]))


def write_submission(folder, strip=True):
    """Write the homework's files into ``folder`` in the submission layout.

    With ``strip=False`` the reference solution itself, in that layout (what
    the grader's tests grade as the model answer).
    """
    folder = Path(folder)
    missing = [str(file.reference) for file in manifest.FILES
               if file.reference is not None and not file.reference.is_file()]
    if missing:
        raise StarterError(f"the reference files are missing ({', '.join(missing)}): "
                          f"generate the starter from a clone of the course's repository")
    if folder.exists():
        shutil.rmtree(folder)
    (folder / "robots").mkdir(parents=True)
    for file in manifest.FILES:
        if file.reference is None:
            text = PACKAGE_INIT
        else:
            text = file.reference.read_text()
            source = file.reference.relative_to(manifest.ROOT).as_posix()
            if strip:
                text = strip_reference(text, source)
            if strip and file.student_writes:
                text = starter_text(text, source)
        (folder / file.path).write_text(text)
    if strip:
        (folder / "README.txt").write_text(readme())
        selfcheck_build.write(folder, (folder / "homework_tolerances.py").read_text())
    return folder


def write_zip(folder, archive):
    """Zip ``folder`` with fixed timestamps, so the same files give the same bytes."""
    folder, archive = Path(folder), Path(archive)
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as bundle:
        for path in sorted(folder.rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts:
                name = (Path(folder.name) / path.relative_to(folder)).as_posix()
                entry = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
                entry.external_attr = 0o644 << 16
                bundle.writestr(entry, path.read_bytes(), zipfile.ZIP_DEFLATED)
    return archive


def build(output):
    """Write ``output/dq8_homework_starter/`` and ``output/dq8_homework_starter.zip``."""
    output = Path(output)
    output.mkdir(parents=True, exist_ok=True)
    folder = write_submission(output / STARTER_NAME)
    return folder, write_zip(folder, output / f"{STARTER_NAME}.zip")


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="python -m robots.homework.starter",
        description="Write the DQ8 homework's starter files (a folder and its zip), "
                    "generated from the reference solution.")
    parser.add_argument("output", nargs="?", type=Path,
                        default=manifest.ROOT / "_build" / "starter",
                        help="where to write them (default: _build/starter)")
    args = parser.parse_args(argv)
    try:
        folder, archive = build(args.output)
    except StarterError as error:
        sys.exit(f"error: {error}")
    except OSError as error:
        sys.exit(f"error: cannot write into {args.output} ({error.strerror})")
    print(f"wrote {folder}/ and {archive}")


if __name__ == "__main__":
    main()
