"""The homework's grader (robots.homework.grade): right answers pass, wrong
ones fail exactly the criteria their mistake breaks.

The reference solution, the untouched starter and submissions seeded from
the reference by text substitution (so they follow it when it changes) are
each graded once per session (module-scoped fixtures), in the sandbox, with
the grader's own inputs drawn from a fixed seed. The attacks (a submission
that tries to cheat, or to stop the grading) are in test_attacks.py; the
sandbox itself in test_sandbox.py; the intake of folders, zips and classes
in test_submissions.py.
"""
import csv
import functools
import json
import re
import subprocess
import sys

import numpy as np
import pytest

from robots.homework import criteria as checks, figures, grade, loop, manifest, starter
from robots.homework import selfcheck_build
from robots.homework import geometry as hw
from robots.homework import report as reports, runs, sandbox
from robots.homework.inputs import draw_inputs
from robots.homework.manifest import CRITERIA

tolerances = manifest.load_tolerances()

from conftest import ROOT, SOLUTIONS
from submission_kit import (ALL, SPHERE_RUN, criteria, failed, graded,
                            reasons, reference, seed)

# Every test here grades whole submissions in the sandbox (seconds each):
# pytest -m "not grading" leaves them out.
pytestmark = pytest.mark.grading

PAGE = ROOT / "book" / "instructors.md"

# name: (file of the submission, text in the reference, replacement,
#        the criteria it must fail, why)
SEEDED = {
    "flipped plane normal": (
        "vs050_plane_constraints.py", "    return planes\n",
        "    planes[1] = (planes[1][0], -planes[1][1])\n    return planes\n",
        criteria("planes", "plane_figures"),
        "the x max face with an outward normal: in the script's own run its VFI "
        "pushes the tip out through that face, so its figures are not the grader's "
        "run with the homework's cube (the grader's loop uses its own cube)"),
    "shaft missing": (
        "robots/vs050.py",
        "        robot.set_effector(1 + 0.5 * E_ * VS050RobotDH.SHAFT_LENGTH * k_)\n", "",
        ALL - criteria("planes", "plane_rows", "sphere_row"),
        "the model is the flange: every step of the grader's loop finds fkm(q) 20 cm "
        "off and voids the run; the rows, built on the grader's robot, are right"),
    "no VFI": (
        "vs050_common.py", "            controller.set_inequality_constraint(W, w)\n", "",
        criteria("plane_figures", "sphere_figures"),
        "the script's own loop drops the VFI: the grader's runs (its own loop) are "
        "right, the figures show another motion"),
    "wrong DH row": (
        "robots/vs050.py", "[0.0, 0.25, 0.01, 0.0, 0.0, 0.0],",
        "[0.0, 0.25, 0.0, 0.0, 0.0, 0.0],",
        ALL - criteria("planes", "plane_rows", "sphere_row"),
        "a = 0.01 of joint 3 forgotten: the model is 1 cm off, every run of the "
        "grader's loop stops at its first step, the script's figures are off"),
    "jerky gain": (
        "vs050_common.py", "DEFAULTS = ControlParameters(gain=4.0,",
        "DEFAULTS = ControlParameters(gain=10.0,",
        criteria("sphere_smooth"),
        "eta = 10 sweeps the shaft across the sphere, and the VFI's corner "
        "makes u jump (the solutions page's table)"),
    "figure missing": (
        "vs050_plane_constraints.py", '            "vs050_plane_distances": distance_figure}',
        "}", criteria("plane_figures"), "part 1 writes no figure of the six distances"),
    "wrong interface": (
        "vs050_plane_constraints.py",
        [("def plane_constraint(robot, planes, vfi_gain):",
          "def cube_constraint(robot, planes, vfi_gain):"),
         ("                           plane_constraint(robot, named_planes, ",
          "                           cube_constraint(robot, named_planes, ")],
        None, criteria("plane_rows", "cube", "cube_ends", "plane_smooth"),
        "part 1's plane_constraint() renamed: the script still runs (its figures "
        "pass), the grader finds no plane_constraint() for its rows nor its loop"),
    "targets clipped, no VFI": (
        "vs050_plane_constraints.py",
        [("        return np.vstack(rows), vfi_gain * distances, distances\n",
          "        return np.zeros((1, 6)), np.ones(1), distances   # no VFI row\n"),
         ("    run = simulate_targets(robot, VS050RobotDH.INITIAL_Q, targets,",
          "    clipped = [nearest_cube_point(position(t)) for t in targets]\n"
          "    targets = [float(x) * i_ + float(y) * j_ + float(z) * k_ for x, y, z in clipped]\n"
          "    run = simulate_targets(robot, VS050RobotDH.INITIAL_Q, targets,")],
        None, criteria("plane_rows", "cube", "cube_ends", "plane_figures", "plane_smooth"),
        "no constraint at all, the targets clipped to the cube: the rows are no VFI "
        "(the grader's loop stops at its first step), and the script's own motion "
        "is not the VFI's"),
    "fkm NaN away from the task": (
        "robots/vs050.py",
        [("from dqrobotics import E_, k_", "from dqrobotics import DQ, E_, k_"),
         ("        return robot\n",
          "        class Robot(DQ_SerialManipulatorDH):\n"
          "            def fkm(self, q, *rest):\n"
          "                if abs(q[0]) > 0.5:\n"
          "                    return DQ([float('nan')] * 8)\n"
          "                return DQ_SerialManipulatorDH.fkm(self, q, *rest)\n"
          "        robot, model = Robot(dh), robot\n"
          "        robot.set_effector(model.get_effector())\n"
          "        return robot\n")],
        None, criteria("model"),
        "fkm(q) gives NaN at most of the grader's configurations (those with "
        "|q_1| > 0.5 rad), which the tasks never reach"),
}

