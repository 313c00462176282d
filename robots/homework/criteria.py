"""The homework's criteria (``manifest.CRITERIA``), each judged from the
grader's own runs and its own kinematics.

Every check returns (passed, reason). A check reads only the runs of its
own part (and the model's), so that a mistake in one part costs nothing in
the other; a motion is judged only once it approaches its targets, and only
on values checked finite first (``rubric.finite_problem``): NaN or an
infinity fails, with that reason, whatever comparison would follow.
"""
import numpy as np

from . import dualquat, figures, loop, manifest, rows, rubric
from . import geometry as hw
from .inputs import parameters_text, row_shapes
from .report import metres, printable

tolerances = manifest.load_tolerances()


def array(values, what):
    """A float array of ``values``, or a ValueError saying what is wrong."""
    try:
        return np.asarray(values, dtype=float)
    except Exception:  # noqa: BLE001 - ragged, nested too deep, not numbers
        raise ValueError(f"{what} is not an array of numbers") from None


# --------------------------------------------------------------- the model --

def check_model(model_run, inputs):
    why = model_run.import_failure()
    if why:
        return False, f"importing robots.vs050 failed: {why}"
    values, why = model_run.value("kinematics")
    if why:
        return False, f"VS050RobotDH.kinematics() failed: {why}"
    if values != 6:
        return False, f"the model has {printable(values)} joints, the VS050 has 6"
    count = len(inputs.model_configurations)
    values, why = model_run.value("fkm")
    if why:
        return False, f"fkm(q) failed: {why}"
    try:
        poses = array(values, "fkm(q)")
    except ValueError as error:
        return False, str(error)
    if poses.shape != (count, 8):
        return False, f"fkm(q) gave {poses.shape[1:] or 'no'} coefficients, a pose has 8"
    why = rubric.finite_problem(poses, "fkm(q)")
    if why:
        return False, why
    tolerance = tolerances.GEOMETRY_TOLERANCE
    expected = [hw.joint_frames(q) for q in inputs.model_configurations]
    tip_error = max(dualquat.pose_difference(v, frames[-1] @ hw.dh_transform(0, hw.SHAFT_LENGTH, 0, 0))
                    for v, frames in zip(poses, expected))
    if not tip_error <= tolerance:
        return False, pose_problem(model_run, poses, expected, tip_error, count)
    values, why = model_run.value("jacobians")
    if why:
        return False, f"fkm(q) agrees, but pose_jacobian(q) failed: {why}"
    try:
        jacobians = array(values, "pose_jacobian(q)")
    except ValueError as error:
        return False, str(error)
    if jacobians.shape != (count, 8, 6):
        return False, (f"pose_jacobian(q) gave an array of shape {jacobians.shape[1:]}, "
                       f"the VS050's is (8, 6)")
    why = rubric.finite_problem(jacobians, "pose_jacobian(q)")
    if why:
        return False, why
    for q, x, J in zip(inputs.model_configurations, poses, jacobians):
        why = loop.kinematics_problem(x, J, q)
        if why:
            return False, f"fkm(q) agrees with the DH table, but {why}"
    return True, (f"fkm(q) and pose_jacobian(q) agree with the DH table and the 0.2 m shaft "
                  f"at {count} random configurations (largest pose difference "
                  f"{tip_error:.1e}, allowed {tolerance:g})")


def pose_problem(model_run, poses, expected, tip_error, count):
    """Which part of the model is off, when its poses are."""
    tolerance = tolerances.GEOMETRY_TOLERANCE
    reason = f"fkm(q) differs from the DH table with the shaft by up to {tip_error:.3g}"
    values, why = model_run.value("frames")
    try:
        frames = None if why else array(values, "raw_fkm(q, i)")
    except ValueError:
        frames = None
    if frames is None or frames.shape != (count, 6, 8) or rubric.finite_problem(frames, ""):
        return reason
    return dualquat.frames_problem(reason, poses, frames, expected, tolerance)


# ------------------------------------------------------------ the planes --

def check_planes(plane_run):
    values, why = plane_run.value("planes")
    if why:
        return False, f"cube_planes() failed: {why}"
    if not (isinstance(values, dict) and isinstance(values.get("names"), list)):
        return False, "cube_planes() gave an answer that is not the runner's: not graded"
    names = [printable(name) for name in values["names"]]
    try:
        planes = array(values.get("planes"), "cube_planes()")
    except ValueError as error:
        return False, str(error)
    return rubric.judge_planes(names, planes, hw.CUBE_CENTRE, hw.CUBE_HALF_SIDE,
                               tolerances.GEOMETRY_TOLERANCE)


# -------------------------------------------------------------- the rows --

def own_vfi_gain(part_run):
    """The submission's own VFI gain (its DEFAULTS), if it gave one."""
    record = part_run.steps.get("parameters")
    if record and record.get("ok"):
        return record["values"][2]
    return None


