"""The students' self-check (``python check.py``) and the student's path
through the starter, walked.

- ``make starter``'s folder ships data, not code: no line of the reference's
  solutions and none of the grader's kinematics, rows or loop, in any file
  (the data too); the grader's judge modules as they are.
- A submission whose rows come from what the starter ships fails the
  grader's row criteria.
- The self-check and the grader give the same PASS or FAIL, criterion by
  criterion, on every held-back-style case that needs no hidden input (the
  reference, the untouched starter, test_grader.py's SEEDED and CORRECT
  submissions, test_mistakes.py's MISTAKES, and two more mistakes of the
  arguments the self-check varies), but for an explicit list of
  differences, each with its reason; and both name a mistake in the same
  words.
- The student's path: the starter with only its listed stubs filled (with
  the reference's bodies, taken from the reference by name) runs as its
  README says, and both the self-check and the grader give 12/12; a static
  check finds every name a starter script calls defined.
"""
import ast
import json
import re
import shutil
import subprocess
import symtable
import sys
from pathlib import Path

import builtins
import pytest

from robots.homework import geometry, loop, manifest, selfcheck_build, starter
from robots.homework.manifest import CRITERIA

from conftest import ROOT
from submission_kit import criteria, failed, graded, reasons, reference, seed
from test_grader import CORRECT, SEEDED
from test_mistakes import MISTAKES

NUMBER = {key: number for number, key, _ in CRITERIA}
STUDENT_FILES = [file for file in manifest.FILES if file.student_writes]


@pytest.fixture(scope="module")
def starter_folder(tmp_path_factory):
    return starter.build(tmp_path_factory.mktemp("starter"))[0]


def with_self_check(folder, starter_folder):
    """``folder`` (a submission) with the starter's check.py and dq8_check/."""
    shutil.copy(starter_folder / "check.py", folder / "check.py")
    shutil.copytree(starter_folder / selfcheck_build.FOLDER, folder / selfcheck_build.FOLDER)
    return folder


CRITERION_LINE = re.compile(r"^(PASS|FAIL) +(\d+) (\w+) +(.*)$")


def self_checked(folder):
    """``python check.py`` in ``folder``: (exit status, text, {number:
    (passed, reason)})."""
    done = subprocess.run([sys.executable, "check.py"], cwd=folder, capture_output=True,
                          text=True, timeout=900)
    assert "Traceback" not in done.stdout + done.stderr, done.stdout + done.stderr
    found, number = {}, None
    for line in done.stdout.splitlines():
        match = CRITERION_LINE.match(line)
        if match:
            number = int(match[2])
            assert match[3] == dict((n, k) for n, k, _ in CRITERIA)[number]
            found[number] = [match[1] == "PASS", match[4]]
        elif number is not None and line.startswith(" " * 24):
            found[number][1] += " " + line.strip()
        else:
            number = None
    assert sorted(found) == sorted(NUMBER.values()), done.stdout
    return done.returncode, done.stdout, {n: tuple(v) for n, v in found.items()}


def self_failed(found):
    return {number for number, (passed, _) in found.items() if not passed}


# --------------------------------------------- the starter ships no solution --

BEGIN, END = starter.BEGIN, starter.END


def regions(text):
    """(lines inside the SOLUTION regions, lines outside), stripped."""
    inside, outside, within = [], [], False
    for line in text.splitlines():
        if BEGIN.match(line):
            within = True
        elif END.match(line):
            within = False
        elif not starter.STARTER_LINE.match(line):
            (inside if within else outside).append(line.strip())
    return inside, outside


