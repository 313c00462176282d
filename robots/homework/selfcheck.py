"""The students' self-check, ``python check.py`` in the starter's folder:
the grader's judge, on public inputs.

``make starter`` (``selfcheck_build.py``) puts this module in ``dq8_check/``
beside the grader's judge modules, copied as they are (``manifest``,
``rubric``, ``rows``, ``figures``, ``report``, ``dualquat``), the figure
recording of its runner and ``public_inputs.json``: the values the grader's
own code gives at public inputs (the VS050's pose and Jacobian at public
configurations; the VFI rows at public configurations for the homework's
cube and sphere and for moved ones, with several VFI gains; the grader's
own runs of the task with public parameters and targets). No model of the
VS050, no VFI row and no step of the control loop ships. This module runs
the student's own code for each of them, in the student's Python, and
judges it with the grader's judge against those values, criterion by
criterion (``manifest.CRITERIA``), in the grader's report format.

Where it differs from the grader, by design:

- its inputs are public and fixed, where the grader draws its own;
- the rows are built with the student's own robot (no model ships), so a
  model that fails criterion 1 fails the row criteria here too;
- the motion is the student's own loop (``vs050_common.simulate_targets``)
  with the student's DEFAULTS, constrained by the student's rows for the
  homework's cube or sphere, where the grader integrates its own loop and
  checks each answer; so it is judged only once the model agrees along
  the task and the rows agree at the homework's shape with the student's
  VFI gain (what the grader's loop checks at every step), and a loop of
  one's own that goes wrong costs the motion here, the figures there;
- nothing runs in a sandbox.
"""
import contextlib
import importlib
import io
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from dqrobotics import E_, i_, j_, k_, vec8

from . import dualquat, figures, manifest, report, rows, rubric
from .runner import describe, run_script

HERE = Path(__file__).resolve().parent
#: The values of the grader's own code at the public inputs (selfcheck_build.py).
DATA = HERE / "public_inputs.json"
#: The numbers the homework is graded with: the copy beside this module in
#: the starter (the course's own, where this module is the course's).
TOLERANCES = HERE / "homework_tolerances.py"
if not TOLERANCES.is_file():
    TOLERANCES = manifest.TOLERANCES
#: How long a part's script may take to write its figures [s] (it needs seconds).
FIGURE_TIME_LIMIT = 600

HOMEWORK, OTHER = "the homework's targets", "the other public targets"
TARGETS = (("homework", HOMEWORK), ("other", OTHER))
LABELS = {"plane": "part 1", "sphere": "part 2"}
ROW_KEYS = {"plane": "plane_rows", "sphere": "sphere_row"}
NUMBER = {key: number for number, key, _ in manifest.CRITERIA}
ROW_CALLS = {"plane": "plane_constraint(robot, planes, vfi_gain)",
             "sphere": "sphere_constraint(robot, vfi_gain, centre, radius)"}
KINEMATICS_FAILED = "not run: VS050RobotDH.kinematics() failed (see criterion 1)"
FIRST_LINE = ("python check.py: the grader's judge and numbers, on public inputs. The values "
              "it compares with come from the grader's own code at these inputs (written "
              "by make starter into dq8_check/public_inputs.json). The grader uses inputs "
              "of its own, drawn afresh for each grading (targets, a cube, a sphere, a VFI "
              "gain, configurations, the figures' parameters), and runs the motion in its "
              "own control loop: what passes here can still fail there.")


def numbers(values):
    return np.asarray(values, dtype=float)


def parameters_text(parameters):
    """The command line that gives a script ``parameters`` exactly."""
    gain, damping, vfi_gain = parameters
    return f"--gain {gain!r} --damping {damping!r} --vfi-gain {vfi_gain!r}"


# --------------------------------------------------- the student's files --