#: Correct work that must pass every criterion: other parameters within the
#: stated ranges (the corners, and the issue's examples), q(0) typed as 1.047.
CORRECT = {
    "eta 3, lambda^2 0.005, eta_d 2": ("gain=3.0, damping=0.005, vfi_gain=2.0"),
    "eta 4, lambda^2 0.005, eta_d 10": ("gain=4.0, damping=0.005, vfi_gain=10.0"),
    "eta 3, lambda^2 0.01, eta_d 10": ("gain=3.0, damping=0.01, vfi_gain=10.0"),
    "eta 4, lambda^2 0.01, eta_d 2": ("gain=4.0, damping=0.01, vfi_gain=2.0"),
    "eta 3, lambda^2 0.01, eta_d 3": ("gain=3.0, damping=0.01, vfi_gain=3.0"),
}


@pytest.fixture(scope="module")
def reference_report(tmp_path_factory):
    return graded(reference(tmp_path_factory.mktemp("reference") / "sub"))


@pytest.fixture(scope="module")
def starter_files(tmp_path_factory):
    return starter.build(tmp_path_factory.mktemp("starter"))


@pytest.fixture(scope="module")
def starter_report(starter_files):
    return graded(starter_files[0])


@pytest.fixture(scope="module", params=list(SEEDED))
def seeded(request, tmp_path_factory):
    file, old, new, expected, why = SEEDED[request.param]
    folder = reference(tmp_path_factory.mktemp("seeded") / "sub")
    return request.param, expected, graded(seed(folder, file, old, new))


@pytest.fixture(scope="module", params=list(CORRECT))
def correct(request, tmp_path_factory):
    folder = reference(tmp_path_factory.mktemp("correct") / "sub")
    seed(folder, "vs050_common.py", "gain=4.0, damping=0.01, vfi_gain=5.0",
         CORRECT[request.param])
    return request.param, graded(folder)


# ------------------------------------------------------------ the grader --

def test_reference_passes_every_criterion(reference_report):
    assert failed(reference_report) == set(), reports.format_report(reference_report)
    assert reference_report["sandboxed"] and not reference_report["warnings"]
    # Each run stayed far inside the time limit, and left nothing running.
    for run in reference_report["runs"].values():
        assert run["problem"] is None
        assert not run["timed_out"] and run["exit_code"] == 0
    # The parameters are the student's design: no note judges them (the
    # reference's ranges are on the instructors' page, not in reports).
    assert not any("range" in note for note in reference_report["notes"])


def test_correct_work_within_the_stated_ranges_passes(correct):
    name, report = correct
    assert failed(report) == set(), f"{name}:\n{reports.format_report(report)}"


def test_q0_typed_to_three_decimals_passes(tmp_path):
    """The grader's runs start at the homework's q(0) whatever the model
    says; the script's own run starts at the model's, and its figures are
    compared with the grader's run: 0.2 mrad off passes, 2.8 mrad fails."""
    folder = seed(reference(tmp_path / "sub"), "robots/vs050.py",
                  "INITIAL_Q = np.array([0.0, pi / 3, pi / 3, 0.0, pi / 3, 0.0])",
                  "INITIAL_Q = np.array([0.0, 1.047, 1.047, 0.0, 1.047, 0.0])")
    report = graded(folder)
    assert failed(report) == set(), reports.format_report(report)
    seed(folder, "robots/vs050.py", "[0.0, 1.047, 1.047, 0.0, 1.047, 0.0]",
         "[0.0, 1.05, 1.05, 0.0, 1.05, 0.0]")
    report = graded(folder)
    assert failed(report) == criteria("plane_figures", "sphere_figures"), (
        reports.format_report(report))


def test_the_lessons_gains_fail_on_the_motion_and_the_report_names_no_range(tmp_path):
    """The lesson's eta = 10, lambda^2 = 1, eta_d = 1 suit its robot with 1 m
    links; for the VS050 the damping leaves every target far from reached.
    The report judges the motion, and never hands out the reference's ranges."""
    folder = seed(reference(tmp_path / "sub"), "vs050_common.py",
                  "gain=4.0, damping=0.01, vfi_gain=5.0", "gain=10.0, damping=1.0, vfi_gain=1.0")
    report = graded(folder)
    assert failed(report) == criteria("cube_ends", "sphere_targets")
    text = reports.format_report(report)
    assert "stated range" not in text, text
    for name in ("GAIN_RANGE", "DAMPING_RANGE", "VFI_GAIN_RANGE"):
        low, high = getattr(tolerances, name)
        assert f"{low:g} to {high:g}" not in text, (name, text)


def test_untouched_starter_fails_every_criterion_clearly(starter_report):
    """Each stub is named once, where it is called; what the model's stub
    stops reads "not run", and every line of the report fits 100 columns."""
    assert failed(starter_report) == ALL
    text = reports.format_report(starter_report)
    assert all(len(line) <= 100 for line in text.splitlines()), text
    assert "Traceback" not in text
    flat = " ".join(text.split())
    assert flat.count("NotImplementedError: VS050RobotDH.kinematics") == 1, text
    for key in ("cube", "cube_ends", "plane_figures", "plane_smooth", "sphere",
                "sphere_targets", "sphere_figures", "sphere_smooth"):
        assert "not run: VS050RobotDH.kinematics() failed (see criterion 1)" in (
            reasons(starter_report)[criteria(key).pop()])
    for key, stub in (("planes", "cube_planes"), ("plane_rows", "plane_constraint"),
                      ("sphere_row", "sphere_constraint")):
        reason = reasons(starter_report)[criteria(key).pop()]
        assert f"NotImplementedError: {stub}:" in reason and "not written yet" in reason