def check_rows(part_run, inputs, call, what):
    kind = part_run.kind
    values, why = part_run.value("rows")
    if why:
        return False, f"{call} failed: {why}"
    if not isinstance(values, list) or len(values) != len(inputs.row_configurations):
        return False, f"{call} gave an answer that is not the runner's: not graded"
    shape = row_shapes(inputs)[kind]
    homework = loop.homework_shape(kind, shape["vfi_gain"])
    for number, (q, entry) in enumerate(zip(inputs.row_configurations, values), start=1):
        where = f"{call} at the grader's configuration {number} of {len(values)} ({what})"
        try:
            found = rows.Rows.read((entry or {}).get("W"), (entry or {}).get("w"))
        except (ValueError, AttributeError) as error:
            return False, f"{where}: {error}"
        why = loop.compare_rows(kind, found, q, shape, homework=homework,
                                own_gain=own_vfi_gain(part_run))
        if why:
            return False, f"{where}: {why}"
    return True, (f"the same rows as the grader's, up to order and positive scaling, at "
                  f"{len(values)} configurations ({what}; allowed difference "
                  f"{tolerances.ROW_TOLERANCE:g} per entry of a unit row)")


def check_plane_rows(plane_run, inputs):
    centre, half = inputs.row_cube
    return check_rows(
        plane_run, inputs, "plane_constraint(robot, planes, vfi_gain)",
        f"a cube centred at {metres(centre)} with half side {1e3 * half:.1f} mm, "
        f"eta_d = {inputs.row_vfi_gain:.3f}: -J_d qdot <= eta_d d per face")


def check_sphere_row(sphere_run, inputs):
    centre, radius = inputs.row_sphere
    return check_rows(
        sphere_run, inputs, "sphere_constraint(robot, vfi_gain, centre, radius)",
        f"a sphere at {metres(centre)} of radius {1e3 * radius:.2f} mm, "
        f"eta_d = {inputs.row_vfi_gain:.3f}: J_D qdot <= eta_d (D_safe - D), D the "
        f"squared distance")


# ------------------------------------------------------------ the motion --

def homework_targets(kind):
    return hw.PLANE_TARGETS if kind == "plane" else hw.SPHERE_TARGETS


def expected_ends(kind, targets):
    """Where each segment should end: the cube's point nearest the target
    (part 1), the target itself (part 2)."""
    if kind == "plane":
        return np.clip(targets, hw.CUBE_CENTRE - hw.CUBE_HALF_SIDE,
                       hw.CUBE_CENTRE + hw.CUBE_HALF_SIDE)
    return np.asarray(targets, dtype=float)


def trajectory(part_run, step, label):
    """(q, None): the grader's own run of the task (``step``: "simulate" on
    the homework's targets, "hidden" on the grader's), checked finite, else
    (None, why)."""
    values, why = part_run.value(step)
    if why and why.startswith("not run:"):
        return None, why
    if why:
        return None, f"the grader's run failed: {why}"
    try:
        q = array(values, "the grader's run")
    except ValueError as error:
        return None, str(error)
    why = rubric.finite_problem(q, "the grader's run")
    if why or q.shape != (hw.SAMPLES, 6):
        return None, why or f"the grader's run on {label} has shape {q.shape}"
    return q, None


def approach_problem(kind, q, targets):
    return rubric.approach_problem(hw.shaft(q)[1], expected_ends(kind, targets),
                                   hw.SEGMENT_ENDS, tolerances.END_POINT_TOLERANCE,
                                   tolerances.APPROACH_FRACTION)


def both_runs(part_run, hidden_targets, judge):
    """Judge a part on the homework's targets and on the grader's:
    ``judge(q, targets) -> (passed, text)``, only once ``q`` approaches them."""
    verdicts = []
    for step, label, targets in (("simulate", "the homework's targets",
                                  homework_targets(part_run.kind)),
                                 ("hidden", "the grader's targets", hidden_targets)):
        q, why = trajectory(part_run, step, label)
        if why:
            verdicts.append((False, label, why))
            continue
        why = approach_problem(part_run.kind, q, targets)
        passed, text = judge(q, targets)
        if passed and why:      # its own failure says more, when it has one
            passed, text = False, why
        verdicts.append((passed, label, text))
    passed = all(ok for ok, _, _ in verdicts)
    if len({text for _, _, text in verdicts}) == 1 and not passed:
        text = verdicts[0][2]
        return False, (text if text.startswith("not run:")
                       else f"on the homework's targets and on the grader's: {text}")
    # A failure first: it is what the reader needs.
    return passed, "; ".join(f"{label}: {text}" for _, label, text in
                             sorted(verdicts, key=lambda v: v[0]))


def check_cube(plane_run, inputs):
    def judge(q, targets):
        distances = rubric.cube_distances(hw.shaft(q)[1], hw.CUBE_CENTRE, hw.CUBE_HALF_SIDE)
        return rubric.judge_inside_cube(distances, hw.CUBE_FACE_NAMES, hw.TAU,
                                        tolerances.CONSTRAINT_TOLERANCE)
    return both_runs(plane_run, inputs.plane_targets, judge)


