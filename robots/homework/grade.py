"""Grade DQ8 homework submissions: ``python -m robots.homework.grade FOLDER``.

A submission is a folder in the starter's layout (``python -m
robots.homework.starter``, the files of ``manifest.FILES``), or a zip of it.
``--each FOLDER`` grades every subfolder (or zip) of FOLDER, one student
each, ``--jobs`` runs at a time. The report prints one line per criterion,
PASS or FAIL with the reason; ``--out`` (default ``_build/grades``) receives
one JSON and one text report per submission and, with ``--each``,
``summary.csv`` and ``summary.json``.

How a submission is graded:

1. It is taken in (``submissions.py``): copied fresh, without links or
   bytecode, a zip checked before it is extracted.
2. The grader draws inputs the submission cannot know (``draw_inputs``):
   configurations for the model, four targets for each part, and a cube, a
   sphere, a VFI gain and configurations for the constraint checks.
3. Three runs (``runner.py``), each in its own sandbox (``sandbox.py``) with
   a time limit: the model at the grader's configurations; part 1 and
   part 2, each: its parameters, its constraint rows at the grader's
   configurations (and part 1's planes), ``simulate()`` on the homework's
   targets and on the grader's, and its script with ``--figures DIR``.
4. Everything is judged here from the joint trajectories and the rows, with
   the grader's own kinematics (``geometry.py``) and its own statement of
   the homework's numbers; nothing the submission reports about itself is
   trusted. Every threshold comes from
   ``notebooks/solutions/homework_tolerances.py``, which the homework's
   statement quotes.
"""
import argparse
import csv
import json
import os
import shutil
import signal
import sys
import tempfile
import threading
import traceback
import unicodedata
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import geometry as hw
from . import manifest, rubric, sandbox, submissions

#: Wall-clock limit of each of the three runs [s]; the reference needs a few.
DEFAULT_TIME_LIMIT = 120.0
#: How many runs go at the same time (one per core).
DEFAULT_JOBS = max(1, os.cpu_count() or 1)


tolerances = manifest.load_tolerances()

#: (number, key, what it checks).
CRITERIA = [
    (1, "model", "the VS050 model, with its 20 cm shaft, agrees with an "
                 "independent DH computation"),
    (2, "planes", "the six planes' normals point into the cube"),
    (3, "plane_rows", "plane_constraint gives the six point-to-plane VFI rows"),
    (4, "cube", "the tool tip never leaves the cube"),
    (5, "cube_ends", "each segment of part 1 ends at the cube's point nearest "
                     "its target"),
    (6, "sphere_row", "sphere_constraint gives the line-to-point VFI row"),
    (7, "sphere", "the shaft enters the sphere and, once in, stays within 5 mm "
                  "of p2, its nearest point to p2 on the physical shaft"),
    (8, "sphere_targets", "each target of part 2 is reached"),
    (9, "figures", "both parts write the figures they ask for"),
    (10, "smooth", "the control is smooth"),
]
#: Which run each criterion judges.
RUN_OF = {"model": "model", "planes": "plane", "plane_rows": "plane", "cube": "plane",
          "cube_ends": "plane", "sphere_row": "sphere", "sphere": "sphere",
          "sphere_targets": "sphere", "figures": ("plane", "sphere"),
          "smooth": ("plane", "sphere")}
KINDS = ("model", "plane", "sphere")


class SandboxUnavailable(RuntimeError):
    """The sandbox cannot run here, and grading without it was not asked for."""


# ------------------------------------------------------- text from outside --

def printable(text):
    """``text`` with every control or format character escaped (``\\r``,
    ``\\x1b``, a right-to-left override...), so that what a submission says
    cannot rewrite a line of the report on a terminal."""
    out = []
    for char in str(text):
        if unicodedata.category(char) in ("Cc", "Cf", "Zl", "Zp"):
            out.append(repr(char)[1:-1] if char in "\r\n\t" else f"\\u{ord(char):04x}")
        else:
            out.append(char)
    return "".join(out)


def metres(point):
    return "(" + ", ".join(f"{value:.3f}" for value in point) + ") m"


# --------------------------------------------------------------- inputs --

@dataclass
class Inputs:
    """What the grader chooses, unknown to the submission."""

    seed: int
    model_configurations: np.ndarray   #: (50, 6) [rad]
    plane_targets: np.ndarray          #: (4, 3) part 1's other targets [m]
    sphere_targets: np.ndarray         #: (4, 3) part 2's other targets [m]
    row_configurations: np.ndarray     #: (5, 6) where the rows are compared [rad]
    row_cube: tuple                    #: (centre (3,), half side) [m]
    row_sphere: tuple                  #: (centre (3,), radius) [m]
    row_vfi_gain: float                #: [1/s]

    def summary(self):
        return {"seed": self.seed, "plane_targets": self.plane_targets.tolist(),
                "sphere_targets": self.sphere_targets.tolist(),
                "row_cube": [self.row_cube[0].tolist(), self.row_cube[1]],
                "row_sphere": [self.row_sphere[0].tolist(), self.row_sphere[1]],
                "row_vfi_gain": self.row_vfi_gain}