class Student:
    """The student's files, imported in this process, and each call into
    them: its value, or why it failed (as the grader's runner says it)."""

    def __init__(self, folder, data):
        self.folder, self.data = Path(folder).resolve(), data
        self.modules, self.runs, self.motions, self.gates = {}, {}, {}, {}
        self.model_problem = None      #: set once criterion 1 is judged

    def attempt(self, function, *args, **kwargs):
        """(value, None), or (None, why) if the student's code raised;
        what it prints is not part of the report."""
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                return function(*args, **kwargs), None
        except (Exception, SystemExit) as error:  # noqa: BLE001 - the student's code
            found = describe(error, self.folder)
            where = f" (at {found['where']})" if found["where"] else ""
            return None, f"{found['error']}{where}"

    def module(self, name):
        """(the student's module ``name``, None) or (None, why)."""
        if name not in self.modules:
            module, why = self.attempt(importlib.import_module, name)
            if not why and name == "robots":
                location = Path(getattr(module, "__file__", None) or "").resolve()
                if not location.is_relative_to(self.folder):
                    module, why = None, ("`from robots import VS050RobotDH` found a robots "
                                         "package that is not yours: keep the starter's "
                                         "robots folder")
            self.modules[name] = module, why
        return self.modules[name]

    def part(self, kind):
        """(the part's module, None) or (None, why not run), its imports first."""
        for name in ("robots", "vs050_common", manifest.PARTS[kind].module):
            module, why = self.module(name)
            if why:
                return None, (f"not run: importing {LABELS[kind]}'s files failed (see the "
                              f"note above)")
        return module, None

    def import_failure(self, kind):
        for name in ("robots", "vs050_common", manifest.PARTS[kind].module):
            why = self.module(name)[1]
            if why:
                return f"{LABELS[kind]}: importing its files failed: {why}"
        return None

    def robot(self):
        """(a fresh robot of the student's model, None) or (None, why)."""
        robots, why = self.module("robots")
        if why:
            return None, f"importing robots.vs050 failed: {why}"
        robot, why = self.attempt(lambda: robots.VS050RobotDH.kinematics())
        return (None, f"VS050RobotDH.kinematics() failed: {why}") if why else (robot, None)

    def parameters(self):
        """((gain, damping, VFI gain) of DEFAULTS, None) or (None, why)."""
        common, why = self.module("vs050_common")
        if why:
            return None, why
        found, why = self.attempt(lambda: [float(common.DEFAULTS.gain),
                                           float(common.DEFAULTS.damping),
                                           float(common.DEFAULTS.vfi_gain)])
        if why:
            return None, f"DEFAULTS: {why}"
        gain, damping, vfi_gain = found
        if not (gain > 0 and damping > 0 and vfi_gain > 0):
            return None, (f"DEFAULTS must hold three numbers > 0 (gain {gain:g}, damping "
                          f"{damping:g}, VFI gain {vfi_gain:g}): the QP needs them")
        return (gain, damping, vfi_gain), None

    def constraint(self, kind, robot, shape):
        """(the student's constraint(q) for ``shape``, None) or (None, why)."""
        module, why = self.part(kind)
        if why:
            return None, why
        if kind == "plane":
            planes = [(name, point(n) + E_ * offset) for name, n, offset in shape["planes"]]
            found, why = self.attempt(lambda: module.plane_constraint(
                robot, planes, shape["vfi_gain"]))
        else:
            found, why = self.attempt(lambda: module.sphere_constraint(
                robot, shape["vfi_gain"], point(shape["centre"]), shape["radius"]))
        return (None, f"{ROW_CALLS[kind]} failed: {why}") if why else (found, None)

    def run(self, kind, targets, parameters, shape):
        """(q, None): the student's own loop, vs050_common.simulate_targets,
        from the homework's q(0) with the student's robot and constraint for
        ``shape``; or (None, why)."""
        key = (kind, json.dumps([targets, parameters, shape]))
        if key not in self.runs:
            self.runs[key] = self._run(kind, targets, parameters, shape)
        return self.runs[key]

    def _run(self, kind, targets, parameters, shape):
        robot, why = self.robot()
        if why:
            return None, KINEMATICS_FAILED
        constraint, why = self.constraint(kind, robot, shape)
        if why:
            return None, why
        common = self.module("vs050_common")[0]
        homework = self.data["homework"]
        found, why = self.attempt(lambda: common.simulate_targets(
            robot, numbers(homework["initial_q"]), [point(t) for t in targets], constraint,
            common.ControlParameters(gain=parameters[0], damping=parameters[1],
                                     vfi_gain=parameters[2])))
        if why:
            return None, f"your loop, vs050_common.simulate_targets, failed: {why}"
        q, why = self.attempt(lambda: numbers(found.q))
        if why:
            return None, f"the Simulation's q is not an array of numbers: {why}"
        why = rubric.finite_problem(q, "your loop's q")
        if why or q.shape != (homework["samples"], 6):
            return None, why or (f"your loop's q has shape {q.shape}, the task's has "
                                 f"({homework['samples']}, 6)")
        return q, None

    def shaft(self, q):
        """((flange, tip, direction) at each sample of ``q`` from the
        student's model, None) or (None, why)."""
        robot, why = self.robot()
        if why:
            return None, KINEMATICS_FAILED
        poses, why = self.attempt(lambda: np.array(
            [dualquat.pose_matrix(numbers(vec8(robot.fkm(sample)))) for sample in q]))
        if why:
            return None, f"fkm(q) along your run failed: {why}"
        tip, direction = poses[:, :3, 3], poses[:, :3, 2]
        return (tip - self.data["homework"]["shaft_length"] * direction, tip, direction), None

    def motion(self, kind, name):
        """The student's run with DEFAULTS on the targets ``name`` ("homework"
        or "other"): ((q, flange, tip, direction), None) or (None, why)."""
        if (kind, name) not in self.motions:
            parameters, why = self.parameters()
            if why:
                self.motions[kind, name] = None, f"not run: {why}"
            else:
                targets = self.data["parts"][kind]["targets"][name]
                q, why = self.run(kind, targets, parameters, homework_shape(
                    self.data, kind, parameters[2]))
                shaft, why = (None, why) if why else self.shaft(q)
                self.motions[kind, name] = (None, why) if why else ((q, *shaft), None)
        return self.motions[kind, name]

    def figures(self, kind, parameters):
        """(what the part's script saved, None) or (None, why): the script run
        alone, as the grader runs it, with --figures DIR and ``parameters``."""
        with tempfile.TemporaryDirectory(prefix="dq8-check-") as scratch:
            out = Path(scratch) / "figures.json"
            command = [sys.executable, "-c",
                       f"import sys; from {__package__}.selfcheck import record_figures; "
                       f"record_figures(*sys.argv[1:])", kind, str(Path(scratch) / "figures"),
                       str(out), *parameters_text(parameters).split()]
            try:
                done = subprocess.run(command, cwd=self.folder, capture_output=True,
                                      text=True, timeout=FIGURE_TIME_LIMIT)
            except subprocess.TimeoutExpired:
                return None, f"it was stopped after {FIGURE_TIME_LIMIT} s"
            if not out.is_file():
                lines = done.stderr.strip().splitlines() or ["no output"]
                return None, f"it ended (exit status {done.returncode}): {lines[-1]}"
            found = json.loads(out.read_text())
        if not found["ok"]:
            where = f" (at {found['error']['where']})" if found["error"]["where"] else ""
            return None, found["error"]["error"] + where
        return found["values"], None


