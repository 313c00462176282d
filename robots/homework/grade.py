"""Grade DQ8 homework submissions: ``python -m robots.homework.grade FOLDER``.

A submission is a folder in the starter's layout (``python -m
robots.homework.starter``, the files of ``manifest.FILES``), or a zip of it.
``--each FOLDER`` grades every subfolder (or zip) of FOLDER, one student
each, ``--jobs`` runs at a time. The report prints one line per criterion,
PASS or FAIL with the reason; ``--out`` (default ``_build/grades``) receives
one JSON and one text report per submission and, with ``--each``,
``summary.csv`` and ``summary.json``.

How a submission is graded:

1. It is taken in (``submissions.py``): copied fresh, without links,
   bytecode or tool folders, a zip checked before it is extracted.
2. The grader draws inputs the submission cannot know (``draw_inputs``):
   configurations for the model, four targets for each part, and a cube, a
   sphere, a VFI gain and configurations for the constraint checks.
3. Three runs of ``runner.py``, each in its own sandbox (``sandbox.py``)
   with a time limit, which answer the grader's calls over two pipes
   (:class:`Conversation`): the model at the grader's configurations; for
   each part its parameters, its constraint rows at the grader's
   configurations (and part 1's planes), then one call per step of the
   grader's own control loop (:func:`integrate`: the student's pose,
   Jacobian and rows at q, the grader's QP and q_{k+1} = q_k + tau u), on
   the homework's targets and on the grader's, and last its script with
   ``--figures DIR``. The grader's inputs are arguments of these calls and
   nothing else; every answer is validated before it is used.
4. Everything is judged here from the grader's own runs, with its own
   kinematics (``geometry.py``); the figures' curves are compared with what
   the grader computes for the same run. Nothing the submission's process
   says about a trajectory is believed. Every threshold comes from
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
import textwrap
import threading
import traceback
import unicodedata
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import geometry as hw
from . import manifest, rubric, sandbox, submissions
from .runner import FONT_LIST as FONT_LIST_NAME

#: Wall-clock limit of each of the three runs [s]: a guard against a run that
#: never ends; the reference needs a few seconds alone, a minute on a loaded
#: machine (each step of the grader's loop is a call to the run).
DEFAULT_TIME_LIMIT = 300.0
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


def _run_with_conversation(box, kind, submission, folder, time_limit, talk, **request):
    """``box.run`` of a run of ``kind`` with a :class:`Conversation`: the
    grader's side, ``talk(conversation)``, makes its calls while the run goes
    on, and the run sees EOF once it returns. Returns (outcome, conversation)."""
    conversation = Conversation()

    def converse():
        try:
            talk(conversation)
        finally:
            conversation.close()

    fds = conversation.runner_fds()
    try:
        outcome = box.run(dict(kind=kind, **request, **fds), submission, folder, time_limit,
                          pass_fds=tuple(fds.values()), talk=converse)
    finally:
        conversation.close()
    return outcome, conversation


def sandboxed_run(box, kind, submission, folder, time_limit, inputs, errors=None,
                  submission_path=None):
    """One run of ``kind`` ("model", "plane", "sphere") on ``submission`` in
    ``box`` (a ``sandbox.Sandbox``), the grader's calls made while it runs;
    returns the :class:`Run`. ``errors`` receives the grader's own tracebacks."""
    results = {}
    errors = [] if errors is None else errors

    def talk(conversation):
        try:
            if kind == "model":
                talk_model(conversation, results, inputs)
            else:
                talk_part(kind, conversation, results, inputs)
        except Exception as error:  # noqa: BLE001 - the grader's own bug
            errors.append(traceback.format_exc())
            conversation.runner_error = (f"the grader's side failed: "
                                         f"{type(error).__name__}: {error}")

    fonts = font_list(box, time_limit)
    outcome, conversation = _run_with_conversation(box, kind, submission, folder, time_limit,
                                                   talk, font_list=fonts)
    return Run(kind, outcome, box.limits, time_limit, results, conversation, submission_path)


#: isolation mode -> matplotlib's font list as a run of that mode sees the
#: fonts, built once per process by a run of its own and given to every run
#: (runner.seed_font_list): each run scanned the fonts again otherwise, 4.5 s
#: of its time limit here (Gradescope's half a CPU: twice that).
_font_lists, _font_lock = {}, threading.Lock()