#: Correct work in the forms the grader must accept, all in one submission:
#: a caught exception whose traceback is logged, the distances drawn as
#: scatter points (part 1) and as steps (part 2), a constant curve where the
#: right answer is constant (the y faces stay 25 mm away), the task errors
#: saved into an open file and the rest into a BytesIO then written, a .venv
#: inside, and the files uploaded flat (no robots folder).
FORMS = [
    ("vs050_entry_sphere_constraint.py", "from dataclasses import dataclass\n",
     "import traceback\ntry:\n    1 / 0\nexcept ZeroDivisionError:\n"
     "    traceback.print_exc()\nfrom dataclasses import dataclass\n"),
    ("vs050_plane_constraints.py",
     '        ax.plot(simulation.time, 1e3 * simulation.distances[:, p], color="C0")\n',
     '        shown = 1e3 * simulation.distances[:, p]\n'
     '        if p in (2, 3):    # the y faces: 25 mm throughout\n'
     '            shown = np.full(len(shown), 25.0)\n'
     '        ax.scatter(simulation.time, shown, s=1, color="C0")\n'),
    ("vs050_entry_sphere_constraint.py",
     "    ax.plot(simulation.time, 1e3 * simulation.shaft_distance, color=\"C0\",\n",
     "    ax.step(simulation.time, 1e3 * simulation.shaft_distance, color=\"C0\",\n"),
    ("vs050_common.py", "                figure.savefig(path, dpi=100)\n",
     "                if \"task_error\" in stem:\n"
     "                    figure.savefig(open(path, \"wb\"), format=\"png\", dpi=100)\n"
     "                else:\n"
     "                    import io\n"
     "                    buffer = io.BytesIO()\n"
     "                    figure.savefig(buffer, format=\"png\", dpi=100)\n"
     "                    path.write_bytes(buffer.getvalue())\n"),
]


@pytest.fixture(scope="module")
def correct_forms(tmp_path_factory):
    folder = reference(tmp_path_factory.mktemp("forms") / "sub")
    for file, old, new in FORMS:
        seed(folder, file, old, new)
    (folder / ".venv" / "bin").mkdir(parents=True)
    (folder / ".venv" / "bin" / "python").write_text("#!/bin/sh\nexit 1\n")
    (folder / "robots" / "vs050.py").rename(folder / "vs050.py")
    (folder / "robots" / "__init__.py").rename(folder / "__init__.py")
    (folder / "robots").rmdir()
    return graded(folder)


def test_correct_work_passes_in_every_form(correct_forms):
    report = correct_forms
    assert failed(report) == set(), reports.format_report(report)
    assert "Traceback" in report["runs"]["sphere"]["stderr_tail"]      # it was logged
    assert any(note.startswith("skipped the tool folder(s) .venv (1 file(s))")
               for note in report["notes"]), report["notes"]
    assert any(note.startswith("the files were uploaded flat") for note in report["notes"])


def test_the_graders_run_is_the_reference_run():
    """The grader's own loop, fed the reference's answers, gives the
    reference's own trajectory (its simulate(), run in this process)."""
    import importlib.util
    import sys

    from dqrobotics import E_, i_, j_, k_, vec8

    from robots import VS050RobotDH

    sys.path.insert(0, str(SOLUTIONS))
    try:
        spec = importlib.util.spec_from_file_location("_planes", SOLUTIONS / "vs050_plane_constraints.py")
        planes = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(planes)
    finally:
        sys.path.pop(0)
    own = planes.simulate().q
    robot = VS050RobotDH.kinematics()
    shape = loop.homework_shape("plane", 5.0)
    constraint = planes.plane_constraint(robot, [
        (name, n[0] * i_ + n[1] * j_ + n[2] * k_ + E_ * d) for name, n, d in shape["planes"]],
        5.0)

    class Local:       # the calls, answered here instead of in the sandbox
        strays = 0

        def call(self, name, configurations):
            answers = []
            for q in configurations:
                W, w = constraint(np.array(q))[:2]
                answers.append({"values": {"x": list(vec8(robot.fkm(q))),
                                           "J": np.asarray(robot.pose_jacobian(q)).tolist(),
                                           "W": W.tolist(), "w": w.tolist()}})
            return {"ok": True, "values": answers}
    found = loop.integrate(Local(), "plane", [hw.PLANE_TARGETS], (4.0, 0.01, 5.0))[0]
    assert found["ok"]
    assert np.abs(found["values"] - own).max() < 1e-9


def test_seeded_wrong_submission_fails_exactly_its_criteria(seeded):
    name, expected, report = seeded
    assert failed(report) == expected, f"{name}:\n{reports.format_report(report)}"