def draw_inputs(seed=None):
    """Fresh inputs (from ``seed``, if given, to reproduce a grading).

    The targets come from the boxes the homework states
    (``homework_tolerances``); the rest only needs to be generic.
    """
    if seed is None:
        seed = int.from_bytes(os.urandom(4), "little")
    rng = np.random.default_rng(seed)
    half = tolerances.PLANE_TARGET_HALF_SIDE
    plane_targets = hw.CUBE_CENTRE + rng.uniform(-half, half, size=(4, 3))
    low = [tolerances.SPHERE_TARGET_X[0], 0.0, tolerances.SPHERE_TARGET_Z[0]]
    high = [tolerances.SPHERE_TARGET_X[1], 0.0, tolerances.SPHERE_TARGET_Z[1]]
    sphere_targets = np.vstack([hw.SPHERE_TARGETS[0], rng.uniform(low, high, size=(3, 3))])
    return Inputs(
        seed=seed,
        model_configurations=rng.uniform(-np.pi, np.pi, size=(50, 6)),
        plane_targets=plane_targets,
        sphere_targets=sphere_targets,
        row_configurations=hw.INITIAL_Q + rng.uniform(-0.4, 0.4, size=(5, 6)),
        row_cube=(hw.CUBE_CENTRE + rng.uniform(-0.05, 0.05, 3),
                  float(rng.uniform(0.02, 0.04))),
        row_sphere=(hw.SPHERE_CENTRE + rng.uniform(-0.02, 0.02, 3),
                    float(rng.uniform(0.003, 0.008))),
        row_vfi_gain=float(rng.uniform(2.0, 10.0)),
    )


def requests(inputs):
    """What each of the three runs is asked (the runner's request, less the
    paths and limits that the sandbox adds)."""
    robot = {"dh": [list(row) for row in hw.DH_TABLE], "shaft": hw.SHAFT_LENGTH}
    faces = hw.cube_faces(*inputs.row_cube)
    rows = {"configurations": inputs.row_configurations.tolist(),
            "vfi_gain": inputs.row_vfi_gain}
    return {
        "model": {"kind": "model",
                  "configurations": inputs.model_configurations.tolist()},
        "plane": {"kind": "plane", "robot": robot,
                  "targets": inputs.plane_targets.tolist(),
                  "rows": dict(rows, planes=[(name, n.tolist(), offset)
                                             for name, n, offset in faces])},
        "sphere": {"kind": "sphere", "robot": robot,
                   "targets": inputs.sphere_targets.tolist(),
                   "rows": dict(rows, centre=inputs.row_sphere[0].tolist(),
                                radius=inputs.row_sphere[1])},
    }


# ------------------------------------------------------------- the runs --

SIGNALS = {signal.SIGXCPU: "cpu", signal.SIGXFSZ: "file_size"}