def font_list(box, time_limit):
    """The font list for the runs of ``box``, or None (each run builds its own)."""
    with _font_lock:
        if box.mode not in _font_lists:
            with tempfile.TemporaryDirectory(prefix="dq8-grade-fonts-") as folder:
                _font_lists[box.mode] = _built_font_list(box, Path(folder), time_limit)
        return _font_lists[box.mode]


def _is_font_list(found):
    """A font list as runner.built_font_list gives it: matplotlib's file name
    for it (nothing else: the runner writes it under that name) and its text."""
    return isinstance(found, dict) and isinstance(found.get("name"), str) \
        and FONT_LIST_NAME.fullmatch(found["name"]) is not None \
        and isinstance(found.get("text"), str)


def save_font_list(path, box, time_limit=DEFAULT_TIME_LIMIT):
    """Build the font list as the runs of ``box`` see the fonts and write it
    to ``path`` under its isolation mode (the Gradescope image does this
    once, at setup: autograder.py). Returns the mode, or None if no list
    could be built."""
    found = font_list(box, time_limit)
    if found is None:
        return None
    Path(path).write_text(json.dumps({box.mode: found}))
    return box.mode


def load_font_list(path, mode):
    """The font list saved at ``path`` for the isolation ``mode``, made the
    one the runs of that mode are given (no run of this process builds it
    again); False if there is none for that mode (no file, or a machine that
    isolated otherwise at setup)."""
    try:
        found = json.loads(Path(path).read_text()).get(mode)
    except (OSError, ValueError, AttributeError):
        return False
    if not _is_font_list(found):
        return False
    with _font_lock:
        _font_lists[mode] = found
    return True


def _built_font_list(box, folder, time_limit):
    (folder / "submission").mkdir()
    _, conversation = _run_with_conversation(box, "fonts", folder / "submission", folder / "run",
                                             time_limit, lambda conversation: conversation.open())
    found = (conversation.first or {}).get("values")
    return found if _is_font_list(found) else None


def public_inputs():
    """The self-check's inputs: the homework's own targets, cube and sphere
    where the grader draws its own (the rest from a fixed seed)."""
    inputs = draw_inputs(0)
    inputs.plane_targets = hw.PLANE_TARGETS.copy()
    inputs.sphere_targets = hw.SPHERE_TARGETS.copy()
    inputs.row_cube = (hw.CUBE_CENTRE.copy(), hw.CUBE_HALF_SIDE)
    inputs.row_sphere = (hw.SPHERE_CENTRE.copy(), hw.SPHERE_RADIUS)
    inputs.row_vfi_gain = 5.0
    return inputs


def row_shapes(inputs):
    """The grader's own cube and sphere for the row checks, as call arguments."""
    faces = hw.cube_faces(*inputs.row_cube)
    return {"plane": {"planes": [(name, n.tolist(), offset) for name, n, offset in faces],
                      "vfi_gain": inputs.row_vfi_gain},
            "sphere": {"centre": inputs.row_sphere[0].tolist(),
                       "radius": inputs.row_sphere[1], "vfi_gain": inputs.row_vfi_gain}}


def homework_shape(kind, vfi_gain):
    """The homework's own cube or sphere (the statement's), with the
    student's VFI gain: what the grader's control loop is constrained by."""
    if kind == "plane":
        return {"planes": [(name, n.tolist(), offset) for name, n, offset in
                           hw.cube_faces(hw.CUBE_CENTRE, hw.CUBE_HALF_SIDE)],
                "vfi_gain": vfi_gain}
    return {"centre": hw.SPHERE_CENTRE.tolist(), "radius": hw.SPHERE_RADIUS,
            "vfi_gain": vfi_gain}


# ------------------------------------------------------------- the runs --

SIGNALS = {signal.SIGXCPU: "cpu", signal.SIGXFSZ: "file_size"}
#: The longest answer the grader reads [bytes] (the figures' curves are the
#: largest, about 1 MB); a longer line is not an answer.
MAX_ANSWER = 16 << 20
#: The most constraint rows an answer may hold (the homework needs 6 or 1).
MAX_ROWS = 64


class Invalid(ValueError):
    """An answer of the submission that the grader cannot use: why."""


def failure_record(text):
    return {"ok": False, "values": None, "error": {"error": text, "where": None,
                                                   "limit": None}}