def record_figures(kind, folder, out, *arguments):
    """In a process of its own, in the student's folder: the part's script
    with --figures ``folder`` and ``arguments``, recorded as the grader's
    runner records it; the answer goes to the file ``out`` as JSON."""
    import matplotlib

    matplotlib.use("Agg")
    part = manifest.PARTS[kind]
    submission = Path.cwd().resolve()
    sys.path.insert(0, str(submission))
    spec = {"key": part.key, "module": part.module, "script": part.script,
            "figures": [figure.name for figure in part.figures]}
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            found = {"ok": True, "values": run_script(submission, spec, folder, arguments)}
    except BaseException as error:  # noqa: BLE001 - the student's script may raise anything
        found = {"ok": False, "error": describe(error, submission)}
    Path(out).write_text(json.dumps(found))


def point(p):
    """A point (x, y, z) as the pure quaternion the homework's calls take."""
    return float(p[0]) * i_ + float(p[1]) * j_ + float(p[2]) * k_


def homework_shape(data, kind, vfi_gain):
    """The homework's cube or sphere as call arguments, with ``vfi_gain``."""
    return dict(data["homework"]["shapes"][kind], vfi_gain=vfi_gain)


def shape_arguments(shape):
    return {key: value for key, value in shape.items() if key != "what"}


