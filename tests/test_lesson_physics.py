"""The lesson's physics claims, checked on the lesson's own simulated data.

The lesson notebook is run here cell by cell in one IPython shell, from its
own folder, leaving out only the animation cells (they draw, they compute
nothing later cells use). The tests then read the recorded trajectories by
the names the lesson gives them and recompute every distance from q with
the robot model, instead of trusting the lesson's own distance signals.
"""
import os
from math import pi
from pathlib import Path

import matplotlib.pyplot as plt
import nbformat
import numpy as np
import pytest
from dqrobotics import Ad, E_, P, cross, i_, j_, norm, rotation, translation, vec4
from dqrobotics.robot_control import ControlObjective, DQ_ClassicQPController
from dqrobotics.robot_modeling import DQ_Kinematics
from dqrobotics.solvers import DQ_QuadprogSolver
from IPython.core.interactiveshell import InteractiveShell

from robots import SevenDofPlanarRobotDH

LESSON = Path(__file__).resolve().parents[1] / "notebooks" / "dq8_optimization_based_robot_control.ipynb"

# Tolerances, with their reasons.
# The QP solver (quadprog) solves to about machine precision; the closed
# form is a 7x7 linear solve: they agree far below 1e-8.
SOLVER_TOLERANCE = 1e-8
# Joint limits: with q_{k+1} = q_k + tau u and tau * eta_JL <= 1 the
# discrete-time update cannot cross a limit; only the solver's round-off
# remains.
JOINT_LIMIT_TOLERANCE = 1e-9
# VFIs bound the distance's first-order change; over one step of 0.01 s the
# neglected second-order term is below a tenth of a millimetre here.
DISTANCE_TOLERANCE = 1e-4   # m
# 4 s at gain 10 leaves an exponentially small error where the target can
# be reached; 1 mm is far above it and far below any visible miss.
TARGET_TOLERANCE = 1e-3     # m


@pytest.fixture(scope="module")
def lesson():
    """The lesson's variables after running all its non-animation cells."""
    notebook = nbformat.read(LESSON, as_version=4)
    shell = InteractiveShell.instance()
    cwd = os.getcwd()
    os.chdir(LESSON.parent)   # as nbval and the book run it
    try:
        for index, cell in enumerate(notebook.cells):
            if cell.cell_type != "code" or "nbval-ignore-output" in cell.metadata.get("tags", []):
                continue
            result = shell.run_cell(cell.source, silent=True)
            plt.close("all")
            if not result.success:
                raise RuntimeError(f"lesson code cell {index} failed: "
                                   f"{result.error_in_exec or result.error_before_exec!r}")
    finally:
        os.chdir(cwd)
    return shell.user_ns


def samples(lesson, prefix):
    times, q = np.asarray(lesson[f"{prefix}_times"]), np.asarray(lesson[f"{prefix}_q"])
    np.testing.assert_allclose(times, 0.01 * np.arange(401), atol=1e-12)   # t = 0 ... 4 s
    assert q.shape == (401, 7)
    return times, q


def position(x):
    return vec4(translation(x))[1:]


# Section 4 ------------------------------------------------------------------

def test_unconstrained_qp_equals_the_closed_form_in_the_lesson(lesson):
    np.testing.assert_allclose(lesson["u_qp"], lesson["u_closed_form"], atol=SOLVER_TOLERANCE)
    assert np.linalg.norm(lesson["u_qp"]) > 1e-3, "compare at a configuration that moves"


def test_unconstrained_qp_equals_the_damped_pseudo_inverse():
    # Independently of the lesson: -eta (J^T J + lambda^2 I)^-1 J^T x_tilde,
    # with DQ Robotics' error x_tilde = vec4(t - t_d).
    robot = SevenDofPlanarRobotDH.kinematics()
    solver = DQ_QuadprogSolver()
    controller = DQ_ClassicQPController(robot, solver)
    controller.set_control_objective(ControlObjective.Translation)
    eta, damping = 10.0, 1.0
    controller.set_gain(eta)
    controller.set_damping(damping)
    td = 7 * j_
    for q in np.random.default_rng(4).uniform(-pi, pi, size=(10, 7)):
        x = robot.fkm(q)
        Jt = DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q), x)
        error = vec4(translation(x) - td)
        closed = -eta * np.linalg.solve(Jt.T @ Jt + damping ** 2 * np.eye(7), Jt.T @ error)
        push_through = -eta * Jt.T @ np.linalg.solve(Jt @ Jt.T + damping ** 2 * np.eye(4), error)
        u = controller.compute_setpoint_control_signal(q, vec4(td))
        np.testing.assert_allclose(u, closed, atol=SOLVER_TOLERANCE)
        np.testing.assert_allclose(push_through, closed, atol=1e-10)