class Run:
    """One sandboxed run, read: its steps, and why it stopped if it did."""

    def __init__(self, kind, outcome, limits, time_limit, submission_path=None):
        self.kind, self.outcome, self.limits = kind, outcome, limits
        self.time_limit = time_limit
        self.steps, self.problem = {}, None
        self._replace = submission_path
        tampered = outcome.malformed > 0
        for record in outcome.records:
            name = record.get("step") if isinstance(record, dict) else None
            if not isinstance(name, str) or name in self.steps:
                tampered = True
                continue
            self.steps[name] = record
        output = outcome.stdout + "\n" + outcome.stderr
        if outcome.start_error:
            self.problem = outcome.start_error
        elif "runner" in self.steps:
            self.problem = (f"the grader's runner failed "
                            f"({last_line(str(self.steps['runner'].get('error')))}); "
                            f"please report it with the submission")
        elif tampered:
            self.problem = ("its record was written to by something other than the "
                            "grader's runner (a step recorded twice, or a line that "
                            "is not the runner's): the run is not graded")
        elif "Traceback (most recent call last)" in output:
            self.problem = (f"the submission printed a traceback: "
                            f"{self.text(last_line(outcome.stderr) or last_line(outcome.stdout))}")

    def text(self, text):
        """Text from the run, without the no-sandbox scratch path of the copy."""
        if self._replace:
            text = text.replace(self._replace, sandbox.SUBMISSION)
        return text

    def stopped(self):
        """Why the run ended before a step it did not record."""
        outcome = self.outcome
        if outcome.timed_out:
            why = (f"the run was stopped at the time limit of {self.time_limit:g} s (an "
                   f"endless loop, or a run far slower than the task needs)")
            if outcome.processes_at_end >= self.limits.processes - 1:
                why += (f"; {outcome.processes_at_end} processes were running, at "
                        f"{self.limits.words('processes')}")
            return why
        code = outcome.exit_code
        if code is not None and code > 128:
            number = code - 128
            try:
                name = signal.Signals(number).name
            except ValueError:
                name = f"signal {number}"
            limit = SIGNALS.get(number)
            if limit:
                return (f"the run was killed ({name}): it reached "
                        f"{self.limits.words(limit, cpu=int(self.time_limit) + 1)}")
            if number == signal.SIGKILL:
                return (f"the run was killed ({name}): at the hard stop of "
                        f"{self.limits.words('cpu', cpu=int(self.time_limit) + 1)}, or out of memory")
            return (f"the run crashed ({name})" + (", possibly at " + self.limits.words(
                "memory") if number in (signal.SIGSEGV, signal.SIGABRT, signal.SIGBUS)
                else ""))
        if outcome.output_cut:
            return f"the run ended after its output reached {self.limits.words('file_size')}"
        return f"the run ended (exit status {code}) before it got there"

    def value(self, step):
        """(values, None) if ``step`` worked, else (None, why)."""
        if self.problem:
            return None, self.problem
        imported = self.steps.get("import")
        if imported is not None and not imported.get("ok") and step != "import":
            return None, f"importing the submission failed: {self.failure(imported)}"
        record = self.steps.get(step)
        if record is None:
            return None, self.stopped()
        if not record.get("ok"):
            return None, self.failure(record)
        return record.get("values"), None

    def failure(self, record):
        error = record.get("error") or {}
        text = self.text(str(error.get("error", "it failed")))
        if error.get("where"):
            text += f" (at {self.text(str(error['where']))})"
        limit = error.get("limit")
        if limit in ("memory", "file_size", "processes"):
            text += f": it reached {self.limits.words(limit)}"
        return text

    def summary(self):
        outcome = self.outcome
        return {"kind": self.kind, "started": outcome.started,
                "seconds": round(outcome.seconds, 2),
                "problem": self.problem, "timed_out": outcome.timed_out,
                "exit_code": outcome.exit_code, "output_cut": outcome.output_cut,
                "uid": outcome.uid, "pid_namespace": outcome.namespace,
                "left_running": outcome.leftover,
                "steps": {name: ("ok" if record.get("ok") else self.failure(record))
                          for name, record in self.steps.items()},
                "stdout_tail": self.text(outcome.stdout[-2000:]),
                "stderr_tail": self.text(outcome.stderr[-2000:])}


def last_line(text):
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1].strip() if lines else ""


def array(values, what):
    """A float array of ``values``, or a ValueError saying what is wrong."""
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{what} is not an array of numbers") from None


def not_finite(values, what):
    """Why ``values`` cannot be judged (NaN, infinite), or None."""
    bad = ~np.isfinite(values)
    if bad.any():
        return f"{what} holds NaN or infinite values ({int(bad.sum())} of {bad.size})"
    return None


# ----------------------------------------------------------- the criteria --

def trajectory(part_run, step, label):
    """(q, None) if ``step`` gave a trajectory of the task's shape, else (None, why)."""
    call = "simulate()" if step == "simulate" else "simulate(targets=...)"
    values, why = part_run.value(step)
    if why:
        return None, f"{call} ({label}) failed: {why}"
    try:
        q = array(values, f"{call}.q")
    except ValueError as error:
        return None, str(error)
    if q.shape != (hw.SAMPLES, 6):
        return None, (f"wrong interface: {call}.q has shape {q.shape}, expected "
                      f"({hw.SAMPLES}, 6): q(0) and the state after each of the "
                      f"4 x {hw.STEPS_PER_TARGET} steps of tau = {hw.TAU} s")
    why = not_finite(q, f"{call}.q")
    if why:
        return None, why
    off = np.abs(q[0] - hw.INITIAL_Q)
    joint = int(np.argmax(off))
    if off[joint] > tolerances.Q0_TOLERANCE:
        return None, (f"q[0] is not the homework's q(0): joint {joint + 1} differs by "
                      f"{off[joint]:.2e} rad (allowed {tolerances.Q0_TOLERANCE:g} rad)")
    return q, None