# --------------------------------------------------------------- the model --

def check_model(student, data):
    values = data["model"]["random"]
    count = len(values["configurations"])
    robot, why = student.robot()
    if why:
        return False, why
    dimension, why = student.attempt(lambda: int(robot.get_dim_configuration_space()))
    if why:
        return False, f"VS050RobotDH.kinematics() failed: {why}"
    if dimension != 6:
        return False, f"the model has {dimension} joints, the VS050 has 6"
    poses, why = student.attempt(lambda: numbers(
        [vec8(robot.fkm(q)) for q in values["configurations"]]))
    if why:
        return False, f"fkm(q) failed: {why}"
    if poses.shape != (count, 8):
        return False, f"fkm(q) gave {poses.shape[1:] or 'no'} coefficients, a pose has 8"
    why = rubric.finite_problem(poses, "fkm(q)")
    if why:
        return False, why
    tolerance = tolerances.GEOMETRY_TOLERANCE
    tips = [pose_of(tip) for tip in values["tips"]]
    tip_error = max(dualquat.pose_difference(v, tip) for v, tip in zip(poses, tips))
    if not tip_error <= tolerance:
        return False, pose_problem(student, robot, values, poses, tip_error)
    jacobians, why = student.attempt(lambda: numbers(
        [robot.pose_jacobian(q) for q in values["configurations"]]))
    if why:
        return False, f"fkm(q) agrees, but pose_jacobian(q) failed: {why}"
    if jacobians.shape != (count, 8, 6):
        return False, (f"pose_jacobian(q) gave an array of shape {jacobians.shape[1:]}, "
                       f"the VS050's is (8, 6)")
    why = rubric.finite_problem(jacobians, "pose_jacobian(q)")
    if why:
        return False, why
    for x, J, tip, jacobian, axes in zip(poses, jacobians, tips, values["jacobians"],
                                         values["axes"]):
        why = dualquat.kinematics_problem(x, J, tip, numbers(jacobian), numbers(axes),
                                          tolerance)
        if why:
            return False, f"fkm(q) agrees with the DH table, but {why}"
    return True, (f"fkm(q) and pose_jacobian(q) agree with the DH table and the 0.2 m shaft "
                  f"at {count} public random configurations (largest pose difference "
                  f"{tip_error:.1e}, allowed {tolerance:g})")


def pose_of(rows_3x4):
    pose = np.eye(4)
    pose[:3] = numbers(rows_3x4)
    return pose


def pose_problem(student, robot, values, poses, tip_error):
    """Which part of the model is off, when its poses are: the grader's words."""
    tolerance = tolerances.GEOMETRY_TOLERANCE
    reason = f"fkm(q) differs from the DH table with the shaft by up to {tip_error:.3g}"
    frames, why = student.attempt(lambda: numbers(
        [[vec8(robot.raw_fkm(q, i)) for i in range(6)] for q in values["configurations"]]))
    if why or frames.shape != (len(poses), 6, 8) or rubric.finite_problem(frames, ""):
        return reason
    expected = [[pose_of(frame) for frame in frames_q] for frames_q in values["frames"]]
    return dualquat.frames_problem(reason, poses, frames, expected, tolerance)


def model_along_the_task(student, data):
    """Why the student's model is not the VS050's at configurations along the
    task (where the grader's loop checks it at every step), or None."""
    values = data["model"]["task"]
    robot, why = student.robot()
    if why:
        return KINEMATICS_FAILED
    for q, tip, jacobian, axes in zip(values["configurations"], values["tips"],
                                      values["jacobians"], values["axes"]):
        found, why = student.attempt(lambda: (numbers(vec8(robot.fkm(q))),
                                              numbers(robot.pose_jacobian(q))))
        if why:
            return f"fkm(q) or pose_jacobian(q) failed: {why}"
        x, J = found
        why = (rubric.finite_problem(x, "fkm(q)") or rubric.finite_problem(J, "pose_jacobian(q)")
               or (None if J.shape == (8, 6) else f"pose_jacobian(q) has shape {J.shape}")
               or dualquat.kinematics_problem(x, J, pose_of(tip), numbers(jacobian),
                                              numbers(axes), tolerances.GEOMETRY_TOLERANCE))
        if why:
            return why
    return None


