"""What ``make starter`` writes for the students' self-check: ``check.py``
and the folder ``dq8_check/``.

The self-check ships data, not code. ``dq8_check/`` holds the grader's
judge modules as they are (:data:`JUDGE_MODULES`: none computes the
VS050's kinematics, a VFI row or a step of the control loop), the
self-check itself (``selfcheck.py``), the figure recording of the grader's
``runner.py`` (its functions copied by name, :data:`RECORDING`), the
homework's numbers, and :data:`DATA`: what the grader's own code
(``geometry.py``, ``loop.py``, ``criteria.py``) computes at the public
inputs below. The self-check runs the student's code at the same inputs and
judges it against these values.

The public inputs vary what the grader varies (the cube, the sphere, the
VFI gain, the targets, the figures' parameters), so that code which ignores
an argument fails here as it fails in the grader. Their parameters lie
outside the reference's ranges and each fails part 2's smoothness with the
reference: they are runs to compare with, not a choice of DEFAULTS handed
out. A's VFI gain is well below its gain, so that the VFI paces the motion
and a run without it shows in the figures.
"""
import ast
import json
from pathlib import Path

import numpy as np

from . import criteria, loop
from . import geometry as hw

HERE = Path(__file__).resolve().parent
#: The folder of the self-check in the starter.
FOLDER = "dq8_check"
#: The data file in it.
DATA = "public_inputs.json"
#: The grader's modules the self-check uses, copied as they are.
JUDGE_MODULES = ("manifest.py", "rubric.py", "rows.py", "figures.py", "report.py",
                 "dualquat.py", "selfcheck.py")
#: What the self-check takes from ``runner.py``: how a script's figures are
#: recorded, and how an exception of a submission is described. The rest of
#: the runner (the sandbox's side, and the grader's robot for the row
#: checks) does not ship.
RECORDING = ("limit_of", "describe", "curves_of", "saved_name", "saved_bytes", "sha256",
             "run_script")
RECORDING_IMPORTS = "import errno\nimport os\nimport runpy\nimport sys\nimport traceback\n" \
                    "from pathlib import Path\n"

#: The public inputs [m, rad, 1/s].
SEED = 8
MODEL_CONFIGURATIONS = 20
ROW_CONFIGURATIONS = 5
#: The figures' run (A) and the other run of the loop (B): (gain, damping, VFI gain).
PARAMETERS_A = (5.5, 0.003, 1.3)
PARAMETERS_B = (6.5, 0.002, 14.0)
#: Two VFI gains for the row checks.
ROW_GAINS = (3.7, 7.3)
#: The other public targets of each part (within the boxes the grader draws from).
OTHER_TARGETS = {
    "plane": [[0.56, 0.07, 0.13], [0.37, -0.09, 0.02], [0.47, 0.02, 0.10],
              [0.33, 0.12, -0.05]],
    "sphere": [[0.45, 0.0, 0.03], [0.475, 0.0, 0.045], [0.42, 0.0, 0.02],
               [0.485, 0.0, 0.012]],
}
#: A moved cube (centre, half side) and a moved sphere (centre, radius).
MOVED_CUBE = ((0.48, -0.02, 0.095), 0.032)
MOVED_SPHERE = ((0.462, -0.008, 0.21), 0.0065)

CHECK_PY = f'''"""Check your homework on public inputs: python check.py

It judges your files as the grader does, with the grader's judge and
numbers, on public inputs: the values the grader's own code gives there
are in {FOLDER}/{DATA}. The grader uses inputs of its own, drawn afresh for
each grading, and runs the motion in its own control loop: passing here
does not promise passing there. It runs your files in this Python, as you
would. You need not hand {FOLDER}/ in (the grader skips it).
"""
import os
import sys

os.environ.setdefault("MPLBACKEND", "Agg")    # no figure window

from {FOLDER}.selfcheck import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
'''
PACKAGE = (f'"""The DQ8 homework\'s self-check (python check.py): the grader\'s judge and '
           f'its values at public inputs ({DATA}); no solution."""\n')