def both_runs(part_run, inputs_targets, judge):
    """Judge a part on the homework's targets and on the grader's:
    ``judge(q, targets) -> (passed, text)``."""
    homework = hw.PLANE_TARGETS if part_run.kind == "plane" else hw.SPHERE_TARGETS
    verdicts = []
    for step, label, targets in (("simulate", "the homework's targets", homework),
                                 ("hidden", "the grader's targets", inputs_targets)):
        q, why = trajectory(part_run, step, label)
        if why:
            verdicts.append((False, why))
            continue
        passed, text = judge(q, targets)
        verdicts.append((passed, f"{label}: {text}"))
    passed = all(ok for ok, _ in verdicts)
    # A failure first: it is what the reader needs.
    return passed, "; ".join(text for ok, text in sorted(verdicts, key=lambda v: v[0]))


def check_model(model_run, inputs):
    values, why = model_run.value("kinematics")
    if why:
        return False, f"VS050RobotDH.kinematics() failed: {why}"
    values, why = model_run.value("dimension")
    if why:
        return False, f"VS050RobotDH.kinematics() failed: {why}"
    if values != 6:
        return False, f"the model has {printable(values)} joints, the VS050 has 6"
    values, why = model_run.value("fkm")
    if why:
        return False, f"fkm(q) failed: {why}"
    count = len(inputs.model_configurations)
    tips = array(values, "fkm(q)")
    if tips.shape != (count, 8):
        return False, f"fkm(q) gave {tips.shape[1:] or 'no'} coefficients, a pose has 8"
    why = not_finite(tips, "fkm(q)")
    if why:
        return False, why
    tolerance = tolerances.GEOMETRY_TOLERANCE
    expected = [hw.joint_frames(q) for q in inputs.model_configurations]
    tip_error = max(hw.pose_difference(v, frames[-1] @ hw.dh_transform(0, hw.SHAFT_LENGTH, 0, 0))
                    for v, frames in zip(tips, expected))
    if tip_error <= tolerance:
        return True, (f"fkm(q) agrees with the DH table and the 0.2 m shaft at {count} "
                      f"random configurations (largest difference {tip_error:.1e}, "
                      f"allowed {tolerance:g})")
    reason = f"fkm(q) differs from the DH table with the shaft by up to {tip_error:.3g}"
    values, why = model_run.value("frames")
    frames = None if why else array(values, "raw_fkm(q, i)")
    if frames is None or frames.shape != (count, 6, 8) or not np.all(np.isfinite(frames)):
        return False, reason
    for joint in range(6):
        error = max(hw.pose_difference(v[joint], frames_q[joint])
                    for v, frames_q in zip(frames, expected))
        if error > tolerance:
            return False, (f"{reason}: joint {joint + 1}'s frame (raw_fkm(q, {joint})) "
                           f"is off by up to {error:.3g}, the frames before it agree: "
                           f"check row {joint + 1} of the DH table")
    flange_error = max(hw.pose_difference(v, frames_q[-1])
                       for v, frames_q in zip(tips, expected))
    if flange_error <= tolerance:
        return False, (f"{reason}: the joints agree but fkm(q) is the flange: the "
                       f"20 cm shaft (the effector) is missing")
    return False, (f"{reason}: the joints agree, so the effector is not 0.2 m "
                   f"along the last joint's z axis")


def check_planes(plane_run):
    values, why = plane_run.value("planes")
    if why:
        return False, f"cube_planes() failed: {why}"
    names = [printable(name) for name in values["names"]]
    planes = array(values["planes"], "cube_planes()")
    tolerance = tolerances.GEOMETRY_TOLERANCE
    if planes.ndim != 2 or len(planes) != 6 or planes.shape[1] != 8:
        return False, f"cube_planes() must give 6 planes, it gave {len(planes)}"
    why = not_finite(planes, "cube_planes()")
    if why:
        return False, why
    faces, problems = set(), []
    for number, (plane, name) in enumerate(zip(planes, names)):
        label = f"plane {number + 1} ({name})"
        normal, offset = plane[1:4], plane[4]
        if (abs(np.linalg.norm(normal) - 1) > tolerance
                or np.abs(plane[[0, 5, 6, 7]]).max() > tolerance):
            problems.append(f"{label} is not a plane n + E_ d with a unit normal")
            continue
        centre = float(normal @ hw.CUBE_CENTRE - offset)
        axis = int(np.argmax(np.abs(normal)))
        off = abs(abs(centre) - hw.CUBE_HALF_SIDE)
        if np.abs(np.abs(normal) - np.eye(3)[axis]).max() > tolerance or off > tolerance:
            problems.append(f"{label} is not a face of the cube (the centre is "
                            f"{1e3 * centre:+.3f} mm from it, a face is at 25 mm)")
            continue
        face = (axis, float(np.sign(normal[axis]) * np.sign(centre)))
        if face in faces:
            problems.append(f"{label} repeats a face")
        faces.add(face)
        if centre < 0:
            problems.append(f"{label}: its normal points out of the cube (the cube's "
                            f"centre is at {1e3 * centre:+.1f} mm from it, inside is "
                            f"positive)")
    if problems:
        return False, "; ".join(problems)
    if len(faces) != 6:
        return False, "the six planes do not cover the cube's six faces"
    return True, "six faces of the cube, every normal inward (the centre is +25.0 mm from each)"