# ------------------------------------------------------------ the planes --

def check_planes(student, data):
    module, why = student.part("plane")
    if why:
        return False, why
    found, why = student.attempt(lambda: list(module.cube_planes()))
    if why:
        return False, f"cube_planes() failed: {why}"
    pairs = [item if isinstance(item, tuple) else (f"plane {n + 1}", item)
             for n, item in enumerate(found)]
    planes, why = student.attempt(lambda: numbers([vec8(plane) for _, plane in pairs]))
    if why:
        return False, f"cube_planes() gave something that is not planes: {why}"
    cube = data["homework"]["cube"]
    return rubric.judge_planes([report.printable(name) for name, _ in pairs], planes,
                               numbers(cube["centre"]), cube["half_side"],
                               tolerances.GEOMETRY_TOLERANCE)


# -------------------------------------------------------------- the rows --

def row_cases(data, kind, own_gain):
    """The public cases of a part's rows, each {shape, labels, configurations,
    rows, hypotheses}: first the homework's shape with the student's own VFI
    gain (if DEFAULTS gives one), as the grader's loop calls the
    constraint: the stored homework case, each bound scaled to that gain
    (w is eta_d times a distance), then the stored cases."""
    cases = data["parts"][kind]["rows"]
    if own_gain is None:
        return cases
    stored = next(case for case in cases if case["homework"])
    scale = own_gain / stored["shape"]["vfi_gain"]
    what = "cube" if kind == "plane" else "sphere"
    own = dict(stored, shape=dict(homework_shape(data, kind, own_gain),
                                  what=f"the homework's {what} with your DEFAULTS' VFI gain, "
                                       f"eta_d = {own_gain:g}"),
               rows=[{"W": found["W"], "w": list(scale * numbers(found["w"]))}
                     for found in stored["rows"]],
               hypotheses=[[[(words, W, scale * w) for words, W, w in row] for row in rows_q]
                           for rows_q in stored["hypotheses"]])
    return [own] + cases


def rows_problem(student, kind, case, own_gain=None):
    """Why the student's rows differ from the stored ones for ``case``, or None.

    :param own_gain: the student's own VFI gain: rows built with it instead
        of the call's are named as such, as the grader names them.
    """
    robot, why = student.robot()
    if why:
        return f"{KINEMATICS_FAILED}: the self-check builds your rows with your robot"
    shape = shape_arguments(case["shape"])
    constraint, why = student.constraint(kind, robot, shape)
    if why:
        return why
    count, eta = len(case["configurations"]), shape["vfi_gain"]
    for number, (q, own, hypotheses) in enumerate(
            zip(case["configurations"], case["rows"], case["hypotheses"]), start=1):
        where = (f"{ROW_CALLS[kind]} at public configuration {number} of {count} "
                 f"({case['shape']['what']})")
        found, why = student.attempt(lambda: constraint(numbers(q))[:2])
        if why:
            return f"{where}: {why}"
        try:
            found = rows.Rows.read(*found)
        except (ValueError, AttributeError, TypeError) as error:
            return f"{where}: {error}"
        own = rows.Rows(numbers(own["W"]), numbers(own["w"]))
        why = rows.compare(found, own, case["labels"], kind=kind, eta=eta,
                           radius=shape.get("radius"), tolerance=tolerances.ROW_TOLERANCE,
                           hypotheses=lambda: mistakes(student.data, own, hypotheses, eta,
                                                       own_gain))
        if why:
            return f"{where}: {why}"
    return None


def mistakes(data, own, hypotheses, eta, own_gain):
    """Per row of ``own``, the stored rows of the natural mistakes that need
    the grader's kinematics, and the row with the student's own VFI gain
    (each bound is eta_d times a distance): [(words, W, w)]."""
    found = [[(words, numbers(W), w) for words, W, w in row] for row in hypotheses]
    if own_gain is not None and own_gain != eta:
        words = data["own_gain_words"].format(own=own_gain, given=eta)
        for row, W, w in zip(found, own.W, own.w):
            row.append((words, W, w * own_gain / eta))
    return found