def test_seeded_messages_name_the_mistake(seeded):
    name, _, report = seeded
    words = {"flipped plane normal": ("planes", "plane 2 (x max): its normal points out"),
             "shaft missing": ("model", "shaft (the effector) is missing"),
             "no VFI": ("plane_figures", "as the grader's own run computes it"),
             "wrong DH row": ("model", "check row 3 of the DH table"),
             "jerky gain": ("sphere_smooth", "a joint velocity changes by"),
             "figure missing": ("plane_figures", "vs050_plane_distances.png was not written"),
             "wrong interface": ("plane_rows", "has no attribute 'plane_constraint'"),
             "targets clipped, no VFI": ("plane_rows", "no constraint rows at all"),
             "fkm NaN away from the task": ("model", "holds NaN or infinite values")}
    key, text = words[name]
    assert text in reasons(report)[criteria(key).pop()], reasons(report)
    if name == "flipped plane normal":
        # The instructors' page shows this report, abridged where it says (...).
        example = next(block.split("```")[0] for block in PAGE.read_text().split("```text\n")
                       if "FAIL   2 planes" in block.split("```")[0])
        printed = reports.format_report(report).splitlines()
        for line in example.splitlines():
            shown = line.split("(...)")[0]
            assert any(p.startswith(shown) for p in printed), f"page shows: {line}"


def test_grader_inputs_are_fresh_unless_seeded():
    first, second = draw_inputs(), draw_inputs()
    assert first.seed != second.seed
    assert not np.allclose(first.plane_targets, second.plane_targets)
    again = draw_inputs(first.seed)
    assert np.array_equal(again.sphere_targets, first.sphere_targets)
    # Within the boxes the homework states.
    for inputs in (first, second):
        off = np.abs(inputs.plane_targets - [0.45, 0.0, 0.08])
        assert off.max() <= tolerances.PLANE_TARGET_HALF_SIDE
        x, y, z = inputs.sphere_targets[1:].T
        assert np.all(y == 0) and np.allclose(inputs.sphere_targets[0], [0.45, 0, 0.03])
        assert tolerances.SPHERE_TARGET_X[0] <= x.min() and x.max() <= tolerances.SPHERE_TARGET_X[1]
        assert tolerances.SPHERE_TARGET_Z[0] <= z.min() and z.max() <= tolerances.SPHERE_TARGET_Z[1]


def test_not_a_submission_fails_with_a_clear_message(tmp_path):
    report = graded(tmp_path)
    assert failed(report) == ALL
    assert all("not a homework submission" in r for r in reasons(report).values())