def definition_lines(path, names):
    """The code lines (docstrings left out) of the module-level definitions
    ``names`` of ``path``: functions by name, assignments by target."""
    text = path.read_text()
    found = []
    for node in ast.parse(text).body:
        name = getattr(node, "name", None) or getattr(
            (getattr(node, "targets", None) or [None])[0], "id", None)
        if name not in names:
            continue
        body = node.body if hasattr(node, "body") else [node]
        if (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            body = body[1:]
        for statement in body:
            segment = ast.get_source_segment(text, statement, padded=False)
            found += [line.strip() for line in segment.splitlines()]
        names = names - {name}
    assert not names, f"{path.name} no longer defines {sorted(names)}"
    return found


#: The grader's kinematics, its cube's faces, its rows and its step of the
#: loop, by name (not the loop's bookkeeping around them).
GRADER_CODE = {
    "geometry.py": {"DH_TABLE", "dh_transform", "joint_frames_at", "tip_pose", "shaft",
                    "tip_state", "tip_jacobians", "plane_rows", "sphere_row", "cube_faces"},
    "loop.py": {"control_signal", "own_step", "own_run"},
}
#: Names whose call is a step of the solution or of the loop.
SOLUTION_CALLS = ("solve_qp", "set_inequality_constraint", "point_to_plane_distance_jacobian",
                  "line_to_point_distance_jacobian", "line_jacobian", "set_effector",
                  "plane_rows", "sphere_row", "control_signal")


def solution_snippets():
    """What no file of the starter may hold: every code line of the
    reference's SOLUTION regions that its files do not also hold outside
    them, every code line of the grader's kinematics, rows and loop, and
    the calls of SOLUTION_CALLS. Lines shorter than 16 characters (``return
    W, w``) say nothing."""
    inside, outside = [], set()
    for file in STUDENT_FILES:
        found = regions(file.reference.read_text())
        inside += found[0]
        outside |= set(found[1])
    lines = {line for line in inside if line not in outside}
    for module, names in GRADER_CODE.items():
        lines |= set(definition_lines(ROOT / "robots" / "homework" / module, names))
    lines = {line for line in lines if len(line) >= 16 and not line.startswith("#")}
    return lines, SOLUTION_CALLS


def solution_found(folder):
    """{file: the snippets of solution_snippets() it holds}, over every file."""
    lines, calls = solution_snippets()
    found = {}
    for path in sorted(folder.rglob("*")):
        if not path.is_file():
            continue
        text = path.read_text()
        stripped = {line.strip() for line in text.splitlines()}
        hits = sorted(stripped & lines) + [name for name in calls if f"{name}(" in text]
        if hits:
            found[path.relative_to(folder).as_posix()] = hits
    return found


def test_the_starter_ships_no_row_formula_and_no_qp_step(starter_folder, tmp_path):
    """Every file of make starter's folder, the self-check's data included:
    none of the reference's solution lines, none of the grader's DH
    products, rows or QP step. The scan is real: the self-check's judge as
    it was (a copy of the grader's modules) fails it, on the rows, the QP
    step and the DH table."""
    assert solution_found(starter_folder) == {}
    old = tmp_path / "old"
    shutil.copytree(starter_folder, old, ignore=shutil.ignore_patterns("dq8_check"))
    (old / "dq8_check").mkdir()
    for name in manifest.GRADER_MODULES:
        shutil.copy(ROOT / "robots" / "homework" / name, old / "dq8_check" / name)
    found = solution_found(old)
    assert set(found) >= {"dq8_check/geometry.py", "dq8_check/loop.py"}, found
    geometry_hits, loop_hits = found["dq8_check/geometry.py"], found["dq8_check/loop.py"]
    assert "return -(normals @ jacobian), vfi_gain * (normals @ tip - offsets)" in geometry_hits
    assert "jacobian = np.cross(axes.T, tip - frames[:-1, :3, 3]).T" in geometry_hits
    assert any(line.startswith("DH_TABLE = ") for line in geometry_hits)
    assert "u = quadprog.solve_qp(H, -f, -W.T, -w)[0]" in loop_hits
    # ... and a solution line pasted into the data file is found there too.
    data = old / "dq8_check" / "notes.json"
    data.write_text(json.dumps({"hint": "x"}) + "\n" + "J_D = 2.0 * dv @ v\n")
    assert "J_D = 2.0 * dv @ v" in solution_found(old)["dq8_check/notes.json"]


def test_the_self_check_ships_the_graders_judge_as_it_is(starter_folder):
    """dq8_check/ holds the judge modules byte for byte, the runner's figure
    recording function by function (and nothing else of the runner), the
    numbers, the data and check.py's module: no module of the grader that
    computes a pose, a row or a step."""
    judge = starter_folder / selfcheck_build.FOLDER
    assert sorted(p.name for p in judge.iterdir()) == sorted(
        set(selfcheck_build.JUDGE_MODULES) | {"__init__.py", "runner.py",
                                              "homework_tolerances.py", selfcheck_build.DATA})
    for name in selfcheck_build.JUDGE_MODULES:
        assert (judge / name).read_bytes() == (ROOT / "robots" / "homework" / name).read_bytes()
    shipped = ast.parse((judge / "runner.py").read_text())
    functions = [node.name for node in shipped.body if isinstance(node, ast.FunctionDef)]
    assert functions == list(selfcheck_build.RECORDING)
    course = (ROOT / "robots" / "homework" / "runner.py").read_text()
    for node in shipped.body:
        if isinstance(node, ast.FunctionDef):
            assert ast.get_source_segment((judge / "runner.py").read_text(), node) in course
    assert not {"geometry.py", "loop.py", "criteria.py", "grade.py"} & {
        p.name for p in judge.iterdir()}
    # Only the standard library, numpy, dqrobotics, matplotlib and the judge.
    for path in judge.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                roots = {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom):
                roots = {"." if node.level else node.module.split(".")[0]}
            else:
                continue
            assert roots <= set(sys.stdlib_module_names) | {
                ".", "numpy", "dqrobotics", "matplotlib"}, (path.name, roots)


def test_the_data_is_the_graders_own_values(starter_folder):
    """public_inputs.json holds what the grader's code gives there: its
    rows, its kinematics and its own runs, at inputs that vary what the
    grader varies (two gains, a moved cube and sphere, other targets and
    parameters), none of them a parameter of the reference's."""
    data = json.loads((starter_folder / "dq8_check" / selfcheck_build.DATA).read_text())
    tolerances = manifest.load_tolerances()
    for kind in ("plane", "sphere"):
        cases = data["parts"][kind]["rows"]
        assert len({json.dumps(case["shape"]["vfi_gain"]) for case in cases}) == 2
        assert [case["homework"] for case in cases] == [True, False, True]
        for case in cases:
            shape = {k: v for k, v in case["shape"].items() if k != "what"}
            for q, found in zip(case["configurations"], case["rows"]):
                own, _ = loop.own_rows(kind, q, shape)
                assert found == {"W": own.W.tolist(), "w": own.w.tolist()}
        runs = data["parts"][kind]["runs"]
        for parameters in (data["parts"][kind]["figures"]["parameters"],
                           runs["other"]["parameters"]):
            for name, value in zip(("GAIN_RANGE", "DAMPING_RANGE", "VFI_GAIN_RANGE"),
                                   parameters):
                low, high = getattr(tolerances, name)
                assert not low <= value <= high, (name, parameters)
    q = data["model"]["random"]["configurations"][3]
    assert data["model"]["random"]["tips"][3] == geometry.tip_pose(q)[:3].tolist()


# ------------------------------------------------ calling into the starter --

#: Rows looked up in a copy of the self-check's data (the nearest stored
#: configuration of the nearest stored shape, the bound scaled to the gain
#: asked for): the grader's own rows at the public inputs, and nothing else.
LOOKUP = '''
import json
from pathlib import Path

import numpy as np

DATA = json.loads((Path(__file__).parent / "helpers" / "public_inputs.json").read_text())


def stored_rows(kind, q, gain, key):
    """The stored rows nearest to this call: W, w, and a distance."""
    best = None
    for case in DATA["parts"][kind]["rows"]:
        for p, rows in zip(case["configurations"], case["rows"]):
            gap = np.abs(np.asarray(p) - q).max() + key(case["shape"])
            if best is None or gap < best[0]:
                best = gap, rows, case["shape"]["vfi_gain"]
    return np.asarray(best[1]["W"]), np.asarray(best[1]["w"]) * gain / best[2]
'''


@pytest.mark.grading
def test_rows_that_call_into_the_starter_fail_in_the_grader(tmp_path, starter_folder):
    """The data copied under another name (the grader skips dq8_check/) and
    the rows looked up in it: they pass the self-check's row criteria (the
    lookup is faithful at the public inputs) and fail the grader's, 3 and
    8, at its own configurations, shapes and gain; and so does the lookup
    that reads dq8_check/ itself."""
    folder = reference(tmp_path / "sub")
    shutil.copytree(starter_folder / "dq8_check", folder / "helpers")
    (folder / "lookup.py").write_text(LOOKUP)
    seed(folder, "vs050_plane_constraints.py", [
        ("    def constraint(q):\n        x = robot.fkm(q)\n        t = translation(x)\n",
         "    from lookup import stored_rows\n"
         "    offsets = np.array([float(vec4(plane.D())[0]) for _, plane in planes])\n\n"
         "    def constraint(q):\n"
         "        W, w = stored_rows('plane', q, vfi_gain, lambda shape: np.abs(\n"
         "            np.array([o for _, _, o in shape['planes']]) - offsets).max())\n"
         "        return W, w, w / vfi_gain\n"
         "        x = robot.fkm(q)\n        t = translation(x)\n")])
    seed(folder, "vs050_entry_sphere_constraint.py", [
        ("    def constraint(q):\n        x = robot.fkm(q)\n        line = shaft_line(x)\n",
         "    from lookup import stored_rows\n"
         "    where = np.r_[vec4(centre)[1:], radius]\n\n"
         "    def constraint(q):\n"
         "        W, w = stored_rows('sphere', q, vfi_gain, lambda shape: np.abs(\n"
         "            np.r_[shape['centre'], shape['radius']] - where).max())\n"
         "        return W, w, np.sqrt(np.maximum(radius ** 2 - w / vfi_gain, 0))\n"
         "        x = robot.fkm(q)\n        line = shaft_line(x)\n")])
    seed(folder, "vs050_entry_sphere_constraint.py", "from dqrobotics import DQ, E_, P,",
         "from dqrobotics import DQ, E_, P, vec4,")
    report = graded(with_self_check(folder, starter_folder))
    assert criteria("plane_rows", "sphere_row") <= failed(report), reasons(report)
    for key in ("plane_rows", "sphere_row"):
        assert "at the grader's configuration 1 of 5" in reasons(report)[NUMBER[key]]
    _, text, found = self_checked(folder)
    assert found[NUMBER["plane_rows"]][0] and found[NUMBER["sphere_row"]][0], text
    # The same lookup through a function of dq8_check/, reading its data
    # where the starter puts it.
    for file in ("vs050_plane_constraints.py", "vs050_entry_sphere_constraint.py"):
        seed(folder, file, "from lookup import stored_rows", "from lookup2 import stored_rows")
    (folder / "lookup2.py").write_text(
        "from dq8_check.rows import Rows     # a function of the starter's\n"
        + LOOKUP.replace('"helpers"', '"dq8_check"')
        + "\n\n_stored = stored_rows\n\n\ndef stored_rows(*args):\n"
          "    found = Rows.read(*_stored(*args))\n    return found.W, found.w\n")
    shutil.rmtree(folder / "helpers")
    _, text, found = self_checked(folder)
    assert found[NUMBER["plane_rows"]][0] and found[NUMBER["sphere_row"]][0], text
    report = graded(folder)
    assert criteria("plane_rows", "sphere_row") <= failed(report), reasons(report)
    assert "No module named 'dq8_check'" in reasons(report)[NUMBER["plane_rows"]]


# ---------------------------------------- the self-check agrees with the grader --

#: Mistakes of an argument the self-check varies, as the grader does, that
#: test_mistakes.py's table has not: (file, text in the reference,
#: replacement, the criteria they fail in both, the words both reports give
#: for the first).
ARGUMENTS = {
    "sphere_constraint ignores its vfi_gain": (
        "vs050_entry_sphere_constraint.py",
        "        w = np.array([vfi_gain * (squared_radius - D)])\n",
        "        w = np.array([DEFAULTS.vfi_gain * (squared_radius - D)])\n",
        # (the script's own run then ignores --vfi-gain too)
        ("sphere_row", "sphere_figures"), "its VFI gain is 5 (your DEFAULTS), not the vfi_gain"),
    "the scripts ignore their command line": (
        "vs050_common.py",
        "    parameters = ControlParameters(gain=args.gain, damping=args.damping,\n"
        "                                   vfi_gain=args.vfi_gain)\n",
        "    parameters = defaults\n",
        ("plane_figures", "sphere_figures"),
        "shows the run with your DEFAULTS, not with the parameters the script was given"),
}

#: Where the self-check and the grader cannot agree, and why: {case:
#: {criterion key: why}}. The self-check ships no model of the VS050, so it
#: builds the rows with the student's robot, where the grader builds them
#: with its own; and it judges the motion on the student's own loop, where
#: the grader integrates its own. Every difference is the self-check failing
#: what the grader passes, never the other way round.
DISAGREE = {
    # (The sphere's row is the same for the flange: its z axis is the shaft's line.)
    "shaft missing": {"plane_rows": "the rows built with the student's robot, whose tip is "
                                    "the flange"},
    "wrong DH row": {key: "the rows built with the student's robot, whose DH table is off"
                     for key in ("plane_rows", "sphere_row")},
    "no VFI": {key: "the motion judged on the student's own loop, which drops the VFI "
                    "(the grader's loop keeps it)"
               for key in ("cube", "cube_ends", "plane_smooth", "sphere")},
}


#: How both reports name a seeded model's mistake.
MODEL_WORDS = {"shaft missing": "the 20 cm shaft (the effector) is missing",
               "wrong DH row": "check row 3 of the DH table",
               "fkm NaN away from the task": "fkm(q) holds NaN or infinite values"}


def cases():
    """{case: (file, changes) to seed the reference with, None for the
    reference itself}: every held-back-style case of tests/homework that
    needs no hidden input."""
    found = {"the reference": None, "the untouched starter": None}
    found.update({name: (entry[0], [entry[1:3]] if entry[2] is not None else entry[1])
                  for name, entry in SEEDED.items()})
    found.update({f"correct: {name}": ("vs050_common.py", [(
        "gain=4.0, damping=0.01, vfi_gain=5.0", parameters)])
        for name, parameters in CORRECT.items()})
    found.update({name: entry[:2] for name, entry in MISTAKES.items()})
    found.update({name: (entry[0], [entry[1:3]]) for name, entry in ARGUMENTS.items()})
    return found


CASES = cases()


@pytest.mark.grading
@pytest.mark.parametrize("name", list(CASES))
def test_the_self_check_agrees_with_the_grader(name, tmp_path, starter_folder):
    """PASS or FAIL, criterion by criterion, the same in both, but for
    DISAGREE; the self-check's report in the grader's format, on public
    inputs, each motion said once."""
    if name == "the untouched starter":
        folder = shutil.copytree(starter_folder, tmp_path / "sub")
    else:
        folder = reference(tmp_path / "sub")
        if CASES[name] is not None:
            seed(folder, *CASES[name])
        with_self_check(folder, starter_folder)
    report = graded(folder)
    status, text, found = self_checked(folder)
    grader = {c["number"]: c["passed"] for c in report["criteria"]}
    ours = {number: passed for number, (passed, _) in found.items()}
    expected = {NUMBER[key] for key in DISAGREE.get(name, {})}
    differ = {number for number in grader if grader[number] != ours[number]}
    assert differ == expected, (f"{name}: the self-check and the grader differ on {differ}, "
                                f"expected {expected}\n{text}")
    assert all(grader[number] and not ours[number] for number in differ)
    assert status == (0 if all(ours.values()) else 1)
    # The report: the grader's format, its first line a self-check on public
    # inputs, never the grader's targets, each motion once.
    lines = text.splitlines()
    assert lines[0].startswith("DQ8 homework: self-check on public inputs")
    assert "grader's targets" not in text and "dq8-check-" not in text
    assert lines[-1] == f"{sum(ours.values())}/{len(CRITERIA)} criteria passed"
    for key in ("cube", "cube_ends", "sphere", "sphere_targets"):
        reason = found[NUMBER[key]][1]
        assert reason.count("the homework's targets") <= 1, reason
    if name in ARGUMENTS:       # exactly the criteria of that argument, the first named
        keys, words = ARGUMENTS[name][3:]
        assert failed(report) == {NUMBER[key] for key in keys}, reasons(report)
        assert words in " ".join(reasons(report)[NUMBER[keys[0]]].split()), reasons(report)
        assert words in found[NUMBER[keys[0]]][1], text
    if name in MISTAKES:        # the row's mistake named in the same words in both
        file, _, words = MISTAKES[name]
        key = "plane_rows" if file == "vs050_plane_constraints.py" else "sphere_row"
        assert words in " ".join(reasons(report)[NUMBER[key]].split()), reasons(report)
        assert words in found[NUMBER[key]][1], text
    if name in SEEDED:
        for key in DISAGREE.get(name, {}):
            if key.endswith(("rows", "row")):
                assert "your model fails criterion 1: fix it first" in found[NUMBER[key]][1]
        if name in MODEL_WORDS:     # the model's mistake named in the same words
            for words in (found[NUMBER["model"]][1], reasons(report)[NUMBER["model"]]):
                assert MODEL_WORDS[name] in " ".join(words.split()), words


# ------------------------------------------------------ the student's path --

def listed_stubs(text):
    """The names under "What you write" in a starter file's docstring."""
    docstring = ast.get_docstring(ast.parse(text))
    if "What you write" not in docstring:
        return []
    return re.findall(r"^- ([\w.]+):", docstring.split("What you write", 1)[1], re.M)


def node_of(tree, dotted):
    """The definition (function, or assignment of a name) ``dotted`` names."""
    body = tree.body
    for part in dotted.split("."):
        for node in body:
            if getattr(node, "name", None) == part or any(
                    getattr(target, "id", None) == part for target in getattr(node, "targets", [])):
                break
        else:
            raise LookupError(dotted)
        body = getattr(node, "body", [])
    return node


def body_lines(node):
    """(first, last) line numbers of a function's body after its docstring,
    or of the whole assignment."""
    if not isinstance(node, ast.FunctionDef):
        return node.lineno, node.end_lineno
    first = node.body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
        return first.end_lineno + 1, node.end_lineno
    return first.lineno, node.end_lineno


def filled(starter_text, reference_text):
    """The starter file with each listed stub filled with the reference's
    code for that name (a function's body, the assignment of DEFAULTS),
    the SOLUTION markers left out."""
    lines, reference = starter_text.splitlines(keepends=True), reference_text.splitlines(
        keepends=True)
    ours, theirs = ast.parse(starter_text), ast.parse(reference_text)
    spans = []
    for name in listed_stubs(starter_text):
        first, last = body_lines(node_of(ours, name))
        start, end = body_lines(node_of(theirs, name))
        code = [line for line in reference[start - 1:end] if not (
            BEGIN.match(line) or END.match(line) or starter.STARTER_LINE.match(line))]
        spans.append((first, last, code))
    for first, last, code in sorted(spans, reverse=True):
        lines[first - 1:last] = code
    return "".join(lines)


def fill_the_stubs(folder):
    """Fill every listed stub of the starter in ``folder``; returns the names."""
    names = []
    for file in STUDENT_FILES:
        path = folder / file.path
        text = path.read_text()
        names += [f"{file.path}: {name}" for name in listed_stubs(text)]
        path.write_text(filled(text, file.reference.read_text()))
    return names


def undefined(text, called_only=False):
    """Names a module uses in its functions or at its top level that it
    neither defines nor imports, and that are no builtins (``called_only``:
    of those, the names it calls)."""
    table = symtable.symtable(text, "module", "exec")
    defined = {s.get_name() for s in table.get_symbols() if s.is_assigned() or s.is_imported()}
    found, pending = set(), [table]
    while pending:
        scope = pending.pop()
        pending += scope.get_children()
        for symbol in scope.get_symbols():
            if scope is table:
                used = symbol.is_referenced() and not (symbol.is_assigned() or symbol.is_imported())
            else:
                used = symbol.is_global()
            if used and symbol.get_name() not in defined and not hasattr(builtins, symbol.get_name()):
                found.add(symbol.get_name())
    if called_only:
        found &= {node.func.id for node in ast.walk(ast.parse(text))
                  if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)}
    return found