def unit_rows(W, w):
    rows = np.column_stack([W, w])
    return rows / np.linalg.norm(rows, axis=1, keepdims=True)


def compare_rows(found, own, own_labels):
    """Why the rows ``found`` (W, w) are not ``own`` (W, w) up to row order and
    positive scaling, or None."""
    W, w = found
    if W.size == 0 and w.size == 0:
        return "no constraint rows at all (W is empty): the VFI is missing"
    if W.ndim == 1:
        W = W[None, :]
    w = w.ravel()
    if W.ndim != 2 or W.shape[1] != 6 or len(w) != len(W):
        return (f"W has shape {W.shape} and w {len(w)} entries: W must be "
                f"(rows, 6) and w hold one entry per row")
    why = not_finite(np.column_stack([W, w]) if len(W) else W, "W or w")
    if why:
        return why
    # A row 0 qdot <= (w >= 0) allows everything: it does not change the set.
    keep = ~((np.abs(W).max(axis=1) == 0) & (w >= 0))
    if (np.abs(W).max(axis=1) == 0).any() and not keep.all():
        W, w = W[keep], w[keep]
    if not len(W):
        return "no constraint rows at all (W is empty): the VFI is missing"
    if (np.abs(W).max(axis=1) == 0).any():
        return "a row 0 qdot <= w with w < 0: no velocity satisfies it"
    theirs, ours = unit_rows(W, w), unit_rows(*own)
    tolerance = tolerances.ROW_TOLERANCE
    problems = []
    for label, row in zip(own_labels, ours):
        if np.abs(theirs - row).max(axis=1).min() > tolerance:
            if np.abs(theirs + row).max(axis=1).min() <= tolerance:
                problems.append(f"the row of {label} has its sign flipped (it asks the "
                                f"distance to shrink where it must not)")
            else:
                problems.append(f"the row of {label} is missing")
    extra = [k + 1 for k, row in enumerate(theirs)
             if np.abs(ours - row).max(axis=1).min() > tolerance
             and np.abs(ours + row).max(axis=1).min() > tolerance]
    if extra:
        problems.append(f"your row(s) {', '.join(map(str, extra))} are none of the VFI "
                        f"rows (each row scaled to unit length differs from the nearest "
                        f"by {min(np.abs(ours - theirs[k - 1]).max(axis=1).min() for k in extra):.2g}"
                        f", allowed {tolerance:g})")
    return "; ".join(problems) or None


def rows_found(part_run, call):
    values, why = part_run.value("rows")
    if why:
        return None, f"{call} failed: {why}"
    found = []
    for entry in values:
        try:
            found.append((array(entry["W"], "W"), array(entry["w"], "w")))
        except (ValueError, KeyError, TypeError) as error:
            return None, f"{call}: {error}"
    return found, None


def check_rows(part_run, inputs, own_rows, own_labels, call, what):
    found, why = rows_found(part_run, call)
    if why:
        return False, why
    for number, (q, rows) in enumerate(zip(inputs.row_configurations, found), start=1):
        why = compare_rows(rows, own_rows(q), own_labels)
        if why:
            return False, (f"{call} at the grader's configuration {number} of "
                           f"{len(found)} ({what}): {why}")
    return True, (f"the same rows as the grader's, up to order and positive scaling, at "
                  f"{len(found)} configurations ({what}; allowed difference "
                  f"{tolerances.ROW_TOLERANCE:g} per entry of a unit row)")


def check_plane_rows(plane_run, inputs):
    centre, half = inputs.row_cube
    faces = hw.cube_faces(centre, half)
    eta = inputs.row_vfi_gain
    return check_rows(
        plane_run, inputs,
        lambda q: hw.plane_rows(q, [(n, offset) for _, n, offset in faces], eta),
        [f"face {name}" for name, _, _ in faces],
        "plane_constraint(robot, planes, vfi_gain)",
        f"a cube centred at {metres(centre)} with half side {1e3 * half:.1f} mm, "
        f"eta_d = {eta:.3f}: -J_d qdot <= eta_d d per face")


