"""The DQ8 homework's reference solutions do what the homework asks.

The two scripts in notebooks/solutions are loaded by path; each simulation
runs once per test session (module-scoped fixtures). Wherever practical the
checked quantity is recomputed here from the recorded joint positions with a
fresh robot model and plain numpy geometry, so the tests do not merely trust
the signals the scripts record. The cube, the sphere and the targets are
restated here from the homework (dq8-lesson.md, section 9), independently of
the scripts' constants. Every tolerance comes from homework_tolerances.py,
where each has its reason.
"""
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dqrobotics import E_, k_, translation, vec4

from robots import VS050RobotDH

SOLUTIONS = Path(__file__).resolve().parents[1] / "notebooks" / "solutions"
PLANE_SCRIPT = SOLUTIONS / "vs050_plane_constraints.py"
SPHERE_SCRIPT = SOLUTIONS / "vs050_entry_sphere_constraint.py"


def load(name):
    """Import notebooks/solutions/NAME.py by path (its siblings with it)."""
    if str(SOLUTIONS) not in sys.path:
        sys.path.insert(0, str(SOLUTIONS))  # the scripts import vs050_common
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, SOLUTIONS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


tolerances = load("homework_tolerances")
CONSTRAINT_TOLERANCE = tolerances.CONSTRAINT_TOLERANCE
END_POINT_TOLERANCE = tolerances.END_POINT_TOLERANCE

# The homework's numbers, restated: (x, y, z) in metres.
TAU = 0.01
STEPS_PER_TARGET = 400                      # 4 s at tau = 0.01 s
CUBE_CENTRE = np.array([0.45, 0.0, 0.08])
CUBE_HALF_SIDE = 0.025
CUBE_LOW, CUBE_HIGH = CUBE_CENTRE - CUBE_HALF_SIDE, CUBE_CENTRE + CUBE_HALF_SIDE
PLANE_TARGETS = np.array([[0.60, 0, 0.08], [0.20, 0, 0.15],
                          [0.45, 0, 0.08], [0.45, 0, 0.0]])
SPHERE_CENTRE = np.array([0.45, 0.0, 0.2])
SPHERE_RADIUS = 0.005
SPHERE_TARGETS = np.array([[0.45, 0, 0.03], [0.48, 0, 0.03],
                           [0.41, 0, 0.03], [0.40, 0, 0.01]])
SHAFT_LENGTH = 0.20


# ------------------------------------------------------- independent model --

@pytest.fixture(scope="module")
def robot():
    return VS050RobotDH.kinematics()


def point(p):
    return vec4(p)[1:]


def tip_positions(robot, q_samples):
    return np.array([point(translation(robot.fkm(q))) for q in q_samples])


def cube_distances(tips):
    """Signed distance of each tip to the six faces, inside positive:
    (x - x_min, x_max - x, y - y_min, y_max - y, z - z_min, z_max - z)."""
    return np.column_stack([column for axis in range(3) for column in
                            (tips[:, axis] - CUBE_LOW[axis],
                             CUBE_HIGH[axis] - tips[:, axis])])


def shaft_distances(robot, q_samples):
    """Distance from the shaft's line to the sphere's centre, plain numpy.

    The line goes through the tip along the tip frame's z axis; that axis is
    found as the displacement to a point 1 m further along it.
    """
    distances = []
    for q in q_samples:
        x = robot.fkm(q)
        tip = point(translation(x))
        ahead = point(translation(x * (1 + 0.5 * E_ * k_)))
        direction = ahead - tip
        distances.append(np.linalg.norm(np.cross(SPHERE_CENTRE - tip, direction)))
    return np.array(distances)


def segment_end(s):
    return STEPS_PER_TARGET * (s + 1)


# -------------------------------------------------------------- the runs --

@pytest.fixture(scope="module")
def planes():
    return load("vs050_plane_constraints")


@pytest.fixture(scope="module")
def sphere():
    return load("vs050_entry_sphere_constraint")


@pytest.fixture(scope="module")
def plane_run(planes):
    return planes.simulate()


@pytest.fixture(scope="module")
def sphere_run(sphere):
    return sphere.simulate()


@pytest.fixture(scope="module")
def hold_run(sphere):
    return sphere.simulate_hold()


@pytest.fixture(scope="module")
def plane_tips(robot, plane_run):
    return tip_positions(robot, plane_run.q)


@pytest.fixture(scope="module")
def sphere_tips(robot, sphere_run):
    return tip_positions(robot, sphere_run.q)


@pytest.fixture(scope="module")
def sphere_distances(robot, sphere_run):
    return shaft_distances(robot, sphere_run.q)