def test_every_name_a_starter_script_calls_is_defined(starter_folder, tmp_path):
    """Every name a starter script calls is defined in its file (a listed
    stub, or code the starter keeps) or imported, in the starter as handed
    out; and once its listed stubs are filled, every name it uses at all
    (summarize() once called insertion_depth() and end_errors(), which the
    starter stripped). The check is real: a helper dropped is found."""
    folder = shutil.copytree(starter_folder, tmp_path / "starter")
    for file in STUDENT_FILES:
        assert undefined((folder / file.path).read_text(), called_only=True) == set(), file.path
    fill_the_stubs(folder)
    for file in STUDENT_FILES:
        assert undefined((folder / file.path).read_text()) == set(), file.path
    sphere = (folder / "vs050_entry_sphere_constraint.py").read_text()
    without = re.sub(r"\ndef insertion_depth\(.*?(?=\ndef )", "\n", sphere, flags=re.S)
    assert undefined(without) == undefined(without, called_only=True) == {"insertion_depth"}


def test_the_stubs_are_filled_from_the_reference_by_name(starter_folder, tmp_path):
    """The filling puts the reference's code where each listed stub was,
    and nothing else changes: the filled files are the reference's, but
    for what the starter strips on purpose (the docstrings' solution
    paragraphs, the reference-only analysis)."""
    folder = shutil.copytree(starter_folder, tmp_path / "starter")
    names = fill_the_stubs(folder)
    assert "robots/vs050.py: VS050RobotDH.kinematics" in names
    assert "vs050_common.py: DEFAULTS" in names and "vs050_common.py: simulate_targets" in names
    for file in STUDENT_FILES:
        text = (folder / file.path).read_text()
        assert "raise NotImplementedError" not in text, file.path
        ours = {node.name: ast.dump(node) for node in ast.walk(ast.parse(text))
                if isinstance(node, ast.FunctionDef)}
        theirs = {node.name: ast.dump(node) for node in ast.walk(ast.parse(
            file.reference.read_text())) if isinstance(node, ast.FunctionDef)}
        assert {name: ours[name] == theirs[name] for name in ours} == {
            name: True for name in ours}, file.path