def check_sphere_row(sphere_run, inputs):
    centre, radius = inputs.row_sphere
    eta = inputs.row_vfi_gain
    return check_rows(
        sphere_run, inputs, lambda q: hw.sphere_row(q, centre, radius, eta),
        ["the entry sphere (J_D qdot <= eta_d (D_safe - D), D the squared distance)"],
        "sphere_constraint(robot, vfi_gain, centre, radius)",
        f"a sphere at {metres(centre)} of radius {1e3 * radius:.2f} mm, eta_d = {eta:.3f}")


def end_point_report(tips, expected, what):
    errors = np.linalg.norm(tips[hw.SEGMENT_ENDS] - expected, axis=1)
    allowed = tolerances.END_POINT_TOLERANCE
    text = ", ".join(f"{1e3 * e:.3f}" for e in errors)
    verdict = (f"tip to {what} at the end of segments 1-4: {text} mm "
               f"(allowed {1e3 * allowed:g} mm)")
    late = [str(s + 1) for s, e in enumerate(errors) if e > allowed]
    if len(late) == 1:
        return False, f"segment {late[0]} misses: {verdict}"
    if late:
        return False, f"segments {', '.join(late)} miss: {verdict}"
    return True, verdict


def check_cube(plane_run, inputs):
    allowed = tolerances.CONSTRAINT_TOLERANCE

    def judge(q, targets):
        distances = hw.cube_distances(hw.shaft(q)[1])
        worst = float(distances.min())
        if worst >= -allowed:
            return True, (f"smallest signed distance to a face {1e3 * worst:+.4f} mm "
                          f"(allowed >= -{1e3 * allowed:g} mm)")
        sample, face = np.unravel_index(np.argmin(distances), distances.shape)
        return False, (f"the tip leaves the cube through face {hw.CUBE_FACE_NAMES[face]} "
                       f"by up to {-1e3 * worst:.3f} mm (at t = {hw.TAU * sample:.2f} s; "
                       f"allowed {1e3 * allowed:g} mm)")
    return both_runs(plane_run, inputs.plane_targets, judge)


def check_cube_ends(plane_run, inputs):
    low, high = hw.CUBE_CENTRE - hw.CUBE_HALF_SIDE, hw.CUBE_CENTRE + hw.CUBE_HALF_SIDE
    return both_runs(plane_run, inputs.plane_targets, lambda q, targets: end_point_report(
        hw.shaft(q)[1], np.clip(targets, low, high), "the cube's nearest point"))


def check_sphere(sphere_run, inputs):
    allowed = tolerances.CONSTRAINT_TOLERANCE

    def judge(q, targets):
        flange, tip, direction = hw.shaft(q)
        distance = np.linalg.norm(np.cross(hw.SPHERE_CENTRE - tip, direction), axis=1)
        inside = np.flatnonzero(distance <= hw.SPHERE_RADIUS)
        if not len(inside):
            return False, (f"the shaft's line never comes within 5 mm of p2 (closest "
                           f"{1e3 * distance.min():.3f} mm)")
        entry = int(inside[0])
        beyond = float(distance[entry:].max() - hw.SPHERE_RADIUS)
        if beyond > allowed:
            at = entry + int(np.argmax(distance[entry:]))
            return False, (f"inside from t = {hw.TAU * entry:.2f} s, but the line then "
                           f"passes {1e3 * beyond:.3f} mm beyond 5 mm of p2 (at t = "
                           f"{hw.TAU * at:.2f} s; allowed {1e3 * allowed:g} mm)")
        # Where along the shaft the point nearest p2 lies: 0 at the flange, L at the tip.
        along = np.einsum("ij,ij->i", hw.SPHERE_CENTRE - flange, direction)[entry:]
        off = np.flatnonzero((along < 0) | (along > hw.SHAFT_LENGTH))
        if len(off):
            at = entry + int(off[0])
            side = "beyond the tip" if along[off[0]] > hw.SHAFT_LENGTH else "behind the flange"
            return False, (f"the line stays within 5 mm of p2, but at t = {hw.TAU * at:.2f} s "
                           f"the point of it nearest p2 is {side} ({1e3 * along[off[0]]:.1f} "
                           f"mm from the flange; the shaft is 0-200 mm): the physical "
                           f"shaft is not through the incision")
        return True, (f"inside from t = {hw.TAU * entry:.2f} s on, largest distance after "
                      f"that 5 mm {1e3 * beyond:+.4f} mm (allowed +{1e3 * allowed:g} mm); "
                      f"from then on the point nearest p2 stays {1e3 * along.min():.0f}-"
                      f"{1e3 * along.max():.0f} mm from the flange, on the shaft")
    return both_runs(sphere_run, inputs.sphere_targets, judge)


def check_sphere_targets(sphere_run, inputs):
    return both_runs(sphere_run, inputs.sphere_targets, lambda q, targets: end_point_report(
        hw.shaft(q)[1], targets, "the target"))