# ------------------------------------------------------ model and record --

def test_shaft_is_the_tool_z_axis(robot):
    """The line the sphere test uses is the shaft: flange to tip, 20 cm."""
    q = VS050RobotDH.INITIAL_Q
    x = robot.fkm(q)
    tip = point(translation(x))
    # raw_fkm(q, 5) is the last joint's frame; fkm(q, 5) would add the effector.
    flange = point(translation(robot.get_reference_frame() * robot.raw_fkm(q, 5)))
    along_z = point(translation(x * (1 + 0.5 * E_ * k_))) - tip
    assert np.linalg.norm(tip - flange) == pytest.approx(SHAFT_LENGTH, abs=1e-12)
    assert np.allclose((tip - flange) / SHAFT_LENGTH, along_z, atol=1e-12)


@pytest.mark.parametrize("run_name, targets", [("plane_run", PLANE_TARGETS),
                                               ("sphere_run", SPHERE_TARGETS)])
def test_run_covers_four_targets_of_4_s(request, run_name, targets):
    run = request.getfixturevalue(run_name)
    samples = 4 * STEPS_PER_TARGET + 1
    assert run.q.shape == (samples, 6)
    assert run.u.shape == (samples - 1, 6)
    assert np.allclose(run.time, TAU * np.arange(samples))
    assert np.allclose(run.q[0], VS050RobotDH.INITIAL_Q)
    assert list(run.segment_ends) == [segment_end(s) for s in range(4)]
    assert np.allclose(run.targets, targets)
    # The recorded tip and task error are what the model gives for q.
    tips = tip_positions(VS050RobotDH.kinematics(), run.q)
    assert np.allclose(run.tip, tips, atol=1e-12)
    tracked = np.minimum(np.arange(samples) // STEPS_PER_TARGET, 3)
    assert np.allclose(run.task_error, tips - targets[tracked], atol=1e-12)


# ---------------------------------------------------------- plane task --

def test_recorded_plane_distances_match_the_cube(plane_run, plane_tips):
    """The scripts' planes are the cube's faces with inward normals."""
    assert np.allclose(plane_run.distances, cube_distances(plane_tips), atol=1e-12)


def test_tip_never_leaves_the_cube(plane_tips):
    distances = cube_distances(plane_tips)
    worst = distances.min(axis=0)
    assert np.all(worst >= -CONSTRAINT_TOLERANCE), (
        f"smallest signed distance per face [m]: {worst}")


@pytest.mark.parametrize("segment", range(4))
def test_segment_ends_at_the_reachable_point(plane_tips, segment):
    """Outside targets: the cube's nearest point; inside targets: the target."""
    target = PLANE_TARGETS[segment]
    nearest = np.clip(target, CUBE_LOW, CUBE_HIGH)
    tip = plane_tips[segment_end(segment)]
    error = np.linalg.norm(tip - nearest)
    where = "inside" if np.array_equal(nearest, target) else "outside"
    assert error <= END_POINT_TOLERANCE, (
        f"segment {segment + 1} (target {where} the cube): tip {tip} is "
        f"{error:.2e} m from {nearest}")


def test_targets_are_the_expected_mix(planes, plane_run):
    """Three targets lie outside the cube, the third is its centre; the
    script's own expected end points agree with clipping."""
    outside = [not np.array_equal(np.clip(t, CUBE_LOW, CUBE_HIGH), t)
               for t in PLANE_TARGETS]
    assert outside == [True, True, False, True]
    assert np.allclose(plane_run.expected_ends,
                       np.clip(PLANE_TARGETS, CUBE_LOW, CUBE_HIGH))


# --------------------------------------------------------- sphere task --

def test_recorded_shaft_distance_matches_geometry(sphere_run, sphere_distances):
    assert np.allclose(sphere_run.shaft_distance, sphere_distances, atol=1e-12)


def test_reported_start_matches_geometry(robot, sphere_run):
    initial = shaft_distances(robot, [VS050RobotDH.INITIAL_Q])[0]
    assert sphere_run.starts_inside == bool(initial <= SPHERE_RADIUS)
    assert sphere_run.shaft_distance[0] == pytest.approx(initial, abs=1e-12)


def test_distance_shrinks_until_inside(sphere_run, sphere_distances):
    """Starting outside, the VFI (negative right-hand side) forces the
    distance down at every step until the line is inside the sphere."""
    if sphere_distances[0] <= SPHERE_RADIUS:
        pytest.skip("the shaft starts inside the sphere")
    inside = np.flatnonzero(sphere_distances <= SPHERE_RADIUS)
    assert len(inside), "the shaft's line never entered the sphere"
    entry = inside[0]
    assert sphere_run.entry_index == entry
    assert np.all(np.diff(sphere_distances[:entry + 1]) < 0)


def test_shaft_stays_inside_once_inside(sphere_distances):
    inside = np.flatnonzero(sphere_distances <= SPHERE_RADIUS)
    assert len(inside), "the shaft's line never entered the sphere"
    worst = sphere_distances[inside[0]:].max()
    assert worst <= SPHERE_RADIUS + CONSTRAINT_TOLERANCE, (
        f"largest distance after entering: {worst:.9f} m")


def test_vfi_alone_brings_the_line_to_the_sphere(robot, sphere, hold_run):
    """With the tip told to stay put, only the VFI moves the robot: the
    distance shrinks at every step, under the VFI's exponential bound
    sqrt(D_safe + (D(0) - D_safe) exp(-eta_d t)), towards the radius."""
    distances = shaft_distances(robot, hold_run.q)
    assert np.allclose(hold_run.shaft_distance, distances, atol=1e-12)
    assert np.all(np.diff(distances) < 0)
    eta_d = hold_run.parameters.vfi_gain
    excess = distances[0] ** 2 - SPHERE_RADIUS ** 2
    bound = np.sqrt(SPHERE_RADIUS ** 2 + excess * np.exp(-eta_d * hold_run.time))
    assert np.all(distances <= bound + CONSTRAINT_TOLERANCE)
    assert np.allclose(sphere.entry_bound(hold_run), bound, atol=1e-12)
    assert distances.min() >= SPHERE_RADIUS - CONSTRAINT_TOLERANCE


@pytest.mark.parametrize("segment", range(4))
def test_every_target_is_reached(sphere_tips, segment):
    tip = sphere_tips[segment_end(segment)]
    error = np.linalg.norm(tip - SPHERE_TARGETS[segment])
    assert error <= END_POINT_TOLERANCE, (
        f"segment {segment + 1}: tip {tip} is {error:.2e} m from its target")


# -------------------------------------------------------- command line --

SCRIPTS = [pytest.param(PLANE_SCRIPT, id="plane"),
           pytest.param(SPHERE_SCRIPT, id="sphere")]
FIGURES = {PLANE_SCRIPT: {"vs050_plane_task_error.png", "vs050_plane_distances.png"},
           SPHERE_SCRIPT: {"vs050_sphere_task_error.png",
                           "vs050_sphere_shaft_distance.png"}}


def run_script(script, *arguments, cwd):
    """Run a script as a reader would, from another folder, without a display."""
    environment = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, str(script), *arguments], cwd=cwd,
                          env=environment, capture_output=True, text=True,
                          timeout=120)