@pytest.mark.grading
def test_the_students_path_walked(starter_folder, tmp_path):
    """The starter as students get it, only its listed stubs filled with the
    reference's code: both scripts run as the README says, then check.py,
    then the grader in its sandbox; each succeeds and both give 12/12."""
    folder = shutil.copytree(starter_folder, tmp_path / "dq8_homework_starter")
    readme = (folder / "README.txt").read_text()
    commands = re.findall(r"^  (python \S+\.py --figures figures)$", readme, re.M)
    assert len(commands) == 2 and "python check.py" in readme
    fill_the_stubs(folder)
    python = str(ROOT / ".venv" / "bin" / "python")
    python = python if Path(python).is_file() else sys.executable
    for command in commands:
        done = subprocess.run([python, *command.split()[1:]], cwd=folder, capture_output=True,
                              text=True, timeout=600)
        assert done.returncode == 0, f"{command}: {done.stderr}"
        assert "Traceback" not in done.stderr, done.stderr
    figures = sorted(path.name for path in (folder / "figures").iterdir())
    assert figures == sorted(figure.name for part in manifest.PARTS.values()
                             for figure in part.figures)
    status, text, found = self_checked(folder)
    assert status == 0 and self_failed(found) == set(), text
    assert text.splitlines()[-1] == f"{len(CRITERIA)}/{len(CRITERIA)} criteria passed"
    done = subprocess.run([python, "-m", "robots.homework.grade", str(folder), "--out",
                           str(tmp_path / "grades"), "--jobs", "3"], cwd=ROOT,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr
    assert f"{len(CRITERIA)}/{len(CRITERIA)} criteria passed" in done.stdout, done.stdout
    assert "isolation: bubblewrap" in " ".join(done.stdout.split()) or (
        "fresh unprivileged user" in " ".join(done.stdout.split())), done.stdout