def check_figures(part_runs):
    problems, written = [], []
    least = tolerances.FIGURE_POINTS
    for part_run in part_runs:
        part = manifest.PARTS[part_run.kind]
        values, why = part_run.value("figures")
        if why:
            problems.append(f"{part.label}: python {part.script} --figures DIR "
                            f"failed: {why}")
            continue
        saved, files = values.get("saved", {}), values.get("files", {})
        for figure in part.figures:
            found = files.get(figure.name)
            if not found or not found.get("size"):
                problems.append(f"{part.label}: {figure.name} was not written")
                continue
            if not found.get("png"):
                problems.append(f"{part.label}: {figure.name} is not a PNG image")
                continue
            if figure.name not in saved:
                problems.append(f"{part.label}: {figure.name} was not written by "
                                f"matplotlib's savefig")
                continue
            curves = sum(1 for lines in saved[figure.name]
                         if any(points >= least and finite >= least and spread > 0
                                for points, finite, spread in lines))
            if curves < figure.curves:
                problems.append(
                    f"{part.label}: {figure.name} has {curves} plot(s) with a curve of "
                    f"one point per sample (at least {least} finite points, not all "
                    f"equal), it needs {figure.curves}"
                    + (" (one per plane)" if figure.curves == 6 else ""))
                continue
            written.append(f"{figure.name} ({curves} plot(s) with a full curve)")
    if problems:
        return False, "; ".join(problems)
    return True, "wrote " + ", ".join(written)


def check_smooth(part_runs):
    """Judged on the homework's targets by rubric.judge_smooth, with each
    part's own limit (homework_tolerances says why they differ)."""
    parts, problems = [], []
    limits = {"plane": tolerances.MAX_VELOCITY_STEP_CUBE,
              "sphere": tolerances.MAX_VELOCITY_STEP_SPHERE}
    for part_run in part_runs:
        label, limit = manifest.PARTS[part_run.kind].label, limits[part_run.kind]
        q, why = trajectory(part_run, "simulate", "the homework's targets")
        if why:
            problems.append(f"{label}: {why}")
            continue
        smooth, step, at, peak = rubric.judge_smooth(q, hw.TAU, hw.SEGMENT_ENDS, limit)
        allowed = f"(allowed {limit:g} rad/s; peak |u| {peak:.2f} rad/s)"
        if smooth:
            parts.append(f"{label}: largest step of u {step:.3f} rad/s {allowed}")
        else:
            problems.append(f"{label}: a joint velocity jumps by {step:.3f} rad/s in one "
                            f"step at t = {at:.2f} s, away from the target switches "
                            f"{allowed}")
    if problems:
        return False, "; ".join(problems)
    return True, "; ".join(parts)


def parameter_note(part_runs):
    """A note when the submission's DEFAULTS lie outside the stated ranges."""
    for part_run in part_runs:
        values, why = part_run.value("parameters")
        if why:
            continue
        ranges = (("gain eta", tolerances.GAIN_RANGE),
                  ("damping lambda^2", tolerances.DAMPING_RANGE),
                  ("VFI gain eta_d", tolerances.VFI_GAIN_RANGE))
        outside = [f"{name} {value:g} (stated range {low:g} to {high:g})"
                   for (name, (low, high)), value in zip(ranges, values)
                   if not low <= value <= high]
        if outside:
            return ("your parameters (DEFAULTS) are outside the ranges the homework "
                    "states, within which a correct solution passes: " + ", ".join(outside))
        return None
    return None


# ------------------------------------------------------------- grading --

def all_failed(reason):
    return [{"number": number, "key": key, "criterion": description, "passed": False,
             "reason": printable(reason)} for number, key, description in CRITERIA]