def assert_clean_failure(result, message):
    assert result.returncode != 0
    assert "Traceback" not in result.stderr, result.stderr
    assert message in result.stderr, result.stderr


@pytest.mark.parametrize("script", SCRIPTS)
def test_help(script, tmp_path):
    result = run_script(script, "--help", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "--figures DIR" in result.stdout


@pytest.mark.parametrize("script", SCRIPTS)
def test_bad_arguments_fail_cleanly(script, tmp_path):
    a_file = tmp_path / "a_file.txt"
    a_file.write_text("not a folder")
    assert_clean_failure(run_script(script, "--frobnicate", cwd=tmp_path),
                         "unrecognized arguments: --frobnicate")
    assert_clean_failure(run_script(script, "--figures", str(a_file), cwd=tmp_path),
                         "exists and is not a folder")
    assert_clean_failure(run_script(script, "--figures", str(a_file / "sub"),
                                    cwd=tmp_path),
                         "cannot create it")
    assert_clean_failure(run_script(script, "--gain", "-1", cwd=tmp_path),
                         "must be a finite number > 0")
    # Accepted by the parser, refused by quadprog: still no traceback.
    assert_clean_failure(run_script(script, "--damping", "1e-30", cwd=tmp_path),
                         "the QP cannot be solved")


@pytest.mark.parametrize("script", SCRIPTS)
def test_figures_are_written(script, tmp_path):
    folder = tmp_path / "new" / "figures"
    result = run_script(script, "--figures", str(folder), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    written = {path.name for path in folder.iterdir()}
    assert written == FIGURES[script]
    for name in written:
        assert (folder / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("script", SCRIPTS)
def test_without_a_display_nothing_is_shown_and_it_says_so(script, tmp_path):
    result = run_script(script, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "no figure was shown" in result.stdout
    assert "--figures DIR" in result.stdout
    assert not list(tmp_path.iterdir())