def check_rows(student, data, kind):
    parameters, _ = student.parameters()
    cases = row_cases(data, kind, parameters and parameters[2])
    for case in cases:
        why = rows_problem(student, kind, case, parameters and parameters[2])
        if why:
            if student.model_problem and not why.startswith(KINEMATICS_FAILED):
                why += (" (the self-check builds your rows with your own robot, and your "
                        "model fails criterion 1: fix it first)")
            return False, why
    shapes = "; ".join(case["shape"]["what"] for case in cases)
    return True, (f"the same rows as the grader's, up to order and positive scaling, at "
                  f"{len(cases[0]['configurations'])} public configurations for each of: "
                  f"{shapes} (allowed difference {tolerances.ROW_TOLERANCE:g} per entry of a "
                  f"unit row)")


# ------------------------------------------------------------ the motion --

def motion_problem(student, data, kind):
    """Why the part's motion is not judged (what the grader's loop would stop
    at: DEFAULTS, the model, the rows at the homework's shape with the
    student's own VFI gain), or None."""
    if kind not in student.gates:
        student.gates[kind] = _motion_problem(student, data, kind)
    return student.gates[kind]


def _motion_problem(student, data, kind):
    parameters, why = student.parameters()
    if why:
        return f"not run: {why}"
    why = model_along_the_task(student, data)
    if why == KINEMATICS_FAILED:
        return why
    if why:
        return (f"not judged: your model is off along the task ({why}); the grader checks "
                f"fkm(q) and pose_jacobian(q) at every step of its loop and stops there")
    if rows_problem(student, kind, row_cases(data, kind, parameters[2])[0]):
        shape = "cube" if kind == "plane" else "sphere"
        return (f"not judged: your rows for the homework's {shape} with your VFI gain are "
                f"not the VFI's (see criterion {NUMBER[ROW_KEYS[kind]]}); the grader checks "
                f"them at every step of its loop and stops there")
    return None


def both_runs(student, data, kind, judge):
    """Judge a part's motion on the student's own runs with DEFAULTS, on the
    homework's targets and on the other public targets: ``judge(motion,
    targets, ends) -> (passed, text)``, only once the run approaches them."""
    why = motion_problem(student, data, kind)
    if why:
        return False, why
    homework, part = data["homework"], data["parts"][kind]
    verdicts = []
    for name, label in TARGETS:
        motion, why = student.motion(kind, name)
        if why:
            verdicts.append((False, label, why))
            continue
        targets, ends = numbers(part["targets"][name]), numbers(part["ends"][name])
        why = rubric.approach_problem(motion[2], ends, homework["segment_ends"],
                                      tolerances.END_POINT_TOLERANCE,
                                      tolerances.APPROACH_FRACTION)
        passed, text = judge(motion, targets, ends)
        if passed and why:
            passed, text = False, why
        verdicts.append((passed, label, text))
    passed = all(ok for ok, _, _ in verdicts)
    if len({text for _, _, text in verdicts}) == 1 and not passed:
        return False, f"on {HOMEWORK} and on {OTHER}: {verdicts[0][2]}"
    return passed, "; ".join(f"{label}: {text}" for _, label, text in
                             sorted(verdicts, key=lambda v: v[0]))


def check_cube(student, data):
    homework, cube = data["homework"], data["homework"]["cube"]

    def judge(motion, targets, ends):
        distances = rubric.cube_distances(motion[2], numbers(cube["centre"]), cube["half_side"])
        return rubric.judge_inside_cube(distances, cube["face_names"], homework["tau"],
                                        tolerances.CONSTRAINT_TOLERANCE)
    return both_runs(student, data, "plane", judge)


def check_ends(student, data, kind):
    what = "the cube's nearest point" if kind == "plane" else "the target"
    return both_runs(student, data, kind, lambda motion, targets, ends: rubric.judge_end_points(
        motion[2], ends, data["homework"]["segment_ends"], tolerances.END_POINT_TOLERANCE, what))