def recording_module():
    """The figure recording of ``runner.py``: its functions of RECORDING,
    copied verbatim, as a module of their own."""
    source = (HERE / "runner.py").read_text()
    found = {node.name: ast.get_source_segment(source, node)
             for node in ast.parse(source).body if isinstance(node, ast.FunctionDef)}
    missing = [name for name in RECORDING if name not in found]
    if missing:
        raise ValueError(f"runner.py no longer defines {', '.join(missing)}")
    return ('"""How the grader records the figures a script saves, and describes an '
            'exception: these\nfunctions of robots/homework/runner.py, copied by make '
            'starter."""\n' + RECORDING_IMPORTS + "\n\n"
            + "\n\n\n".join(found[name] for name in RECORDING) + "\n")


def write(folder, tolerances_text):
    """Write check.py and ``dq8_check/`` into the starter ``folder``, with
    ``tolerances_text``, the numbers as the starter hands them out (without
    the reference-only regions)."""
    folder = Path(folder)
    (folder / "check.py").write_text(CHECK_PY)
    judge = folder / FOLDER
    judge.mkdir(parents=True, exist_ok=True)
    (judge / "__init__.py").write_text(PACKAGE)
    for name in JUDGE_MODULES:
        (judge / name).write_bytes((HERE / name).read_bytes())
    (judge / "runner.py").write_text(recording_module())
    (judge / "homework_tolerances.py").write_text(tolerances_text)
    (judge / DATA).write_text(json.dumps(public_values(), separators=(",", ":")) + "\n")


# ------------------------------------------------------------ the values --

def exact(array):
    return np.asarray(array, dtype=float).tolist()


def rounded(array):
    """A run's signal, to 7 significant digits (relative, so that a signal
    near zero keeps its shape): 0.05 um on the tip's 0.45 m, far finer than
    the 0.5 mm and 5 % it is compared to."""
    return [[float(f"{v:.7g}") for v in row] for row in np.asarray(array, dtype=float)]


def kinematics(configurations, frames=False):
    """The VS050's tip pose (3x4), translation Jacobian and joint axes at each
    configuration, and (``frames``) its six joint frames (3x4 each)."""
    values = {"configurations": exact(configurations), "tips": [], "jacobians": [],
              "axes": []}
    for q in configurations:
        _, _, jacobian, axes = hw.tip_jacobians(q)
        values["tips"].append(exact(hw.tip_pose(q)[:3]))
        values["jacobians"].append(exact(jacobian))
        values["axes"].append(exact(axes))
    if frames:
        values["frames"] = [[exact(frame[:3]) for frame in hw.joint_frames(q)]
                            for q in configurations]
    return values


def plane_shape(centre, half_side, vfi_gain):
    """A cube as the call arguments of plane_constraint, with what it is in words."""
    faces = hw.cube_faces(np.asarray(centre, dtype=float), half_side)
    return {"planes": [(name, n.tolist(), offset) for name, n, offset in faces],
            "vfi_gain": vfi_gain,
            "what": (f"a cube centred at {point(centre)} with half side "
                     f"{1e3 * half_side:.1f} mm, eta_d = {vfi_gain:g}")}


def sphere_shape(centre, radius, vfi_gain):
    """A sphere as the call arguments of sphere_constraint, with what it is in words."""
    return {"centre": list(centre), "radius": radius, "vfi_gain": vfi_gain,
            "what": (f"a sphere at {point(centre)} of radius {1e3 * radius:.2f} mm, "
                     f"eta_d = {vfi_gain:g}")}


def point(p):
    return "(" + ", ".join(f"{value:.3f}" for value in p) + ") m"


def call_shape(shape):
    """The call arguments of a shape, without its words."""
    return {key: value for key, value in shape.items() if key != "what"}