def grade(path, time_limit=DEFAULT_TIME_LIMIT, jobs=DEFAULT_JOBS, sandboxed=True,
          seed=None, slots=None):
    """Grade one submission (folder or zip); returns the report as a dict.

    :param time_limit: wall-clock limit of each run [s].
    :param jobs: how many of the three runs go at the same time.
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
    inputs = draw_inputs(seed)
    report = {"submission": printable(path), "sandboxed": sandboxed,
              "warnings": [] if sandboxed else [sandbox.NO_SANDBOX_WARNING],
              "notes": [], "inputs": inputs.summary(), "runs": {}}
    report["notes"].append(
        "the grader's own targets: part 1 " + ", ".join(map(metres, inputs.plane_targets))
        + "; part 2 " + ", ".join(map(metres, inputs.sphere_targets)))
    slots = slots or threading.BoundedSemaphore(jobs)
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
        box = sandbox.Sandbox(enabled=sandboxed)
        asked = requests(inputs)

        def one(kind):
            copy = scratch / kind / "submission"
            shutil.copytree(intake.folder, copy)     # a fresh copy for each run
            with slots:
                outcome = box.run(asked[kind], copy, scratch / kind / "run", time_limit)
            return Run(kind, outcome, box.limits, time_limit,
                       None if sandboxed else str(copy))

        with ThreadPoolExecutor(max_workers=min(jobs, len(KINDS))) as pool:
            runs = dict(zip(KINDS, pool.map(one, KINDS)))
        report["runs"] = {kind: run.summary() for kind, run in runs.items()}
        note = parameter_note([runs["plane"], runs["sphere"]])
        if note:
            report["notes"].append(note)
        parts = [runs["plane"], runs["sphere"]]
        checks = {
            "model": lambda: check_model(runs["model"], inputs),
            "planes": lambda: check_planes(runs["plane"]),
            "plane_rows": lambda: check_plane_rows(runs["plane"], inputs),
            "cube": lambda: check_cube(runs["plane"], inputs),
            "cube_ends": lambda: check_cube_ends(runs["plane"], inputs),
            "sphere_row": lambda: check_sphere_row(runs["sphere"], inputs),
            "sphere": lambda: check_sphere(runs["sphere"], inputs),
            "sphere_targets": lambda: check_sphere_targets(runs["sphere"], inputs),
            "figures": lambda: check_figures(parts),
            "smooth": lambda: check_smooth(parts),
        }
        criteria = []
        for number, key, description in CRITERIA:
            try:
                passed, reason = checks[key]()
            except Exception as error:  # noqa: BLE001 - the grader must not crash
                passed, reason = False, (
                    f"the grader could not check this ({type(error).__name__}: "
                    f"{error}); please report it with the submission")
                report.setdefault("grader_errors", []).append(traceback.format_exc())
            if missing and not passed:
                reason += f" [missing files: {', '.join(missing)}]"
            criteria.append({"number": number, "key": key, "criterion": description,
                             "passed": bool(passed), "reason": printable(reason)})
        report["criteria"] = criteria
    return finish(report)


def finish(report):
    report["passed"] = sum(c["passed"] for c in report["criteria"])
    report["total"] = len(report["criteria"])
    return report


def grader_failure(path, error):
    """The report of a submission the grader itself failed on."""
    report = {"submission": printable(path), "warnings": [], "notes": [],
              "criteria": all_failed(f"the grader failed on this submission "
                                     f"({type(error).__name__}: {error}); please report "
                                     f"it with the submission"),
              "grader_errors": [traceback.format_exc()]}
    return finish(report)


def format_report(report):
    lines = [f"DQ8 homework: {report['submission']}"]
    lines += [printable(text) for text in report.get("warnings", [])]
    lines += [f"note: {printable(text)}" for text in report.get("notes", [])]
    for c in report["criteria"]:
        lines.append(f"{'PASS' if c['passed'] else 'FAIL'}  {c['number']:>2} "
                     f"{c['key']:<15}{printable(c['reason'])}")
    lines.append(f"{report['passed']}/{report['total']} criteria passed")
    if "inputs" in report:
        lines.append(f"(the grader's own inputs were drawn with --seed {report['inputs']['seed']})")
    return "\n".join(lines)


def write_report(report, out, name):
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps(report, indent=2))
    (out / f"{name}.txt").write_text(format_report(report) + "\n")


def write_summary(rows, out):
    """``rows``: (entry, report or None) in the class's order."""
    keys = [key for _, key, _ in CRITERIA]
    with open(out / "summary.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["submission", "entry", "passed", "total"] + keys + ["skipped"])
        for entry, report in rows:
            if report is None:
                writer.writerow([entry.name, entry.path.name, "", ""] + [""] * len(keys)
                                + [entry.skipped])
            else:
                writer.writerow([entry.name, entry.path.name, report["passed"],
                                 report["total"]]
                                + ["PASS" if c["passed"] else "FAIL"
                                   for c in report["criteria"]] + [""])
    summary = {}
    for entry, report in rows:
        summary[entry.name] = ({"entry": entry.path.name, "skipped": entry.skipped}
                               if report is None else
                               {"entry": entry.path.name, "passed": report["passed"],
                                "total": report["total"],
                                "criteria": {c["key"]: c["passed"] for c in report["criteria"]}})
    (out / "summary.json").write_text(json.dumps(summary, indent=2))


def grade_class(folder, out, time_limit, jobs, sandboxed, seed=None):
    """Grade every entry of a class folder, ``jobs`` runs at a time; reports
    are printed as they are done, and every entry is in the summary."""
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
            grade_class(args.each, args.out, args.time_limit, args.jobs, sandboxed,
                        args.seed)
        else:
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