def check_sphere(student, data):
    homework, sphere = data["homework"], data["homework"]["sphere"]

    def judge(motion, targets, ends):
        distance, along = rubric.shaft_signals(*motion[1:], sphere["centre"])
        return rubric.judge_through_sphere(distance, along, sphere["radius"],
                                           homework["shaft_length"], homework["tau"],
                                           tolerances.CONSTRAINT_TOLERANCE)
    return both_runs(student, data, "sphere", judge)


def check_smooth(student, data, kind):
    """On the homework's targets, as the grader judges it."""
    why = motion_problem(student, data, kind)
    if why:
        return False, why
    motion, why = student.motion(kind, "homework")
    if why:
        return False, why
    homework = data["homework"]
    why = rubric.approach_problem(motion[2], numbers(data["parts"][kind]["ends"]["homework"]),
                                  homework["segment_ends"], tolerances.END_POINT_TOLERANCE,
                                  tolerances.APPROACH_FRACTION)
    if why:
        return False, why
    tau = homework["tau"]
    limit, window = tolerances.MAX_VELOCITY_CHANGE, tolerances.SMOOTHNESS_WINDOW
    smooth, change, at, peak = rubric.judge_smooth(motion[0], tau, homework["segment_ends"],
                                                   limit, window)
    span = f"{window} steps ({1e3 * window * tau:.0f} ms)"
    allowed = f"(allowed {limit:g} rad/s within {span}; peak |u| {peak:.2f} rad/s)"
    if smooth:
        return True, f"largest change of a joint velocity within {span}: {change:.3f} rad/s {allowed}"
    return False, (f"a joint velocity changes by {change:.3f} rad/s within {span} from "
                   f"t = {at:.2f} s, away from the target switches {allowed}")


# ----------------------------------------------------------- the figures --

def figure_signals(data, kind, tips, shaft_distance=None):
    """What the figures must show for a run on the homework's targets."""
    homework = data["homework"]
    targets = numbers(data["parts"][kind]["targets"]["homework"])
    if kind == "plane":
        cube = homework["cube"]
        faces = zip(cube["face_names"],
                    rubric.cube_distances(tips, numbers(cube["centre"]), cube["half_side"]).T)
        return figures.signals(tips, targets, homework["steps_per_target"], faces=faces)
    return figures.signals(tips, targets, homework["steps_per_target"],
                           shaft_distance=numbers(shaft_distance),
                           radius=homework["sphere"]["radius"])


def check_figures(student, data, kind):
    """The part's script run alone with the public figure parameters, its
    figures against the grader's own run with them."""
    part, stored = manifest.PARTS[kind], data["parts"][kind]["figures"]
    given = parameters_text(stored["parameters"])
    values, why = student.figures(kind, stored["parameters"])
    if why:
        kinematics = student.robot()[1]
        if kinematics and kinematics.split("failed: ", 1)[-1].split(" (at ")[0] in why:
            return False, KINEMATICS_FAILED
        return False, f"python {part.script} --figures DIR {given} failed: {why}"
    signals = figure_signals(data, kind, numbers(stored["tips"]), stored.get("shaft_distance"))
    other = None
    if not motion_problem(student, data, kind):
        motion, why = student.motion(kind, "homework")
        if not why:
            distance = rubric.shaft_signals(*motion[1:], data["homework"]["sphere"]["centre"])[0]
            other = figure_signals(data, kind, motion[2], distance)
    return figures.judge_part(part, values, signals, tolerances.FIGURE_POINTS,
                              tolerances.FIGURE_TOLERANCE, given, other)


# -------------------------------------------------------------- the loop --