# Section 5 ------------------------------------------------------------------

def test_joint_limits_are_never_crossed(lesson):
    _, q = samples(lesson, "joint_limit")
    np.testing.assert_allclose(lesson["q_minus"], -pi / 8 * np.ones(7))
    np.testing.assert_allclose(lesson["q_plus"], pi / 8 * np.ones(7))
    assert np.all(q >= lesson["q_minus"] - JOINT_LIMIT_TOLERANCE)
    assert np.all(q <= lesson["q_plus"] + JOINT_LIMIT_TOLERANCE)
    np.testing.assert_allclose(q[0], np.zeros(7))


def test_joint_limits_stop_the_robot_short_of_the_target(lesson):
    _, q = samples(lesson, "joint_limit")
    robot = SevenDofPlanarRobotDH.kinematics()
    # The limits are active: a joint pressing on q+ closes the gap by at most
    # tau * eta_JL = 1 % per step, so after 400 steps it is within
    # (pi/8)(0.99)^400 = 0.0071 rad of it, and no nearer.
    pressing = q[-1] > pi / 8 - 0.01
    assert pressing.sum() >= 3, "the joint limits must be active, or they were not tested"
    gap = pi / 8 - q[-1][pressing]
    assert np.all(gap >= (pi / 8) * 0.99 ** 400 - 1e-6)
    remaining = np.linalg.norm(position(robot.fkm(q[-1])) - [0, 7, 0])
    assert remaining > 0.5, "with every joint within pi/8 the tip cannot reach 7 j"


# Section 8.1 ----------------------------------------------------------------

def test_walls_are_the_planes_y_equals_plus_and_minus_two_facing_the_robot(lesson):
    np.testing.assert_allclose(vec4(P(lesson["pi_top"])), [0, 0, -1, 0])
    np.testing.assert_allclose(vec4(lesson["pi_top"].D()), [-2, 0, 0, 0])
    np.testing.assert_allclose(vec4(P(lesson["pi_bottom"])), [0, 0, 1, 0])
    np.testing.assert_allclose(vec4(lesson["pi_bottom"].D()), [-2, 0, 0, 0])


def test_no_joint_ever_crosses_either_wall(lesson):
    _, q = samples(lesson, "wall")
    robot = SevenDofPlanarRobotDH.kinematics()
    np.testing.assert_allclose(q[0], 0.01 * np.ones(7))
    y = np.array([[position(robot.fkm(qk, i))[1] for i in range(7)] for qk in q])
    assert np.all(y <= 2 + DISTANCE_TOLERANCE), f"top wall crossed: max y = {y.max():.6f}"
    assert np.all(y >= -2 - DISTANCE_TOLERANCE), f"bottom wall crossed: min y = {y.min():.6f}"
    assert y.max() > 2 - 0.05, "the robot reaches towards 7 j, so it must press on the top wall"


# Section 8.2 ----------------------------------------------------------------

def shaft_line_distance(robot, q, p):
    """Distance from p to the line along the effector's x axis."""
    x = robot.fkm(q)
    direction = Ad(rotation(x), i_)
    line = direction + E_ * cross(translation(x), direction)
    moment = cross(p, direction) - line.D()
    return float(vec4(norm(moment))[0])


def test_shaft_line_stays_within_the_safe_distance_of_the_incision(lesson):
    _, q = samples(lesson, "sphere")
    robot = lesson["shaft_robot"]
    np.testing.assert_allclose(vec4(translation(robot.fkm(np.zeros(7)))), [0, 9, 0, 0], atol=1e-12)
    np.testing.assert_allclose(vec4(lesson["incision_point"]), [0, 0, 5, 0])
    d_safe = lesson["incision_safe_distance"]
    assert d_safe == pytest.approx(0.25)
    np.testing.assert_allclose(q[0], pi / 8 * np.ones(7))
    distances = np.array([shaft_line_distance(robot, qk, lesson["incision_point"]) for qk in q])
    assert distances.max() <= d_safe + DISTANCE_TOLERANCE, f"worst {distances.max():.6f} m"


def test_shaft_tip_reaches_the_target(lesson):
    _, q = samples(lesson, "sphere")
    tip = position(lesson["shaft_robot"].fkm(q[-1]))
    np.testing.assert_allclose(vec4(lesson["sphere_target"]), [0, -1, 4, 0])
    assert np.linalg.norm(tip - [-1, 4, 0]) < TARGET_TOLERANCE