class Conversation:
    """The grader's ends of the two pipes to one run's runner: calls out,
    answers in, one JSON line each. An answer is the line that carries the
    call's number; any other line (written by the submission to the pipe
    behind the runner's back) is counted as a stray and never used."""

    def __init__(self):
        self.calls_read, self.calls_write = os.pipe()
        self.answers_read, self.answers_write = os.pipe()
        self.number, self.strays, self.runner_error = 0, 0, None
        #: the call whose answer is awaited ("start": the runner's first
        #: line), None when none is: what a time limit interrupted
        self.awaited = "start"
        self.first = None       #: the runner's first line ("ready")
        self.ended = False      #: the answers' pipe has closed: the run is over
        self.calls = self.answers = None
        self.closed = False

    def runner_fds(self):
        return {"calls_fd": self.calls_read, "answers_fd": self.answers_write}

    def open(self):
        """Once the runner has started: close its ends here (so that its end
        is seen as EOF), and wait for its first line."""
        self._close_runner_ends()
        self.calls = os.fdopen(self.calls_write, "wb", buffering=0)
        self.answers = os.fdopen(self.answers_read, "rb")
        self.first = self.receive(0)
        started = self.first is not None
        self.awaited = None if started else "start"
        return started

    def _close_runner_ends(self):
        for fd in (self.calls_read, self.answers_write):
            try:
                os.close(fd)
            except OSError:
                pass        # closed already
        self.calls_read = self.answers_write = -1

    def close(self):
        if self.closed:
            return
        self.closed = True
        self._close_runner_ends()
        if self.calls is None:       # never opened: the run did not start
            for fd in (self.calls_write, self.answers_read):
                os.close(fd)
        for handle in (self.calls, self.answers):
            if handle is not None:
                try:
                    handle.close()
                except OSError:
                    pass

    def receive(self, number):
        """The answer numbered ``number``, or None when the run has ended."""
        record = self._receive(number)
        if record is None:
            self.ended = True
        return record

    def _receive(self, number):
        while True:
            try:
                line = self.answers.readline(MAX_ANSWER + 1)
            except OSError:
                return None
            if not line:
                return None
            if len(line) > MAX_ANSWER:
                while line and not line.endswith(b"\n"):      # the rest of it
                    line = self.answers.readline(MAX_ANSWER)
                return failure_record(f"its answer was longer than "
                                      f"{MAX_ANSWER >> 20} MiB (the grader reads no more)")
            try:
                record = json.loads(line)
            except ValueError:
                record = None
            if (isinstance(record, dict) and record.get("id") == -1
                    and isinstance(record.get("error"), dict)):
                self.runner_error = str(record["error"].get("error"))
                return None
            if (not isinstance(record, dict) or record.get("id") != number
                    or not isinstance(record.get("ok"), bool)
                    or not (record["ok"] or isinstance(record.get("error"), dict))):
                self.strays += 1
                continue
            return record

    def call(self, name, **args):
        """The runner's answer to ``name(**args)``, or None if the run ended."""
        if self.ended:          # the run is over: nothing answers, nothing to ask
            return None
        self.number += 1
        self.awaited = name
        line = json.dumps({"id": self.number, "call": name, "args": args}) + "\n"
        try:
            self.calls.write(line.encode())
        except OSError:         # BrokenPipeError: the run has ended
            self.ended = True
            return None
        record = self.receive(self.number)
        if record is not None:
            self.awaited = None
        return record


def numbers(values, shape, what):
    """``values`` as a finite float array of ``shape`` (None: any length
    there), or Invalid saying what is wrong."""
    try:
        found = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise Invalid(f"{what} is not an array of numbers") from None
    if found.ndim != len(shape) or any(want is not None and got != want
                                       for got, want in zip(found.shape, shape)):
        expected = "(" + ", ".join("n" if want is None else str(want) for want in shape) + ")"
        raise Invalid(f"{what} has shape {found.shape}, expected {expected}")
    bad = ~np.isfinite(found)
    if bad.any():
        raise Invalid(f"{what} holds NaN or infinite values ({int(bad.sum())} of {bad.size})")
    return found