def loop_note(student, data, kind):
    """A note on the student's own loop against the grader's stored runs of
    the part (other targets and parameters; a moved cube or sphere)."""
    if motion_problem(student, data, kind):
        return None
    runs, problems, compared = data["parts"][kind]["runs"], [], []
    for name in ("other", "moved"):
        stored = runs[name]
        parameters = stored["parameters"]
        shape = stored.get("shape") or homework_shape(data, kind, parameters[2])
        targets = (OTHER if name == "other" else HOMEWORK) + f" with {parameters_text(parameters)}"
        what = targets + (f" and {stored['shape']['what']}" if name == "moved" else "")
        q, why = student.run(kind, stored["targets"], parameters, shape_arguments(shape))
        shaft, why = (None, why) if why else student.shaft(q)
        if why:
            problems.append(f"on {what}: {why}")
            continue
        off = np.linalg.norm(shaft[1] - numbers(stored["tips"]), axis=1)
        allowed = tolerances.END_POINT_TOLERANCE
        if not off.max() <= allowed:
            k = int(np.argmax(~(off <= allowed)))
            problems.append(f"on {what} the tip is {1e3 * off[k]:.3f} mm from the grader's "
                            f"at t = {data['homework']['tau'] * k:.2f} s")
        compared.append(what)
    if problems:
        return (f"{LABELS[kind]}: your own loop (vs050_common.simulate_targets) differs from "
                f"the grader's loop: " + "; ".join(problems) + f" (allowed "
                f"{1e3 * tolerances.END_POINT_TOLERANCE:g} mm at every sample). The grader "
                f"runs its own loop, so this costs the figures there; here it is also the "
                f"motion judged")
    return (f"{LABELS[kind]}: your own loop agrees with the grader's, within "
            f"{1e3 * tolerances.END_POINT_TOLERANCE:g} mm at every sample, on "
            + " and on ".join(compared))


# ------------------------------------------------------------ the report --

def checks(student, data):
    """{criterion key: check()}, as the grader's criteria.checks."""
    return {
        "model": lambda: check_model(student, data),
        "planes": lambda: check_planes(student, data),
        "plane_rows": lambda: check_rows(student, data, "plane"),
        "cube": lambda: check_cube(student, data),
        "cube_ends": lambda: check_ends(student, data, "plane"),
        "plane_figures": lambda: check_figures(student, data, "plane"),
        "plane_smooth": lambda: check_smooth(student, data, "plane"),
        "sphere_row": lambda: check_rows(student, data, "sphere"),
        "sphere": lambda: check_sphere(student, data),
        "sphere_targets": lambda: check_ends(student, data, "sphere"),
        "sphere_figures": lambda: check_figures(student, data, "sphere"),
        "sphere_smooth": lambda: check_smooth(student, data, "sphere"),
    }


def self_check(folder):
    """The report (as the grader's) of the self-check of ``folder``."""
    data = json.loads(DATA.read_text())
    student = Student(folder, data)
    if str(student.folder) not in sys.path:
        sys.path.insert(0, str(student.folder))
    judged, found = [], checks(student, data)
    for number, key, description in manifest.CRITERIA:
        try:
            passed, reason = found[key]()
        except Exception as error:  # noqa: BLE001 - the check must not crash
            passed, reason = False, (f"the self-check could not check this "
                                     f"({type(error).__name__}: {error})")
        if key == "model":
            student.model_problem = None if passed else reason
        judged.append({"number": number, "key": key, "criterion": description,
                       "passed": bool(passed), "reason": report.printable(reason)})
    notes = [why for why in (student.import_failure(kind) for kind in LABELS) if why]
    for kind in LABELS:
        try:
            notes.append(loop_note(student, data, kind))
        except Exception as error:  # noqa: BLE001 - the check must not crash
            notes.append(f"{LABELS[kind]}: the self-check could not compare your loop with "
                         f"the grader's ({type(error).__name__}: {error})")
    notes = [note for note in notes if note]
    return report.finish({
        "submission": f"self-check on public inputs, {folder}", "warnings": [FIRST_LINE],
        "notes": [report.printable(note) for note in notes], "criteria": judged,
        "isolation": {"mode": "none", "description": "none: the self-check runs your files "
                                                     "in this Python, as you would"}})


def main():
    """check.py: the self-check of the folder check.py is in; exit status 0
    when every criterion passed."""
    found = self_check(HERE.parent)
    print(report.format_report(found))
    return 0 if found["passed"] == found["total"] else 1


tolerances = manifest.load_tolerances(TOLERANCES)