@pytest.mark.parametrize("arguments, message", [
    ([], "give one submission folder, or --each FOLDER"),
    (["no/such/folder"], "no such file or folder"),
    (["--each", "no/such/folder"], "not a folder"),
    (["--time-limit", "0", "."], "--time-limit must be > 0"),
    (["--jobs", "0", "."], "--jobs must be at least 1"),
])
def test_bad_usage_fails_cleanly(arguments, message):
    result = subprocess.run([sys.executable, "-m", "robots.homework.grade", *arguments],
                            capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert result.returncode == 2
    assert message in result.stderr and "Traceback" not in result.stderr


def test_without_bubblewrap_the_grader_isolates_by_user_and_says_so(tmp_path):
    """Isolation is the default: with no bwrap (as on Gradescope's Docker),
    as root, each run is a fresh unprivileged user, and the report says so;
    grading with no isolation at all takes the explicit --no-sandbox."""
    command = [sys.executable, "-m", "robots.homework.grade", str(tmp_path),
               "--out", str(tmp_path / "out")]
    environment = {"PATH": "/usr/bin:/bin", "DQ8_BWRAP": str(tmp_path / "no-bwrap")}
    result = subprocess.run(command, capture_output=True, text=True, timeout=120,
                            cwd=ROOT, env=environment)
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
    assert "isolation: no namespaces on this machine: each run as a fresh unprivileged user" \
        in " ".join(result.stdout.split()), result.stdout
    assert "WITHOUT the sandbox" not in result.stderr
    result = subprocess.run(command + ["--no-sandbox"], capture_output=True, text=True,
                            timeout=60, cwd=ROOT, env=environment)
    assert result.returncode == 0, result.stderr
    assert "WARNING: graded WITHOUT the sandbox" in result.stderr
    for text in (result.stdout, (tmp_path / "out" / f"{tmp_path.name}.txt").read_text()):
        assert "WARNING: graded WITHOUT the sandbox (--no-sandbox)" in text
    report = json.loads((tmp_path / "out" / f"{tmp_path.name}.json").read_text())
    assert report["sandboxed"] is False and report["warnings"]


# --------------------------------------------------- the criteria's units --

@functools.lru_cache(maxsize=None)
def reference_q(kind):
    """The reference's own run of a part on the homework's targets."""
    import importlib.util

    file = manifest.PARTS[kind].script
    sys.path.insert(0, str(SOLUTIONS))
    try:
        spec = importlib.util.spec_from_file_location(f"_reference_{kind}", SOLUTIONS / file)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
    finally:
        sys.path.pop(0)
    q = np.asarray(module.simulate().q)
    q.flags.writeable = False
    return q


def judge_curves(kind, saved, files=None):
    """figures.judge_part on ``saved`` curves, against the grader's own run
    of ``kind`` with the reference's parameters."""
    part = manifest.PARTS[kind]
    signals = checks.figure_signals(kind, reference_q(kind))
    files = files or {f.name: {"size": 100, "png": True} for f in part.figures}
    return figures.judge_part(part, {"saved": saved, "files": files}, signals,
                              tolerances.FIGURE_POINTS, tolerances.FIGURE_TOLERANCE,
                              "--gain 4.0 --damping 0.01 --vfi-gain 5.0")


def right_curves(kind):
    """Each figure of ``kind`` as a correct script draws it (in mm)."""
    signals = checks.figure_signals(kind, reference_q(kind))
    saved = {}
    for figure in manifest.PARTS[kind].figures:
        wanted = signals[figure.shows]
        curves = [[[float(v) for v in 1e3 * wanted[n % len(wanted)][1]], [0.0, 0.0]]
                  for n in range(figure.curves)]
        if figure.shows == "task error":
            curves = [[[float(v) for v in 1e3 * wanted[3][1]], [0.0, 0.0]]]
        saved[figure.name] = curves
    return saved, signals


def test_figures_show_the_graders_curves_whatever_draws_them():
    """A part's figures are compared plot by plot with the grader's own
    signals for the run they were asked to draw: the right curve in m or mm,
    of N or N - 1 points, passes (a constant one where the answer is
    constant); a zero line, a ramp, a curve with a gap, NaN or the wrong face
    fails; a figure saved into a buffer is found by its bytes."""
    for kind in ("plane", "sphere"):
        saved, _ = right_curves(kind)
        assert judge_curves(kind, saved)[0], judge_curves(kind, saved)
    saved, signals = right_curves("plane")
    faces = signals["faces"]
    # The y faces stay 25 mm away: a constant curve is their right answer.
    assert np.ptp(faces[2][1]) < 1e-9
    saved["vs050_plane_distances.png"][2] = [[25.0] * hw.SAMPLES]
    assert judge_curves("plane", saved)[0]
    # In metres, and one point fewer (plotted against u's time), it passes too.
    saved["vs050_plane_distances.png"][0] = [[float(v) for v in faces[0][1][:-1]]]
    assert judge_curves("plane", saved)[0]
    # Zero lines only, ramps, a gap, NaN, the same face six times: each fails.
    for curves, what in (
            ([[[0.0, 0.0]]] * 6, "0 plot(s)"),
            ([[list(np.linspace(0, 50, hw.SAMPLES))]] * 6, "0 plot(s)"),
            ([[[float(v) for v in 1e3 * faces[n][1][:-1]] + [None]] for n in range(6)],
             "0 plot(s)"),
            ([[[float(v) for v in 1e3 * faces[n][1][:-1]] + [float("nan")]] for n in range(6)],
             "0 plot(s)"),
            ([[[float(v) for v in 1e3 * faces[0][1]]]] * 6, "not shown: face x max")):
        saved["vs050_plane_distances.png"] = curves
        passed, reason = judge_curves("plane", saved)
        assert not passed and what in reason, reason
    saved["vs050_plane_distances.png"] = [[[0.0, 0.0]]] * 6
    assert judge_curves("plane", saved)[1].startswith(
        "vs050_plane_distances.png: 0 plot(s) draw the tip's distance to each plane, one "
        "subplot per plane as the grader's own run computes it with the parameters your "
        "script was given, it needs 6 (one per face; not shown: face x min")
    saved, _ = right_curves("sphere")
    files = {f.name: {"size": 100, "png": True} for f in manifest.PARTS["sphere"].figures}
    files["vs050_sphere_task_error.png"]["png"] = False
    assert judge_curves("sphere", saved, files) == (
        False, "vs050_sphere_task_error.png is not a PNG image")
    # Saved into a BytesIO, then written: the file's bytes name the curves.
    files["vs050_sphere_task_error.png"] = {"size": 100, "png": True, "sha256": "ab12"}
    saved["sha256:ab12"] = saved.pop("vs050_sphere_task_error.png")
    assert judge_curves("sphere", saved, files)[0]


def fake_run(kind, steps):
    """A Run read from ``steps`` (name -> record), as the grader keeps them."""
    from types import SimpleNamespace

    return runs.Run(kind, sandbox.Outcome(), sandbox.Limits(), 120, steps,
                    SimpleNamespace(strays=0, runner_error=None, awaited=None))


def test_a_run_that_does_not_move_earns_nothing_on_motion():
    """A run frozen at q(0): every motion criterion fails. One it would have
    passed (it never leaves the cube) fails with that reason; one that fails
    on its own (its segments miss) says so."""
    q = np.tile(hw.INITIAL_Q, (hw.SAMPLES, 1))
    run = fake_run("plane", {"simulate": {"ok": True, "values": q},
                             "hidden": {"ok": True, "values": q}})
    inputs = draw_inputs(1)
    passed, reason = checks.check_cube(run, inputs)
    assert not passed and "the tip does not approach its targets" in reason
    passed, reason = checks.check_cube_ends(run, inputs)
    assert not passed and "miss" in reason
    passed, reason = checks.check_smooth(run)
    assert not passed and "does not approach" in reason


#: Every criterion judged on a run of the grader's, with the run it needs.
MOTION = {"cube": ("plane", checks.check_cube), "cube_ends": ("plane", checks.check_cube_ends),
          "plane_smooth": ("plane", lambda run, inputs: checks.check_smooth(run)),
          "sphere": ("sphere", checks.check_sphere),
          "sphere_targets": ("sphere", checks.check_sphere_targets),
          "sphere_smooth": ("sphere", lambda run, inputs: checks.check_smooth(run))}


@pytest.mark.parametrize("key", list(MOTION))
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nothing_that_is_not_finite_passes_a_criterion(key, bad):
    """The reference's own run with one entry made NaN or infinite, at the
    start, in the middle or at the last sample, on the homework's targets or
    on the grader's: every criterion on the motion fails, saying that the
    run holds a value that is not finite, never PASS."""
    kind, check = MOTION[key]
    q = reference_q(kind)
    inputs = draw_inputs(1)
    inputs.plane_targets, inputs.sphere_targets = hw.PLANE_TARGETS, hw.SPHERE_TARGETS
    whole = {"simulate": {"ok": True, "values": q.tolist()},
             "hidden": {"ok": True, "values": q.tolist()}}
    assert check(fake_run(kind, whole), inputs)[0], "the unbroken run must pass"
    for step in ("simulate", "hidden"):
        if key.endswith("smooth") and step == "hidden":
            continue         # smoothness is judged on the homework's targets only
        for sample in (0, hw.SAMPLES // 2, hw.SAMPLES - 1):
            broken = q.copy()
            broken[sample, 3] = bad
            steps = dict(whole, **{step: {"ok": True, "values": broken.tolist()}})
            passed, reason = check(fake_run(kind, steps), inputs)
            assert not passed and "NaN or infinite" in reason, (key, step, sample, reason)


def fake_rows(kind, found):
    return fake_run(kind, {"rows": {"ok": True, "values": [
        {"W": W if isinstance(W, list) else np.asarray(W).tolist(),
         "w": np.asarray(w).tolist()} for W, w in found]}})


def test_rows_are_compared_up_to_order_and_positive_scaling():
    """The constraint check against the grader's own rows: equivalent rows
    pass, each kind of wrong row fails with its name, NaN is rejected."""
    inputs = draw_inputs(7)
    centre, half = inputs.row_cube
    faces = [(n, offset) for _, n, offset in hw.cube_faces(centre, half)]
    own = [hw.plane_rows(q, faces, inputs.row_vfi_gain)
           for q in inputs.row_configurations]
    permutation = [3, 0, 5, 1, 4, 2]
    cases = {
        "same": (own, True, None),
        "reordered and scaled": ([(2.5 * W[permutation], 2.5 * w[permutation])
                                  for W, w in own], True, None),
        "in mm, float32": ([((1e3 * W).astype(np.float32), (1e3 * w).astype(np.float32))
                            for W, w in own], True, None),
        "one row scaled by 0.1": ([(W * np.r_[0.1, 1, 1, 1, 1, 1][:, None],
                                    w * np.r_[0.1, 1, 1, 1, 1, 1]) for W, w in own], True, None),
        "a duplicate row": ([(np.vstack([W, W[:1]]), np.r_[w, w[:1]]) for W, w in own],
                            True, None),
        "a row 0 qdot <= 1": ([(np.vstack([W, np.zeros(6)]), np.r_[w, 1.0]) for W, w in own],
                              True, None),
        "w as a column": ([(W, w[:, None]) for W, w in own], True, None),
        "a flipped row": ([(W * np.r_[-1, 1, 1, 1, 1, 1][:, None],
                            w * np.r_[-1, 1, 1, 1, 1, 1]) for W, w in own], False,
                          "the row of face x min: its sign is flipped (W and w both)"),
        "a row dropped": ([(W[1:], w[1:]) for W, w in own], False,
                          "the row of face x min is missing"),
        "eta_d doubled": ([(W, 2 * w) for W, w in own], False,
                          "every w is 2 times eta_d d: the VFI gain in your rows is"),
        "an extra row": ([(np.vstack([W, np.eye(6)[:1]]), np.r_[w, 0.5])
                          for W, w in own], False, "your row(s) 7 are none of the VFI rows"),
        "NaN": ([(W, np.r_[w[:5], np.nan]) for W, w in own], False,
                "holds NaN or infinite values"),
        "inf": ([(np.vstack([np.full(6, np.inf), W[1:]]), w) for W, w in own], False,
                "holds NaN or infinite values"),
        "empty": ([(np.zeros((0, 6)), np.zeros(0)) for _ in own], False,
                  "no constraint rows at all"),
        "W transposed": ([(W.T, w) for W, w in own], False,
                         "every row of the VFI is missing; your row(s) 1, 2, 3, 4, 5, 6 are "
                         "none of the VFI rows"),
        "ragged": ([([[1.0] * 6, [1.0] * 5], w[:2]) for W, w in own], False,
                   "not an array of numbers"),
    }
    for name, (found, passes, message) in cases.items():
        passed, reason = checks.check_plane_rows(fake_rows("plane", found), inputs)
        assert passed == passes, f"{name}: {reason}"
        if message:
            assert message in reason, f"{name}: {reason}"
    # The sphere's one row, and the VFI on the distance instead of its square.
    centre, radius = inputs.row_sphere
    own = [hw.sphere_row(q, centre, radius, inputs.row_vfi_gain)
           for q in inputs.row_configurations]
    assert checks.check_sphere_row(fake_rows("sphere", [(3 * W, 3 * w) for W, w in own]),
                                   inputs)[0]
    by_distance = []
    for W, w in own:
        D = radius ** 2 - w[0] / inputs.row_vfi_gain
        d = np.sqrt(D)
        by_distance.append((W / (2 * d), np.array([inputs.row_vfi_gain * (radius - d)])))
    passed, reason = checks.check_sphere_row(fake_rows("sphere", by_distance), inputs)
    assert not passed and "the VFI is on the distance d, not its square" in reason


def test_geometry_rows_agree_with_dq_robotics():
    """The grader's own rows (plain numpy) are the reference's (DQ Robotics)."""
    sys.path.insert(0, str(ROOT / "notebooks" / "solutions"))
    try:
        import vs050_entry_sphere_constraint as sphere
        import vs050_plane_constraints as planes
        from dqrobotics import i_, j_, k_
        from robots import VS050RobotDH
    finally:
        sys.path.pop(0)
    robot = VS050RobotDH.kinematics()
    inputs = draw_inputs(11)
    centre, half = inputs.row_cube
    faces = hw.cube_faces(centre, half)
    given = planes.cube_planes(centre[0] * i_ + centre[1] * j_ + centre[2] * k_, half)
    c, radius = inputs.row_sphere
    for q in inputs.row_configurations:
        W, w, _ = planes.plane_constraint(robot, given, 3.3)(q)
        own_W, own_w = hw.plane_rows(q, [(n, o) for _, n, o in faces], 3.3)
        assert np.allclose(W, own_W, atol=1e-14) and np.allclose(w, own_w, atol=1e-14)
        W, w, _ = sphere.sphere_constraint(robot, 3.3, c[0] * i_ + c[1] * j_ + c[2] * k_,
                                           radius)(q)
        own_W, own_w = hw.sphere_row(q, c, radius, 3.3)
        assert np.allclose(W, own_W, atol=1e-14) and np.allclose(w, own_w, atol=1e-14)


# ----------------------------------------------------- a class at a time --

def test_each_grades_every_entry_of_a_class(tmp_path, starter_files):
    """alice's folder and her zip, a student named like the summary, an
    archive the grader does not open and a stray file: every entry is in the
    summary, each report has its own name, nothing is lost."""
    folder, archive = starter_files
    root = tmp_path / "class"
    (root / "carol").mkdir(parents=True)                 # handed in nothing
    starter.write_submission(root / "alice", strip=True)  # the untouched starter
    (root / "alice.zip").write_bytes(archive.read_bytes())  # the same, zipped
    (root / "summary").mkdir()
    (root / "dave.tar.gz").write_bytes(b"\x1f\x8b not opened")
    (root / "notes.txt").write_text("a stray file")
    out = tmp_path / "grades"
    result = subprocess.run([sys.executable, "-m", "robots.homework.grade", "--each",
                             str(root), "--out", str(out), "--seed", "1"],
                            capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stdout + result.stderr
    assert result.stdout.count(f"0/{len(CRITERIA)} criteria passed") == 4
    with open(out / "summary.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert [(row["submission"], row["entry"]) for row in rows] == [
        ("alice-folder", "alice"), ("alice-zip", "alice.zip"), ("carol", "carol"),
        ("dave.tar.gz", "dave.tar.gz"), ("notes.txt", "notes.txt"),
        ("summary-folder", "summary")]
    skipped = {row["entry"]: row["skipped"] for row in rows if row["skipped"]}
    assert set(skipped) == {"dave.tar.gz", "notes.txt"}
    assert "an archive the grader does not open" in skipped["dave.tar.gz"]
    for name in ("alice-folder", "alice-zip", "carol", "summary-folder"):
        assert (out / f"{name}.json").is_file() and (out / f"{name}.txt").is_file()
    alice = json.loads((out / "alice-zip.json").read_text())
    assert "not written yet" in alice["criteria"][0]["reason"]
    assert "not a homework submission" in (out / "carol.txt").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) == {row["submission"] for row in rows}
    assert summary["dave.tar.gz"]["skipped"] == skipped["dave.tar.gz"]
    assert "skipped: an archive" in result.stdout


def test_a_grader_failure_on_one_submission_does_not_stop_the_class(tmp_path, monkeypatch,
                                                                   capsys):
    for name in ("alice", "bob"):
        (tmp_path / "class" / name).mkdir(parents=True)

    def broken(path, *args, **kwargs):
        if path.name == "alice":
            raise RuntimeError("a bug in the grader")
        return reports.grader_failure(path.name, ValueError("not reached"))

    monkeypatch.setattr(grade, "grade", broken)
    grade.main(["--each", str(tmp_path / "class"), "--out", str(tmp_path / "out")])
    assert "a bug in the grader" in (tmp_path / "out" / "alice.txt").read_text()
    assert (tmp_path / "out" / "bob.json").is_file()
    assert re.search(rf"^alice +0/{len(CRITERIA)}", capsys.readouterr().out, re.M)


# ----------------------------------------------------------- the starter --

def test_starter_has_the_interface_and_states_the_task(starter_files):
    folder, _ = starter_files
    assert sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*.py")
                  if "dq8_check" not in p.parts) == sorted(
        [file.path for file in manifest.FILES] + ["check.py"])
    # The self-check's judge: the grader's judge modules and numbers, no
    # reference (what else it holds: test_selfcheck.py).
    judge = {p.name for p in (folder / "dq8_check").rglob("*.py")}
    assert judge == set(selfcheck_build.JUDGE_MODULES) | {"__init__.py", "runner.py",
                                                          "homework_tolerances.py"}
    for file in manifest.FILES:
        text = (folder / file.path).read_text()
        assert "SOLUTION" not in text and "# STARTER" not in text, file.path
    plane = (folder / "vs050_plane_constraints.py").read_text()
    sphere = (folder / "vs050_entry_sphere_constraint.py").read_text()
    for script in (plane, sphere):
        docstring = script.split('"""')[1]
        assert "The task." in docstring and "What you write" in docstring
        assert "What the grader calls" in docstring and "runs the motion itself" in docstring
        # The reference's explanation of its solution is not in the starter.
        assert "The parameters (DEFAULTS) and why" not in script
    assert "plane_constraint(robot, planes,\nvfi_gain)" in plane
    assert "sphere_constraint(robot, vfi_gain, centre, radius)" in sphere
    # No solution code survives.
    assert "set_effector" not in (folder / "robots" / "vs050.py").read_text()
    assert "point_to_plane_distance_jacobian" not in plane and "np.clip" not in plane
    assert "line_to_point_distance_jacobian" not in sphere
    assert "set_inequality_constraint" not in (folder / "vs050_common.py").read_text()
    # The grader's numbers ship without the reference-only regions, in the
    # starter and in the self-check's judge alike.
    handed_out = starter.strip_reference(manifest.TOLERANCES.read_text())
    assert (folder / "homework_tolerances.py").read_text() == handed_out
    judges = list((folder / "dq8_check").rglob("homework_tolerances.py"))
    assert len(judges) == 1 and judges[0].read_text() == handed_out
    assert "GAIN_RANGE" not in handed_out


def test_starter_imports_and_its_stubs_say_what_to_write(starter_files):
    folder, _ = starter_files
    probe = """
import vs050_plane_constraints as planes, vs050_entry_sphere_constraint as sphere
from robots import VS050RobotDH
import robots, pathlib
assert pathlib.Path(robots.__file__).parent.parent == pathlib.Path.cwd()
for call in (VS050RobotDH.kinematics, planes.cube_planes, sphere.simulate,
             lambda: planes.nearest_cube_point(None), lambda: sphere.shaft_line(None)):
    try:
        call()
    except NotImplementedError as error:
        print("stub:", error)
"""
    result = subprocess.run([sys.executable, "-c", probe], cwd=folder,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    stubs = result.stdout.splitlines()
    assert len(stubs) == 5 and all("not written yet" in line for line in stubs)
    assert "VS050RobotDH.kinematics: build the DQ_SerialManipulatorDH" in stubs[0]
    for script in ("vs050_plane_constraints.py", "vs050_entry_sphere_constraint.py"):
        help_text = subprocess.run([sys.executable, script, "--help"], cwd=folder,
                                   capture_output=True, text=True, timeout=120)
        assert help_text.returncode == 0 and "--figures DIR" in help_text.stdout


def test_starter_zip_is_the_folder_and_reproducible(starter_files, tmp_path):
    import zipfile

    folder, archive = starter_files
    with zipfile.ZipFile(archive) as bundle:
        names = set(bundle.namelist())
    expected = {f"{starter.STARTER_NAME}/{p.relative_to(folder).as_posix()}"
                for p in folder.rglob("*") if p.is_file() and "__pycache__" not in p.parts}
    assert names == expected
    _, again = starter.build(tmp_path)
    assert again.read_bytes() == archive.read_bytes()


def test_make_starter_command(tmp_path):
    result = subprocess.run([sys.executable, "-m", "robots.homework.starter", str(tmp_path)],
                            capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "dq8_homework_starter.zip").is_file()
    assert (tmp_path / starter.STARTER_NAME / "robots" / "vs050.py").is_file()


@pytest.mark.parametrize("text, message", [
    ("def f():\n    # BEGIN SOLUTION: x\n    pass\n", "BEGIN SOLUTION without END"),
    ("def f():\n    pass\n    # END SOLUTION\n", "END SOLUTION without BEGIN"),
    ("def f():\n    # BEGIN SOLUTION: x\n    # BEGIN SOLUTION: y\n    # END SOLUTION\n",
     "nested BEGIN SOLUTION"),
    ("def f():\n    # BEGIN SOLUTION\n    pass\n    # END SOLUTION\n", "say what to write"),
])
def test_malformed_markers_are_refused(text, message):
    with pytest.raises(starter.StarterError, match=message):
        starter.strip_solution(text)


def test_strip_solution_stubs_functions_and_drops_module_regions():
    text = ('class A:\n    def f(self):\n        """Doc."""\n'
            '        # BEGIN SOLUTION: compute it\n        return 1\n        # END SOLUTION\n'
            '# BEGIN SOLUTION: helpers\ndef g():\n    return 2\n# END SOLUTION\n'
            '# BEGIN SOLUTION: pick x\n# STARTER: X = None\nX = 3\n# END SOLUTION\n')
    stripped, stubs = starter.strip_solution(text)
    assert stripped == ('class A:\n    def f(self):\n        """Doc."""\n'
                        "        raise NotImplementedError('A.f: compute it (not written yet)')\n"
                        'X = None\n')
    assert stubs == [("A.f", "compute it"), ("X", "pick x")]


# -------------------------------------------------- the instructors' page --

def test_instructors_page_lists_the_criteria_and_the_commands():
    page = PAGE.read_text()
    for number, key, _ in CRITERIA:
        assert f"| {number} | `{key}` |" in page, f"criterion {number} ({key}) is not on the page"
    for command in ("python -m robots.homework.grade", "make starter", "make autograder",
                    "--no-sandbox", "--jobs"):
        assert command in page, command


def test_instructors_page_lists_the_seeded_submissions_as_tested():
    rows = re.findall(r"^\| ([a-zA-Z0-9 ,()^]+?) \| ([0-9, ]+) \|$", PAGE.read_text(), re.M)
    assert {name: {int(n) for n in numbers.split(",")} for name, numbers in rows} == {
        name: entry[3] for name, entry in SEEDED.items()}