def step_answer(values):
    """(x, J, W, w) of a step's answer, validated, or Invalid."""
    if not isinstance(values, dict):
        raise Invalid("the answer is not the runner's (x, J, W, w)")
    x = numbers(values.get("x"), (8,), "fkm(q)")
    J = numbers(values.get("J"), (8, 6), "pose_jacobian(q)")
    W = np.asarray(values.get("W") if values.get("W") is not None else [], dtype=object)
    if W.size == 0:
        W = np.zeros((0, 6))
    elif W.ndim == 1:
        W = numbers([values["W"]], (1, 6), "the constraint's W")
    else:
        W = numbers(values["W"], (None, 6), "the constraint's W")
    if len(W) > MAX_ROWS:
        raise Invalid(f"the constraint's W has {len(W)} rows (at most {MAX_ROWS})")
    w = numbers(np.ravel(values.get("w") if values.get("w") is not None else []),
                (len(W),), "the constraint's w (one entry per row of W)")
    return x, J, W, w


def hamilton(a, left=True):
    """The 4x4 matrix of the quaternion product by ``a``: ``a b`` (left) or
    ``b a`` (not left) is that matrix times ``b``."""
    w, x, y, z = a
    if left:
        return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]])


CONJUGATE = np.diag([1.0, -1.0, -1.0, -1.0])


def translation_and_jacobian(x, J):
    """The translation t = 2 D(x) P(x)* of a pose (8 coefficients) and its
    Jacobian (4x6) from the pose's Jacobian J (8x6): DQ_Kinematics'
    translation_jacobian, in plain numpy (a step calls it, and it is the
    grader's own arithmetic)."""
    primary, dual = x[:4], x[4:]
    t = 2.0 * hamilton(dual) @ (CONJUGATE @ primary)
    Jt = 2.0 * (hamilton(CONJUGATE @ primary, left=False) @ J[4:]
                + hamilton(dual) @ CONJUGATE @ J[:4])
    return t, Jt


def control_signal(x, J, W, w, target, parameters):
    """The grader's own step of the homework's controller: the translation
    QP min |J_t u + eta (t - t_d)|^2 + lambda^2 |u|^2 subject to W u <= w,
    as DQ_ClassicQPController poses it, solved with quadprog."""
    import quadprog

    gain, damping, _ = parameters
    t, Jt = translation_and_jacobian(x, J)
    error = t - np.r_[0.0, target]
    H = Jt.T @ Jt + damping * np.eye(6)
    f = gain * Jt.T @ error
    try:
        if not len(W):          # no rows: quadprog takes no empty constraint
            return quadprog.solve_qp(H, -f)[0]
        return quadprog.solve_qp(H, -f, -W.T, -w)[0]
    except ValueError as error:
        raise Invalid(f"the QP with these rows has no solution (quadprog: {error})") from None