def row_cases(kind, configurations):
    """The rows at ``configurations`` for each public shape: the homework's
    with one gain (the case the self-check rescales to the student's own
    gain, as the grader's loop calls it), a moved one, and the homework's
    with another gain; with the rows of the natural mistakes that need the
    grader's kinematics to be named (``loop.mistaken_rows``)."""
    if kind == "plane":
        homework = (hw.CUBE_CENTRE.tolist(), hw.CUBE_HALF_SIDE)
        moved, make = MOVED_CUBE, plane_shape
    else:
        homework = (hw.SPHERE_CENTRE.tolist(), hw.SPHERE_RADIUS)
        moved, make = MOVED_SPHERE, sphere_shape
    low, high = ROW_GAINS
    cases = []
    for shape, is_homework in ((make(*homework, low), True), (make(*moved, low), False),
                               (make(*homework, high), True)):
        arguments, found, hypotheses = call_shape(shape), [], []
        ignored = None if is_homework else loop.homework_shape(kind, shape["vfi_gain"])
        for q in configurations:
            rows, labels = loop.own_rows(kind, q, arguments)
            found.append({"W": exact(rows.W), "w": exact(rows.w)})
            hypotheses.append([[(words, exact(W), float(w)) for words, W, w in row]
                               for row in loop.mistaken_rows(kind, q, arguments,
                                                             homework=ignored)])
        cases.append({"shape": shape, "homework": is_homework, "labels": labels,
                      "configurations": exact(configurations), "rows": found,
                      "hypotheses": hypotheses})
    return cases


def run_values(kind, targets, parameters, shape=None, figures=False):
    """The grader's own run (loop.own_run): the tip at every sample and, for
    part 2's ``figures``, the shaft line's distance to the sphere's centre."""
    q = loop.own_run(kind, np.asarray(targets, dtype=float), parameters,
                     shape and call_shape(shape))
    values = {"targets": exact(targets), "parameters": list(parameters),
              "tips": rounded(hw.shaft(q)[1])}
    if shape is not None:
        values["shape"] = shape
    if kind == "sphere" and figures:
        values["shaft_distance"] = rounded([criteria.shaft_signals(q)[0]])[0]
    return values, q


def public_values():
    """Every value the self-check compares with, from the grader's own code."""
    rng = np.random.default_rng(SEED)
    model = rng.uniform(-np.pi, np.pi, size=(MODEL_CONFIGURATIONS, 6))
    rows = hw.INITIAL_Q + rng.uniform(-0.4, 0.4, size=(ROW_CONFIGURATIONS, 6))
    homework = {
        "tau": hw.TAU, "samples": hw.SAMPLES, "steps_per_target": hw.STEPS_PER_TARGET,
        "segment_ends": hw.SEGMENT_ENDS.tolist(), "initial_q": exact(hw.INITIAL_Q),
        "shaft_length": hw.SHAFT_LENGTH,
        "cube": {"centre": exact(hw.CUBE_CENTRE), "half_side": hw.CUBE_HALF_SIDE,
                 "face_names": hw.CUBE_FACE_NAMES},
        "sphere": {"centre": exact(hw.SPHERE_CENTRE), "radius": hw.SPHERE_RADIUS},
        "shapes": {kind: loop.homework_shape(kind, 1.0) for kind in ("plane", "sphere")},
    }
    parts, along_the_task = {}, []
    for kind in ("plane", "sphere"):
        targets = {"homework": criteria.homework_targets(kind),
                   "other": np.array(OTHER_TARGETS[kind])}
        figures, q_a = run_values(kind, targets["homework"], PARAMETERS_A, figures=True)
        other, q_b = run_values(kind, targets["other"], PARAMETERS_B)
        moved_shape = (plane_shape(*MOVED_CUBE, PARAMETERS_A[2]) if kind == "plane"
                       else sphere_shape(*MOVED_SPHERE, PARAMETERS_A[2]))
        moved, _ = run_values(kind, targets["homework"], PARAMETERS_A, moved_shape)
        parts[kind] = {
            "targets": {name: exact(value) for name, value in targets.items()},
            "ends": {name: exact(criteria.expected_ends(kind, value))
                     for name, value in targets.items()},
            "figures": figures, "runs": {"other": other, "moved": moved},
            "rows": row_cases(kind, rows)}
        along_the_task += [q_a[k] for k in range(0, hw.SAMPLES, hw.SAMPLES // 6)]
        along_the_task += [q_b[k] for k in range(0, hw.SAMPLES, hw.SAMPLES // 6)]
    return {"about": "the grader's own values at the self-check's public inputs, "
                     "written by make starter (robots/homework/selfcheck_build.py)",
            "homework": homework, "own_gain_words": loop.OWN_GAIN_WORDS,
            "model": {"random": kinematics(model, frames=True),
                      "task": kinematics(along_the_task)},
            "parts": parts}