def check_cube_ends(plane_run, inputs):
    return both_runs(plane_run, inputs.plane_targets, lambda q, targets: (
        rubric.judge_end_points(hw.shaft(q)[1], expected_ends("plane", targets),
                                hw.SEGMENT_ENDS, tolerances.END_POINT_TOLERANCE,
                                "the cube's nearest point")))


def shaft_signals(q):
    """(distance of the shaft's line to p2, where along the shaft from the
    flange its point nearest p2 is) at each sample [m]."""
    return rubric.shaft_signals(*hw.shaft(q), hw.SPHERE_CENTRE)


def check_sphere(sphere_run, inputs):
    def judge(q, targets):
        distance, along = shaft_signals(q)
        return rubric.judge_through_sphere(distance, along, hw.SPHERE_RADIUS,
                                           hw.SHAFT_LENGTH, hw.TAU,
                                           tolerances.CONSTRAINT_TOLERANCE)
    return both_runs(sphere_run, inputs.sphere_targets, judge)


def check_sphere_targets(sphere_run, inputs):
    return both_runs(sphere_run, inputs.sphere_targets, lambda q, targets: (
        rubric.judge_end_points(hw.shaft(q)[1], targets, hw.SEGMENT_ENDS,
                                tolerances.END_POINT_TOLERANCE, "the target")))


def homework_run(part_run):
    """The grader's run of a part on the homework's own targets: (q, None),
    or (None, why) when it failed or does not approach its targets."""
    q, why = trajectory(part_run, "simulate", "the homework's targets")
    if why:
        return None, why
    why = approach_problem(part_run.kind, q, homework_targets(part_run.kind))
    return (None, why) if why else (q, None)


def check_smooth(part_run):
    """Judged on the homework's targets by rubric.judge_smooth."""
    q, why = homework_run(part_run)
    if why:
        return False, why
    limit, window = tolerances.MAX_VELOCITY_CHANGE, tolerances.SMOOTHNESS_WINDOW
    smooth, change, at, peak = rubric.judge_smooth(q, hw.TAU, hw.SEGMENT_ENDS, limit, window)
    span = f"{window} steps ({1e3 * window * hw.TAU:.0f} ms)"
    allowed = f"(allowed {limit:g} rad/s within {span}; peak |u| {peak:.2f} rad/s)"
    if smooth:
        return True, f"largest change of a joint velocity within {span}: {change:.3f} rad/s {allowed}"
    return False, (f"a joint velocity changes by {change:.3f} rad/s within {span} from "
                   f"t = {at:.2f} s, away from the target switches {allowed}")


# ----------------------------------------------------------- the figures --

def figure_signals(kind, q):
    """What the figures must show for the run ``q`` on the homework's
    targets, as the grader computes it: {shows: [(name, signal per sample)]}."""
    tips = hw.shaft(q)[1]
    targets = homework_targets(kind)
    if kind == "plane":
        faces = zip(hw.CUBE_FACE_NAMES,
                    rubric.cube_distances(tips, hw.CUBE_CENTRE, hw.CUBE_HALF_SIDE).T)
        return figures.signals(tips, targets, hw.STEPS_PER_TARGET, faces=faces)
    return figures.signals(tips, targets, hw.STEPS_PER_TARGET,
                           shaft_distance=shaft_signals(q)[0], radius=hw.SPHERE_RADIUS)


def check_figures(figure_run, part_run, inputs):
    """The figures of a part's script, run with the grader's figure
    parameters in a run of its own, against the grader's own run of the
    task with those parameters."""
    part = manifest.PARTS[figure_run.part]
    given = parameters_text(inputs.figure_parameters)
    values, why = figure_run.value("figures")
    if why:
        return False, (why if why.startswith("not run:") else
                       f"python {part.script} --figures DIR {given} failed: {why}")
    q = loop.own_run(part.key, homework_targets(part.key), inputs.figure_parameters)
    other = None
    if part_run is not None:
        own, why = trajectory(part_run, "simulate", "the homework's targets")
        if not why:
            other = figure_signals(part.key, own)
    return figures.judge_part(part, values, figure_signals(part.key, q),
                              tolerances.FIGURE_POINTS, tolerances.FIGURE_TOLERANCE,
                              given, other)


def checks(runs, inputs):
    """{criterion key: check()} for the runs of one grading."""
    plane, sphere = runs["plane"], runs["sphere"]
    return {
        "model": lambda: check_model(runs["model"], inputs),
        "planes": lambda: check_planes(plane),
        "plane_rows": lambda: check_plane_rows(plane, inputs),
        "cube": lambda: check_cube(plane, inputs),
        "cube_ends": lambda: check_cube_ends(plane, inputs),
        "plane_figures": lambda: check_figures(runs["plane_figures"], plane, inputs),
        "plane_smooth": lambda: check_smooth(plane),
        "sphere_row": lambda: check_sphere_row(sphere, inputs),
        "sphere": lambda: check_sphere(sphere, inputs),
        "sphere_targets": lambda: check_sphere_targets(sphere, inputs),
        "sphere_figures": lambda: check_figures(runs["sphere_figures"], sphere, inputs),
        "sphere_smooth": lambda: check_smooth(sphere),
    }