def integrate(conversation, runs, parameters):
    """The grader's own runs of the task, side by side, one per list of
    targets in ``runs``: q(0) the homework's, then q_{k+1} = q_k + tau u_k,
    u_k from :func:`control_signal` with the student's pose, Jacobian and
    rows at q_k (one call a step for all the runs still going). A record
    {ok, values: q, error} per run; None if the run ended on the way (the
    Run says why) or its answers were tampered with (``TAMPERED``)."""
    samples = [[hw.INITIAL_Q.copy()] for _ in runs]
    records = [None] * len(runs)
    for k in range(len(hw.SEGMENT_ENDS) * hw.STEPS_PER_TARGET):
        going = [n for n, record in enumerate(records) if record is None]
        if not going:
            break
        before = conversation.strays
        answer = conversation.call("steps", configurations=[samples[n][-1].tolist()
                                                            for n in going])
        if answer is None:
            return [record for record in records]
        if conversation.strays > before:
            return [record or failure_record(TAMPERED) for record in records]
        when = f"at t = {hw.TAU * k:.2f} s"
        values = answer.get("values") if answer["ok"] else None
        if not isinstance(values, list) or len(values) != len(going):
            error = answer.get("error") or {"error": "the answer is not the runner's"}
            for n in going:
                records[n] = {"ok": False, "values": None, "error": error}
            break
        for n, one in zip(going, values):
            target = runs[n][k // hw.STEPS_PER_TARGET]
            if isinstance(one, dict) and isinstance(one.get("error"), dict):
                error = dict(one["error"], error=f"{when}: {one['error'].get('error')}")
                records[n] = {"ok": False, "values": None, "error": error}
                continue
            try:
                u = control_signal(*step_answer(one.get("values") if isinstance(one, dict)
                                                else None), target, parameters)
            except Invalid as why:
                records[n] = failure_record(f"{when}: {why}")
                continue
            samples[n].append(samples[n][-1] + hw.TAU * u)
    return [record or {"ok": True, "values": np.array(q), "error": None}
            for record, q in zip(records, samples)]


def parameters_of(record):
    """The student's (gain, damping, VFI gain), validated, or Invalid."""
    gain, damping, vfi_gain = numbers(record["values"], (3,), "DEFAULTS")
    if not (gain > 0 and damping > 0 and vfi_gain > 0):
        raise Invalid(f"DEFAULTS must hold three numbers > 0 (gain {gain:g}, damping "
                      f"{damping:g}, VFI gain {vfi_gain:g}): the QP needs them")
    return gain, damping, vfi_gain


def talk_model(conversation, results, inputs):
    """The calls of the model's run: its kinematics at the grader's configurations."""
    if not conversation.open():
        return
    for name, args in (("import", {}), ("kinematics", {}),
                       ("fkm", {"configurations": inputs.model_configurations.tolist()}),
                       ("frames", {"configurations": inputs.model_configurations.tolist()})):
        record = conversation.call(name, **args)
        if record is None:
            return
        results[name] = record
        if not record["ok"] and name in ("import", "kinematics"):
            break
    conversation.call("end")


def talk_part(kind, conversation, results, inputs):
    """The calls of a part's run: its parameters, its rows at the grader's
    configurations, the grader's own two runs of the task (on the homework's
    targets and on the grader's), and its script for the figures."""
    if not conversation.open():
        return

    def ask(name, **args):
        before = conversation.strays
        record = conversation.call(name, **args)
        if record is not None and conversation.strays > before:
            record = failure_record(TAMPERED)
        if record is not None:
            results[name] = record
        return record

    record = ask("import")
    if record is None or not record["ok"]:
        return conversation.call("end")
    record = ask("parameters")
    parameters = None
    if record is not None and record["ok"]:
        try:
            parameters = parameters_of(record)
        except Invalid as why:
            results["parameters"] = failure_record(str(why))
    if kind == "plane":
        ask("planes")
    ask("rows", robot={"dh": [list(row) for row in hw.DH_TABLE], "shaft": hw.SHAFT_LENGTH},
        configurations=inputs.row_configurations.tolist(), **row_shapes(inputs)[kind])
    if parameters is None:
        why = results.get("parameters", failure_record("no DEFAULTS"))["error"]["error"]
        for name in ("simulate", "hidden"):
            results[name] = failure_record(f"not run: {why}")
    elif ask("loop", **homework_shape(kind, parameters[2])) is not None:
        if not results["loop"]["ok"]:
            for name in ("simulate", "hidden"):
                results[name] = results["loop"]
        else:
            homework = hw.PLANE_TARGETS if kind == "plane" else hw.SPHERE_TARGETS
            hidden = inputs.plane_targets if kind == "plane" else inputs.sphere_targets
            found = integrate(conversation, [homework, hidden], parameters)
            for name, record in zip(("simulate", "hidden"), found):
                if record is not None:
                    results[name] = record
            if None in found:
                return
    ask("figures")
    conversation.call("end")


#: Where a run was when its time was up: the call whose answer the grader awaited.
AWAITED = {"start": "before its runner started",
           "import": "while its files were imported",
           "parameters": "while DEFAULTS was read",
           "planes": "in cube_planes()",
           "rows": "while its rows were computed at the grader's configurations",
           "loop": "while its control loop was set up",
           "kinematics": "in VS050RobotDH.kinematics()",
           "fkm": "in fkm at the grader's configurations",
           "frames": "in the frames at the grader's configurations",
           "steps": "in a step of the control loop",
           "figures": "while its script drew the figures",
           "end": "after it was asked to end (something of it went on)"}

TAMPERED = ("its answers were written to by something other than the grader's "
            "runner (lines that answer no call): this run is not graded")


class Run:
    """One sandboxed run, read: the answers the grader used and its own
    runs of the task, and why the run stopped if it did."""

    def __init__(self, kind, outcome, limits, time_limit, results, conversation,
                 submission_path=None):
        self.kind, self.outcome, self.limits = kind, outcome, limits
        self.time_limit = time_limit
        self.steps, self.problem = results, None
        self.strays = conversation.strays
        self.awaited = conversation.awaited
        self._replace = submission_path
        if outcome.start_error:
            self.problem = outcome.start_error
        elif conversation.runner_error:
            self.problem = (f"the grader's runner failed "
                            f"({last_line(conversation.runner_error)}); "
                            f"please report it with the submission")

    def text(self, text):
        """Text from the run, without the no-sandbox scratch path of the copy."""
        if self._replace:
            text = text.replace(self._replace, sandbox.SUBMISSION)
        return text
    def stopped(self):
        """Why the run ended before a step it did not record."""
        outcome = self.outcome
        if outcome.stopped_at:       # a budget of the sandbox's (sandbox.Budget)
            return f"the run was stopped at {self.limits.words(outcome.stopped_at)}"
        if outcome.timed_out:
            where = f" {AWAITED.get(self.awaited, self.awaited)}" if self.awaited else ""
            why = (f"the run was stopped at the time limit of {self.time_limit:g} s{where} "
                   f"(an endless loop, or a run far slower than the task needs)")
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

    #: Set on a part's run when the model failed: {error text: what to say}.
    model_failure = None

    @property
    def label(self):
        return "the model" if self.kind == "model" else manifest.PARTS[self.kind].label

    def import_failure(self):
        """Why importing this run's files failed (said once, in a note), or None."""
        imported = self.steps.get("import")
        if self.problem or imported is None or imported.get("ok"):
            return None
        return self.failure(imported)

    def value(self, step):
        """(values, None) if ``step`` worked, else (None, why)."""
        if self.problem:
            return None, self.problem
        if self.import_failure() and step != "import":
            return None, f"not run: importing {self.label}'s files failed (see the note above)"
        record = self.steps.get(step)
        if record is None:
            return None, self.stopped()
        if not record.get("ok"):
            text = str((record.get("error") or {}).get("error", ""))
            if self.model_failure and self.model_failure in text:
                return None, ("not run: VS050RobotDH.kinematics() failed (see criterion "
                              "1)")
            return None, self.failure(record)
        return record.get("values"), None

    def failure(self, record):
        error = record.get("error") or {}
        text = self.text(str(error.get("error", "it failed")))
        if error.get("where"):
            text += f" (at {self.text(str(error['where']))})"
        limit = error.get("limit")
        if limit in ("memory", "file_size", "processes", "disk"):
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
    """(q, None): the grader's own run of the task (``step``: "simulate" on
    the homework's targets, "hidden" on the grader's), else (None, why)."""
    values, why = part_run.value(step)
    if why and why.startswith("not run:"):
        return None, why
    if why:
        return None, f"the grader's run on {label} failed: {why}"
    return values, None


def expected_ends(kind, targets):
    """Where each segment should end: the cube's point nearest the target
    (part 1), the target itself (part 2)."""
    if kind == "plane":
        return np.clip(targets, hw.CUBE_CENTRE - hw.CUBE_HALF_SIDE,
                       hw.CUBE_CENTRE + hw.CUBE_HALF_SIDE)
    return np.asarray(targets, dtype=float)


def approach_problem(kind, q, targets):
    """Why the run ``q`` does not approach its targets, or None."""
    tips = hw.shaft(q)[1]
    ends = expected_ends(kind, targets)
    starts = np.r_[0, hw.SEGMENT_ENDS[:-1]]
    for segment, (start, end, point) in enumerate(zip(starts, hw.SEGMENT_ENDS, ends)):
        before = np.linalg.norm(tips[start] - point)
        after = np.linalg.norm(tips[end] - point)
        if after > tolerances.END_POINT_TOLERANCE and after > tolerances.APPROACH_FRACTION * before:
            return (f"the tip does not approach its targets (segment {segment + 1} starts "
                    f"{1e3 * before:.1f} mm and ends {1e3 * after:.1f} mm from where it "
                    f"should end), so nothing about its motion is judged")
    return None


def homework_run(part_run):
    """The grader's run of a part on the homework's own targets: (q, None),
    or (q or None, why) when it failed or does not approach its targets."""
    q, why = trajectory(part_run, "simulate", "the homework's targets")
    homework = hw.PLANE_TARGETS if part_run.kind == "plane" else hw.SPHERE_TARGETS
    return q, why or approach_problem(part_run.kind, q, homework)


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
        why = approach_problem(part_run.kind, q, targets)
        if passed and why:      # its own failure says more, when it has one
            passed, text = False, why
        verdicts.append((passed, f"{label}: {text}"))
    passed = all(ok for ok, _ in verdicts)
    # A failure first: it is what the reader needs; the same reason once.
    texts = [text for ok, text in sorted(verdicts, key=lambda v: v[0])]
    return passed, "; ".join(dict.fromkeys(texts))


def check_model(model_run, inputs):
    why = model_run.import_failure()
    if why:
        return False, f"importing robots.vs050 failed: {why}"
    values, why = model_run.value("kinematics")
    if why:
        return False, f"VS050RobotDH.kinematics() failed: {why}"
    if values != 6:
        return False, f"the model has {printable(values)} joints, the VS050 has 6"
    values, why = model_run.value("fkm")
    if why:
        return False, f"fkm(q) failed: {why}"
    count = len(inputs.model_configurations)
    try:
        tips = array(values, "fkm(q)")
    except ValueError as error:
        return False, str(error)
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
    try:
        frames = None if why else array(values, "raw_fkm(q, i)")
    except ValueError:
        frames = None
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
    if not (isinstance(values, dict) and isinstance(values.get("names"), list)):
        return False, "cube_planes() gave an answer that is not the runner's: not graded"
    names = [printable(name) for name in values["names"]]
    try:
        planes = array(values.get("planes"), "cube_planes()")
    except ValueError as error:
        return False, str(error)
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
    if not isinstance(values, list):
        return None, f"{call} gave an answer that is not the runner's: not graded"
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


UNITS = (1.0, 1e3)


def figure_signals(kind, q):
    """What the figures must show, as the grader computes it for its own run
    ``q`` on the homework's targets: {shows: [(name, signal per sample)]}."""
    flange, tips, direction = hw.shaft(q)
    targets = hw.PLANE_TARGETS if kind == "plane" else hw.SPHERE_TARGETS
    tracked = np.minimum(np.arange(len(q)) // hw.STEPS_PER_TARGET, len(targets) - 1)
    error = tips - targets[tracked]
    signals = {"task error": [(f"the task error's {axis} component", error[:, n])
                              for n, axis in enumerate("xyz")]
               + [("the task error's norm", np.linalg.norm(error, axis=1))]}
    if kind == "plane":
        signals["faces"] = [(f"face {name}", column) for name, column in
                            zip(hw.CUBE_FACE_NAMES, hw.cube_distances(tips).T)]
    else:
        distance = np.linalg.norm(np.cross(hw.SPHERE_CENTRE - tips, direction), axis=1)
        signals["shaft distance"] = [("the shaft's distance to the centre", distance),
                                     ("the shaft's distance to the sphere",
                                      distance - hw.SPHERE_RADIUS)]
    return signals


def shows(curve, signal):
    """Whether ``curve`` (y values, None for a gap) draws ``signal`` (one
    value per sample; a curve of one fewer point is compared to its start)."""
    y = np.array([np.nan if v is None else v for v in curve], dtype=float)
    if (len(y) < tolerances.FIGURE_POINTS or len(y) not in (len(signal), len(signal) - 1)
            or not np.isfinite(y).all()):
        return False
    for unit in UNITS:
        expected = unit * signal[:len(y)]
        allowed = tolerances.FIGURE_TOLERANCE * max(np.abs(expected).max(), 1e-6 * unit)
        if np.abs(y - expected).max() <= allowed:
            return True
    return False


def judge_figure(figure, axes, signals):
    """(passed, text) for one figure: its plots against the grader's signals."""
    wanted = signals[figure.shows]
    matched = []        # per axes, the signals one of its curves draws
    for curves in axes:
        found = {name for name, signal in wanted
                 if any(shows(curve, signal) for curve in curves if isinstance(curve, list))}
        if found:
            matched.append(found)
    shown = set().union(*matched) if matched else set()
    needs_all = figure.shows == "faces"
    if len(matched) >= figure.curves and (not needs_all or len(shown) == len(wanted)):
        return True, f"{figure.name} ({len(matched)} plot(s) showing {figure.what})"
    what = (f"{len(matched)} plot(s) draw {figure.what} as the grader computes it for "
            f"your parameters on the homework's targets, it needs {figure.curves}")
    if needs_all and len(shown) < len(wanted):
        what += " (one per face; not shown: " + ", ".join(
            name for name, _ in wanted if name not in shown) + ")"
    return False, (f"{figure.name}: {what} (a curve of one point per sample, within "
                   f"{tolerances.FIGURE_TOLERANCE:.0%} of its largest value, in m or mm; lines, "
                   f"steps or scatter points)")


def check_figures(part_runs):
    problems, written = [], []
    for part_run in part_runs:
        part = manifest.PARTS[part_run.kind]
        values, why = part_run.value("figures")
        if why:
            problems.append(f"{part.label}: " + (why if why.startswith("not run:") else
                            f"python {part.script} --figures DIR failed: {why}"))
            continue
        q, why = homework_run(part_run)
        if why:
            problems.append(f"{part.label}: the figures are not judged: {why}")
            continue
        signals = figure_signals(part_run.kind, q)
        saved = values.get("saved", {}) if isinstance(values, dict) else {}
        files = values.get("files", {}) if isinstance(values, dict) else {}
        for figure in part.figures:
            found = files.get(figure.name) if isinstance(files, dict) else None
            if not isinstance(found, dict) or not found.get("size"):
                problems.append(f"{part.label}: {figure.name} was not written")
                continue
            if not found.get("png"):
                problems.append(f"{part.label}: {figure.name} is not a PNG image")
                continue
            axes = saved.get(figure.name) if isinstance(saved, dict) else None
            if not isinstance(axes, list):
                problems.append(f"{part.label}: {figure.name} was not written by "
                                f"matplotlib's savefig")
                continue
            passed, text = judge_figure(figure, [a for a in axes if isinstance(a, list)],
                                        signals)
            (written if passed else problems).append(
                text if passed else f"{part.label}: {text}")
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
        q, why = homework_run(part_run)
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


# ------------------------------------------------------------- grading --

def all_failed(reason):
    return [{"number": number, "key": key, "criterion": description, "passed": False,
             "reason": printable(reason)} for number, key, description in CRITERIA]


#: How often Python's threads may take turns [s]. Each step of a run's loop
#: waits for an answer and then needs the interpreter at once; at Python's
#: 5 ms a step would wait for the other run's thread that long.
SWITCH_INTERVAL = 1e-4


def grade(path, time_limit=DEFAULT_TIME_LIMIT, jobs=DEFAULT_JOBS, sandboxed=True,
          seed=None, slots=None, inputs=None):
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
            for run in (runs["plane"], runs["sphere"]):
                run.model_failure = text or None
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


#: What the self-check's report says first.
SELF_CHECK = ("self-check (python check.py): the grader's judge on the homework's own "
              "targets, cube and sphere, without its sandbox; the grader also uses "
              "inputs of its own")


def self_check(folder):
    """The students' check: grade ``folder`` as the grader does, on the
    public inputs, unsandboxed; print the report. Exit status 0 if every
    criterion passed."""
    report = grade(folder, sandboxed=False, inputs=public_inputs())
    report["warnings"] = [SELF_CHECK]
    report["notes"] = [note for note in report["notes"]
                       if not note.startswith("the grader's own targets")]
    del report["inputs"]
    report["isolation"] = {"mode": "none",
                           "description": "none: the self-check runs your files as you would"}
    print(format_report(report))
    return 0 if report["passed"] == report["total"] else 1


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


#: The width of the printed report [columns].
REPORT_WIDTH = 100


def wrapped(head, text):
    """``head`` then ``text``, wrapped to REPORT_WIDTH, later lines indented
    under the text."""
    return textwrap.fill(printable(text), REPORT_WIDTH, initial_indent=head,
                         subsequent_indent=" " * len(head), break_on_hyphens=False)


def format_report(report):
    lines = [f"DQ8 homework: {report['submission']}"]
    lines += [wrapped("", text) for text in report.get("warnings", [])]
    lines += [wrapped("note: ", text) for text in report.get("notes", [])]
    for c in report["criteria"]:
        lines.append(wrapped(f"{'PASS' if c['passed'] else 'FAIL'}  {c['number']:>2} "
                             f"{c['key']:<15}", c["reason"]))
    if report.get("isolation"):
        lines.append(wrapped("isolation: ", report["isolation"]["description"]))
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
