"""The lesson's physics claims, checked on the lesson's own simulated data.

The lesson notebook is run here cell by cell in one IPython shell, from its
own folder, leaving out only the animation cells (they draw, they compute
nothing later cells use). The tests then read the recorded trajectories by
the names the lesson gives them and recompute every distance from q with
the robot model, instead of trusting the lesson's own distance signals.
Every test of a constraint also asserts that the constraint was active, so
that it fails if the constraint stops acting, not only if it is broken.

Which test backs which claim of the lesson's prose:

Section 4 (the damped pseudo-inverse)
  "the QP solution, the closed form and the damped pseudo-inverse agree"
      test_unconstrained_qp_equals_the_closed_form_in_the_lesson,
      test_unconstrained_qp_equals_the_damped_pseudo_inverse
  "set_damping receives lambda^2" (checked at lambda = 0.5, where the two differ)
      test_set_damping_takes_lambda_squared,
      test_lesson_checks_set_damping_where_lambda_differs_from_its_square
  the helper translation_controller(robot, gain, damping) hands set_damping
  lambda^2 as it is, as the next chapter's helper does
      test_the_helper_passes_lambda_squared_as_the_chapters_does
Section 5 (joint limits)
  "every joint stays within its limits", joints 1-5 run up to q+
      test_joint_limits_are_never_crossed
  the target is out of reach; the gap closes 1 % per step
      test_joint_limits_stop_the_robot_short_of_the_target
  "at 4 s the robot has not stopped"
      test_joint_limit_run_is_still_moving_at_4_s
  the closest point within the limits, 1.4697 m, below the 4 s 1.5251 m
      test_closest_point_within_the_limits
  without the limits, joint 1 goes far beyond pi/8; the target, stretched
  and singular, is approached at eta sigma^2/(sigma^2 + lambda^2)
      test_without_limits_joint_one_leaves_them_and_the_approach_is_slow
  tau eta_JL > 1: the limit is crossed
      test_tau_eta_above_one_crosses_the_joint_limit
  the controller of the last experiment is analysed with its own gain and
  damping, not section 4's
      test_the_free_run_is_analysed_with_its_own_controller_settings
Section 6 (vector-field inequalities)
  a static entity makes the right-hand side negative only when the robot is
  on its wrong side; then qdot = 0 breaks the row
      test_a_static_wall_gives_a_negative_bound_only_on_its_wrong_side
Section 7 (distance Jacobians)
  central differences: the truncation error falls like h^2 down to
  h = 1e-5, the round-off error grows below it (above 1e-6 at h = 1e-8);
  at h = 1e-5 every Jacobian passes the threshold relative to |J|
      test_central_differences_truncation_then_round_off
  the robot line along i and the line j meet unless they are parallel
      test_the_lines_along_i_and_j_meet_unless_parallel
Section 8.1 (two walls)
  the walls are y = 2 and y = -2 with normals towards the robot
      test_walls_are_the_planes_y_equals_plus_and_minus_two_facing_the_robot
  "no joint ever crosses either wall"; the tip presses on the top wall, right
  under the target; the first links swing down towards the bottom wall
      test_no_joint_ever_crosses_either_wall
  the tip's row is active at almost every step; the bound d(0)(1 - tau eta_d)^k
      test_the_top_wall_row_is_active_and_its_bound_holds_at_4_s
  "to first order" only: one step shrinks a distance by more than
  tau eta_d = 1 % (1.18 % for the top wall at step 74, 1.40 % for the bottom)
      test_one_step_drops_exceed_the_first_order_bound
  without the VFIs the robot goes through the top wall
      test_without_the_walls_the_robot_goes_through_the_top_wall
  a flipped normal: the QP stays feasible; its rows demand that the
  (negative) distances grow towards zero and forbid nothing beyond the
  wall; the target beyond it pulls the arm through; the four runs agree up
  to the jump at 0.87 s, one step of more than a turn, and differ after it
      test_a_flipped_normal_lets_the_target_pull_the_robot_through_the_wall
  (where each run ends is set by round-off: tests/notebooks/test_lesson_claims.py
  checks that those numbers move when the start moves by 1e-9 rad, and that
  the prose says so)
  exercise 9's solution: a wall at x = -0.5 changes the motion, and the arm
  still curls up under the top wall without crossing any wall
      test_the_third_wall_of_exercise_9_changes_the_motion
Section 8.2 (entry sphere)
  the shaft line never leaves the safe sphere, and presses on its border;
  the sphere row is active at almost every step (356 of 400)
      test_shaft_line_stays_within_the_safe_distance_of_the_incision
  the line's point nearest the incision lies on the physical 2 m shaft
      test_the_point_nearest_the_incision_is_on_the_physical_shaft
  "the tip reaches the target"
      test_shaft_tip_reaches_the_target
  without the VFI the shaft line drifts about a metre away
      test_without_the_vfi_the_shaft_line_drifts_away
"""
import inspect
from math import pi

import numpy as np
import pytest
from dqrobotics import Ad, E_, P, cross, i_, j_, norm, rotation, translation, vec4
from dqrobotics.robot_control import ControlObjective, DQ_ClassicQPController
from dqrobotics.robot_modeling import DQ_Kinematics
from dqrobotics.solvers import DQ_QuadprogSolver

from conftest import LESSON
from notebook_cells import run_cells

from robots import SevenDofPlanarRobotDH

TAU = 0.01

# Tolerances, with their reasons.
# The QP solver (quadprog) solves to about machine precision; the closed
# form is a 7x7 linear solve: they agree far below 1e-8.
SOLVER_TOLERANCE = 1e-8
# Joint limits: with q_{k+1} = q_k + tau u and tau * eta_JL <= 1 the
# discrete-time update cannot cross a limit (the row is linear in q, there
# is no second-order term); only the solver's round-off remains.
JOINT_LIMIT_TOLERANCE = 1e-9
# Workspace constraints (walls, entry sphere): no tolerance. A VFI bounds
# only the first-order change of a distance, tau J_d u; the robot then moves
# a finite step and the forward kinematics is curved, so the distance
# reached differs from the prediction by about (1/2) tau^2 |u|^2 L for a
# point at lever L. That term is not small here: the lesson's arm turns at
# up to 24 rad/s in the wall run (6.3 rad/s in the sphere run) with levers
# of up to 7 m, and the wall run misses its first-order prediction by up to
# 38 mm in one step (the lesson prints it). So no tolerance follows from the
# second-order term, and none is needed: the lesson claims its runs never
# cross, and they keep real margins (the nearest joint stays 38.1 mm from
# the top wall, the shaft line 2.7 mm inside the sphere). The tests assert
# exactly that claim.
# A row counts as active when the command meets it with equality up to the
# solver's round-off (measured: slack down to -6e-14).
ACTIVE_SLACK = 1e-9
# 4 s at gain 10 leaves an exponentially small error where the target can
# be reached; 1 mm is far above it and far below any visible miss.
TARGET_TOLERANCE = 1e-3     # m


@pytest.fixture(scope="module")
def lesson():
    """The lesson's variables after running all its cells but the replays."""
    return run_cells(LESSON).namespace


def samples(lesson, prefix):
    times, q = np.asarray(lesson[f"{prefix}_times"]), np.asarray(lesson[f"{prefix}_q"])
    np.testing.assert_allclose(times, TAU * np.arange(401), atol=1e-12)   # t = 0 ... 4 s
    assert q.shape == (401, 7)
    return times, q


def commands(q):
    """The command of each step, from q_{k+1} = q_k + tau u_k."""
    return np.diff(q, axis=0) / TAU


def position(x):
    return vec4(translation(x))[1:]


def frame_y(robot, q):
    """y of the seven joint frames (the ends of links 1 ... 7) at q."""
    return np.array([position(robot.fkm(q, i))[1] for i in range(7)])


def translation_controller(robot, solver, damping=1.0):
    controller = DQ_ClassicQPController(robot, solver)
    controller.set_control_objective(ControlObjective.Translation)
    controller.set_gain(10.0)
    controller.set_damping(damping)
    return controller


# Section 4 ------------------------------------------------------------------

def test_unconstrained_qp_equals_the_closed_form_in_the_lesson(lesson):
    np.testing.assert_allclose(lesson["u_qp"], lesson["u_closed_form"], atol=SOLVER_TOLERANCE)
    assert np.linalg.norm(lesson["u_qp"]) > 1e-3, "compare at a configuration that moves"


def closed_form(Jt, error, eta, damping_value):
    return -eta * np.linalg.solve(Jt.T @ Jt + damping_value * np.eye(7), Jt.T @ error)


def test_unconstrained_qp_equals_the_damped_pseudo_inverse():
    # Independently of the lesson: -eta (J^T J + lambda^2 I)^-1 J^T x_tilde,
    # with DQ Robotics' error x_tilde = vec4(t - t_d), at lambda = 0.5.
    robot = SevenDofPlanarRobotDH.kinematics()
    solver = DQ_QuadprogSolver()
    eta, damping_factor = 10.0, 0.5
    controller = translation_controller(robot, solver, damping=damping_factor ** 2)
    td = 7 * j_
    for q in np.random.default_rng(4).uniform(-pi, pi, size=(10, 7)):
        x = robot.fkm(q)
        Jt = DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q), x)
        error = vec4(translation(x) - td)
        closed = closed_form(Jt, error, eta, damping_factor ** 2)
        push_through = -eta * Jt.T @ np.linalg.solve(Jt @ Jt.T + damping_factor ** 2 * np.eye(4), error)
        u = controller.compute_setpoint_control_signal(q, vec4(td))
        np.testing.assert_allclose(u, closed, atol=SOLVER_TOLERANCE)
        np.testing.assert_allclose(push_through, closed, atol=1e-10)


def test_set_damping_takes_lambda_squared():
    # At lambda = 0.5, lambda^2 = 0.25 != lambda: the two readings give
    # different commands, and only lambda^2 matches set_damping(0.25).
    robot = SevenDofPlanarRobotDH.kinematics()
    solver = DQ_QuadprogSolver()
    damping_factor = 0.5
    controller = translation_controller(robot, solver, damping=damping_factor ** 2)
    q = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.6, 0.2])
    x = robot.fkm(q)
    Jt = DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q), x)
    error = vec4(translation(x) - 7 * j_)
    u = controller.compute_setpoint_control_signal(q, vec4(7 * j_))
    as_lambda_squared = closed_form(Jt, error, 10.0, damping_factor ** 2)
    as_lambda = closed_form(Jt, error, 10.0, damping_factor)
    np.testing.assert_allclose(u, as_lambda_squared, atol=SOLVER_TOLERANCE)
    assert np.abs(u - as_lambda).max() > 1e-2, "the check must tell lambda from lambda^2"


def test_the_helper_passes_lambda_squared_as_the_chapters_does(lesson):
    # Issue 36, item 8: the lesson's translation_controller squared its
    # damping argument, the chapter's passes it to set_damping as it is, as
    # DQ Robotics and the homework's DEFAULTS.damping do: a student copying
    # one into the other got lambda^2 = 1e-4 for 0.01. Now both take
    # lambda^2, with the same signature and the same docstring.
    import ast

    import nbformat
    from conftest import GOING_FURTHER

    def helper(path):
        for cell in nbformat.read(path, as_version=4).cells:
            if cell.cell_type == "code" and "def translation_controller(" in cell.source:
                tree = ast.parse(cell.source)
                return next(node for node in tree.body if isinstance(node, ast.FunctionDef)
                            and node.name == "translation_controller")
        raise AssertionError(f"{path.name} defines no translation_controller")
    ours, theirs = helper(LESSON), helper(GOING_FURTHER)
    assert ast.dump(ours.args) == ast.dump(theirs.args)
    assert ast.get_docstring(ours).startswith(ast.get_docstring(theirs).rstrip("."))
    robot = SevenDofPlanarRobotDH.kinematics()
    for damping in (0.25, 0.01, 1e-4):
        assert lesson["translation_controller"](robot, 10.0, damping).get_damping() == damping
    assert lesson["translation_controller"](robot).get_damping() == 1.0
    assert lesson["half_damping_controller"].get_damping() == lesson["half_damping"] ** 2


def test_lesson_checks_set_damping_where_lambda_differs_from_its_square(lesson):
    half = lesson["half_damping"]
    assert abs(half - half ** 2) > 0.1, "at lambda = 1 the check cannot fail"
    J = lesson["J"]
    np.testing.assert_allclose(lesson["H_half"], J.T @ J + half ** 2 * np.eye(7), atol=1e-12)
    assert np.abs(lesson["H_half"] - (J.T @ J + half * np.eye(7))).max() > 0.1


# Section 5 ------------------------------------------------------------------

def test_joint_limits_are_never_crossed(lesson):
    _, q = samples(lesson, "joint_limit")
    np.testing.assert_allclose(lesson["q_minus"], -pi / 8 * np.ones(7))
    np.testing.assert_allclose(lesson["q_plus"], pi / 8 * np.ones(7))
    assert np.all(q >= lesson["q_minus"] - JOINT_LIMIT_TOLERANCE)
    assert np.all(q <= lesson["q_plus"] + JOINT_LIMIT_TOLERANCE)
    np.testing.assert_allclose(q[0], np.zeros(7))
    # Active: joints 1-5 end within 0.01 rad of q+ (the prose: "run up to it").
    assert np.all(q[-1, :5] > pi / 8 - 0.01), "the limits must be approached, or they were not tested"


def test_joint_limits_stop_the_robot_short_of_the_target(lesson):
    _, q = samples(lesson, "joint_limit")
    robot = SevenDofPlanarRobotDH.kinematics()
    # A joint pressing on q+ closes the gap by at most tau * eta_JL = 1 % per
    # step, so after 400 steps it is within (pi/8)(0.99)^400 = 0.0071 rad of
    # it, and no nearer.
    gap = pi / 8 - q[-1, :5]
    np.testing.assert_allclose(gap, (pi / 8) * 0.99 ** 400, rtol=1e-6)
    remaining = np.linalg.norm(position(robot.fkm(q[-1])) - [0, 7, 0])
    assert remaining == pytest.approx(1.5251, abs=1e-4)


def test_joint_limit_run_is_still_moving_at_4_s(lesson):
    _, q = samples(lesson, "joint_limit")
    u_last = commands(q)[-1]
    gap_before = pi / 8 - q[-2, :5]
    # Joints 1-5 still move at eta_JL times their gap: 1 % of it per step.
    np.testing.assert_allclose(u_last[:5], 1.0 * gap_before, rtol=1e-6)
    assert np.all(u_last[:5] > 5e-3)


def test_closest_point_within_the_limits(lesson):
    robot = SevenDofPlanarRobotDH.kinematics()
    q_best = np.asarray(lesson["q_best"])
    assert np.all(np.abs(q_best) <= pi / 8 + 1e-12)

    def squared_distance(q):
        return float(np.sum((position(robot.fkm(q)) - [0, 7, 0]) ** 2))

    best = np.sqrt(squared_distance(q_best))
    assert best == pytest.approx(1.4697, abs=1e-4)
    # A minimum in the box, by central differences (not the lesson's gradient):
    # zero derivative inside the limits, pointing outwards on q+.
    h = 1e-6
    gradient = np.array([(squared_distance(q_best + h * e) - squared_distance(q_best - h * e)) / (2 * h)
                         for e in np.eye(7)])
    on_limit = np.isclose(q_best, pi / 8)
    assert on_limit[:5].all() and not on_limit[5:].any()
    assert np.all(gradient[on_limit] < -0.1)
    np.testing.assert_allclose(gradient[~on_limit], 0, atol=1e-4)
    # No sampled configuration in the box does better (a coarse global check).
    grid = np.random.default_rng(8).uniform(-pi / 8, pi / 8, size=(2000, 7))
    phi = np.cumsum(grid, axis=1)
    tips = np.stack([np.cos(phi).sum(1), np.sin(phi).sum(1)], axis=1)
    assert np.linalg.norm(tips - [0, 7], axis=1).min() > best


def test_without_limits_joint_one_leaves_them_and_the_approach_is_slow():
    robot = SevenDofPlanarRobotDH.kinematics()
    solver = DQ_QuadprogSolver()
    controller = translation_controller(robot, solver)
    q = np.zeros(7)
    for _ in range(400):
        q = q + TAU * controller.compute_setpoint_control_signal(q, vec4(7 * j_))
    assert q[0] > 3 * pi / 8
    remaining = np.linalg.norm(position(robot.fkm(q)) - [0, 7, 0])
    assert remaining == pytest.approx(0.0236, abs=1e-4)
    sigma = np.linalg.svd(DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q), robot.fkm(q)),
                          compute_uv=False)
    assert 10 * sigma[1] ** 2 / (sigma[1] ** 2 + 1) < 0.3, "the last approach is slow"


def test_tau_eta_above_one_crosses_the_joint_limit(lesson):
    assert TAU * lesson["fast_limit_gain"] > 1
    q = np.asarray(lesson["fast_limit_q"])
    beyond = np.maximum(q - pi / 8, -pi / 8 - q).max()
    assert beyond > 1e-3, f"the limit should be crossed, by {beyond:.2e} rad only"


def test_the_free_run_is_analysed_with_its_own_controller_settings(lesson):
    controller = lesson["free_controller"]
    assert (controller.get_gain(), controller.get_damping()) == (10.0, 1.0)
    assert (lesson["free_gain"], lesson["free_damping"]) == (10.0, 1.0)
    sigma = lesson["sigma"][1]
    assert lesson["rate"] == pytest.approx(10.0 * sigma**2 / (sigma**2 + 1.0), rel=1e-12)


# Section 6 ------------------------------------------------------------------

def test_a_static_wall_gives_a_negative_bound_only_on_its_wrong_side(lesson):
    robot = SevenDofPlanarRobotDH.kinematics()
    wall = lesson["wall_x6"]                     # x = 6, allowed side x < 6
    np.testing.assert_allclose(vec4(P(wall)), [0, -1, 0, 0])
    np.testing.assert_allclose(vec4(wall.D()), [-6, 0, 0, 0])

    def tip_bound(q):
        x = robot.fkm(q)
        return 1.0 * (6 - position(x)[0])        # eta_d d with eta_d = 1, zeta = 0
    assert tip_bound(np.zeros(7)) == pytest.approx(-1.0)
    assert lesson["d_stretched"] == pytest.approx(-1.0)
    # On the allowed side the same static wall's bound is positive: qdot = 0 is allowed.
    assert tip_bound(np.full(7, 0.3)) > 0


# Section 7 ------------------------------------------------------------------

def test_central_differences_truncation_then_round_off(lesson):
    # Section 7's q, where section 5 left the robot (later cells reuse the name q).
    numerical, checks, q = lesson["numerical_jacobian"], lesson["checks"], lesson["joint_limit_q"][-1]

    def worst(h):
        return max(np.abs(analytic - numerical(function, q, h)).max()
                   for _, analytic, function in checks)
    errors = {h: worst(h) for h in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)}
    assert inspect.signature(numerical).parameters["h"].default == 1e-5, "the lesson's h"
    # Truncation: about a hundredfold smaller per decade of h down to 1e-5.
    assert 50 < errors[1e-3] / errors[1e-4] < 200 and 20 < errors[1e-4] / errors[1e-5] < 200
    # Round-off: larger again below 1e-5, and above the old fixed 1e-6 at 1e-8.
    assert errors[1e-5] < errors[1e-6] < errors[1e-7] < errors[1e-8]
    assert errors[1e-8] > 1e-6
    assert min(errors, key=errors.get) == 1e-5
    # At the lesson's h, every analytic Jacobian is within 1e-6 max(1, |J|).
    for name, analytic, function in checks:
        difference = np.abs(analytic - numerical(function, q)).max()
        assert difference < 1e-6 * max(1.0, np.abs(analytic).max()), name
    # The threshold still tells a wrong Jacobian: a sign on one column.
    name, analytic, function = checks[6]
    wrong = analytic.copy()
    wrong[:, 2] *= -1
    assert np.abs(wrong - numerical(function, q)).max() > 1e-6 * max(1.0, np.abs(analytic).max())


def test_the_lines_along_i_and_j_meet_unless_parallel(lesson):
    from dqrobotics.utils import DQ_Geometry

    tip_line, world_j = lesson["tip_line"], lesson["l_dq"]
    section_7_q = lesson["joint_limit_q"][-1]
    assert DQ_Geometry.line_to_line_squared_distance(tip_line(section_7_q, i_), world_j) < 1e-20
    parallel = lesson["q_last_link_along_j"]
    direction = vec4(Ad(rotation(SevenDofPlanarRobotDH.kinematics().fkm(parallel)), i_))
    np.testing.assert_allclose(direction, [0, 0, 1, 0], atol=1e-12)
    distance = np.sqrt(DQ_Geometry.line_to_line_squared_distance(tip_line(parallel, i_), world_j))
    assert distance == pytest.approx(np.cos(pi / 4), abs=1e-9)    # the tip's x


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
    y = np.array([frame_y(robot, qk) for qk in q])
    assert np.all(y <= 2), f"top wall crossed: max y = {y.max():.6f}"
    assert np.all(y >= -2), f"bottom wall crossed: min y = {y.min():.6f}"
    # Active: the tip presses on the top wall, "just below y = 2 and right
    # under the target", after the first links swung down towards the bottom.
    assert y.max() > 2 - 0.05, "the robot reaches towards 7 j, so it must press on the top wall"
    tip_end = position(robot.fkm(q[-1]))
    assert abs(tip_end[0]) < 1e-3 and 1.95 < tip_end[1] < 2
    assert y.min() < -1, "the first links swing down towards the bottom wall"


def test_the_top_wall_row_is_active_and_its_bound_holds_at_4_s(lesson):
    _, q = samples(lesson, "wall")
    robot = SevenDofPlanarRobotDH.kinematics()
    u = commands(q)
    eta_d = 1.0
    active = 0
    for qk, uk in zip(q[:-1], u):
        # The tip's top-wall row: d = 2 - y, -J_d u <= eta_d d with J_d = -(row y of J_t).
        x = robot.fkm(qk)
        y_rate = (DQ_Kinematics.translation_jacobian(robot.pose_jacobian(qk), x) @ uk)[2]
        slack = eta_d * (2 - position(x)[1]) - y_rate
        assert slack > -ACTIVE_SLACK
        active += slack < ACTIVE_SLACK
    assert active >= 350, f"the tip's top-wall row was active at only {active} of 400 steps"
    d = 2 - np.array([position(robot.fkm(qk))[1] for qk in q])
    assert d[-1] >= d[0] * (1 - TAU * eta_d) ** 400
    assert d[-1] == pytest.approx(0.0381, abs=1e-4)


def test_one_step_drops_exceed_the_first_order_bound(lesson):
    _, q = samples(lesson, "wall")
    robot = SevenDofPlanarRobotDH.kinematics()
    y = np.array([frame_y(robot, qk) for qk in q])
    for name, distance in (("top", 2 - y), ("bottom", y + 2)):
        ratio = distance[1:] / distance[:-1]
        drop = 1 - ratio.min()
        assert drop > TAU * 1.0, f"{name}: the first-order bound held in every step"
        k, frame = np.unravel_index(np.argmin(ratio), ratio.shape)
        expected = {"top": (0.0118, 74), "bottom": (0.0140, 30)}[name]
        assert (round(drop, 4), k, frame) == (*expected, 6)


def test_the_third_wall_of_exercise_9_changes_the_motion(lesson):
    from robots.exercises.walls import joint_frame_distances

    robot = SevenDofPlanarRobotDH.kinematics()
    solver = DQ_QuadprogSolver()
    controller = translation_controller(robot, solver)
    walls = (lesson["pi_top"], lesson["pi_bottom"], i_ - 0.5 * E_)
    q = 0.01 * np.ones(7)
    run = [q]
    for _ in range(400):
        controller.set_inequality_constraint(*lesson["wall_constraint"](robot, q, walls, 1.0))
        q = q + TAU * controller.compute_setpoint_control_signal(q, vec4(7 * j_))
        run.append(q)
    without = lesson["wall_q"]
    assert min(joint_frame_distances(robot, qk, walls[2]).min() for qk in without) < -0.1
    closest = [min(joint_frame_distances(robot, qk, wall).min() for qk in run) for wall in walls]
    assert min(closest) > 0, "no joint frame crosses any of the three walls"
    assert closest[0] < 0.05, "the arm still presses on the top wall"


def test_without_the_walls_the_robot_goes_through_the_top_wall(lesson):
    robot = SevenDofPlanarRobotDH.kinematics()
    q = np.asarray(lesson["free_wall_q"])
    np.testing.assert_allclose(q[0], 0.01 * np.ones(7))
    y_end = frame_y(robot, q[-1])
    assert (y_end > 2).sum() == 5 and y_end[-1] > 6.9


def test_a_flipped_normal_lets_the_target_pull_the_robot_through_the_wall(lesson):
    robot = SevenDofPlanarRobotDH.kinematics()
    flipped = lesson["flipped_top"]
    np.testing.assert_allclose(vec4(P(flipped)), [0, 0, 1, 0])
    np.testing.assert_allclose(vec4(flipped.D()), [2, 0, 0, 0])
    q = np.asarray(lesson["flipped_q"])
    np.testing.assert_allclose(q[0], 0.01 * np.ones(7))
    # The QP stayed feasible: every command met all 14 rows of its step.
    for qk, uk in zip(q[:-1], commands(q)):
        W, w = lesson["wall_constraint"](robot, qk, (flipped, lesson["pi_bottom"]), 1.0)
        assert np.all(W @ uk - w <= 1e-9 * (1 + np.abs(w)))
    # At q(0) the flipped rows demand only that each (negative) distance grow
    # towards zero: bounds below zero, and qdot = 0 breaks them.
    W0, w0 = lesson["wall_constraint"](robot, q[0], (flipped, lesson["pi_bottom"]), 1.0)
    assert np.all(w0[::2] < 0)
    # The target beyond the wall pulls the tip through it at t = 0.03 s, in
    # each of the four runs (q(0) and three starts 1e-9 rad away), which agree
    # to the printed digits until the step at 0.87 s turns a joint by more
    # than a whole turn; after it they part.
    runs = [run for run, _ in lesson["flipped_runs"]]
    np.testing.assert_array_equal(runs[0], q)
    for run in runs:
        tip_y = np.array([position(robot.fkm(q_k))[1] for q_k in run])
        assert np.argmax(tip_y > 2) == 3, "the tip crosses y = 2 at t = 0.03 s"
        np.testing.assert_allclose(run[:88], runs[0][:88], atol=1e-4)
        speeds = np.abs(np.diff(run, axis=0)).max(axis=1) / TAU
        assert np.argmax(speeds > 100) == 87 and np.abs(run[88] - run[87]).max() > 2 * pi
        assert speeds[:87].max() < 100
        assert tip_y[87] > 6.9 and tip_y[88] < 2, "thrown back below the wall"
    ends = [frame_y(robot, run[-1])[-1] for run in runs]
    assert np.ptp(ends) > 0.01, f"the four runs end together: {ends}"
    # Frames 1 and 2 (1 m and 2 m from the base) cannot reach y = 2.
    assert all(frame_y(robot, q_k)[:2].max() < 2 for run in runs for q_k in run)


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
    assert distances.max() <= d_safe, f"worst {distances.max():.6f} m"
    # Active: the line presses towards the border (the lesson prints 0.2473) ...
    assert distances.max() > 0.9 * d_safe
    # ... and the command met the row with equality at almost every step
    # (the lesson prints 356 of 400).
    active = 0
    for qk, uk in zip(q[:-1], commands(q)):
        W, w = lesson["entry_sphere_constraint"](robot, qk, lesson["incision_point"], d_safe, 1.0)
        slack = (w - W @ uk)[0]
        assert slack > -ACTIVE_SLACK
        active += slack < ACTIVE_SLACK
    assert active >= 350, f"the entry-sphere row was active at only {active} of 400 steps"
    assert active == sum(lesson["sphere_active"])


def test_the_point_nearest_the_incision_is_on_the_physical_shaft(lesson):
    # The constraint is about the infinite line; the prose says the line's
    # point nearest p lies on the 2 m shaft from the first step on (at t = 0,
    # 1 cm beyond its base, on the collinear last link).
    _, q = samples(lesson, "sphere")
    robot = lesson["shaft_robot"]
    p = vec4(lesson["incision_point"])[1:]
    behind_tip = []
    for qk in q:
        x = robot.fkm(qk)
        direction = vec4(Ad(rotation(x), i_))[1:]
        behind_tip.append(-np.dot(p - position(x), direction))
    behind_tip = np.array(behind_tip)
    assert np.all((behind_tip[1:] >= 0) & (behind_tip[1:] <= 2))
    assert behind_tip[0] == pytest.approx(2.01, abs=0.005)


def test_shaft_tip_reaches_the_target(lesson):
    _, q = samples(lesson, "sphere")
    tip = position(lesson["shaft_robot"].fkm(q[-1]))
    np.testing.assert_allclose(vec4(lesson["sphere_target"]), [0, -1, 4, 0])
    assert np.linalg.norm(tip - [-1, 4, 0]) < TARGET_TOLERANCE


def test_without_the_vfi_the_shaft_line_drifts_away(lesson):
    robot = lesson["shaft_robot"]
    q = np.asarray(lesson["free_sphere_q"])
    np.testing.assert_allclose(q[0], pi / 8 * np.ones(7))
    distances = np.array([shaft_line_distance(robot, qk, lesson["incision_point"]) for qk in q])
    assert distances[10] > lesson["incision_safe_distance"], "out of the sphere within 0.1 s"
    assert distances[-1] == pytest.approx(1.0853, abs=1e-4)
    assert np.linalg.norm(position(robot.fkm(q[-1])) - [-1, 4, 0]) < TARGET_TOLERANCE


# The sweeps (the replays' parameter sliders) ---------------------------------
# Each test's docstring names the prose cell whose claims it checks; distances
# are recomputed from q with the robot model.

def sweep_runs(lesson, name, values):
    """The sweep's runs {value: q}, keyed as the lesson keys them."""
    runs = {round(float(value), 9): np.asarray(q) for value, q in lesson[name].items()}
    assert sorted(runs) == sorted(values)
    for q in runs.values():
        assert q.shape == (401, 7)
    return runs


def beyond_limits(q):
    """At each sample, how far the joint furthest out is beyond +-pi/8."""
    return np.maximum(q - pi / 8, -pi / 8 - q).max(axis=1)


def target_distance(robot, q):
    return np.linalg.norm(position(robot.fkm(q)) - [0, 7, 0])


def test_limit_sweep_up_to_tau_eta_one_keeps_the_limits_and_reaches_them_sooner(lesson):
    """s5-22: up to tau eta_JL = 1 the curve never rises above the
    line; at 0.01 it is still rising at 4 s (1.5251 m); from 0.1 on it reaches
    the line within the first second and the run ends 1.4697 m from the target."""
    robot = SevenDofPlanarRobotDH.kinematics()
    runs = sweep_runs(lesson, "limit_sweep_q", (0.01, 0.1, 0.5, 1.0, 1.5, 1.9))
    np.testing.assert_array_equal(runs[0.01], lesson["joint_limit_q"])
    for product, q in runs.items():
        # The run's rows have eta_JL = product / tau, every command keeps them,
        # and they act: some joint moves at exactly eta_JL times its gap.
        gain, u = product / TAU, commands(q)
        upper, lower = gain * (pi / 8 - q[:-1]), gain * (-pi / 8 - q[:-1])
        assert np.all(u <= upper + 1e-9) and np.all(u >= lower - 1e-9)
        pressing = np.isclose(u, upper, rtol=1e-6, atol=0) & (upper > 1e-4)
        assert pressing.any(), f"tau eta_JL = {product}: no row ever bound"
        if product > 1:
            continue
        beyond = beyond_limits(q)
        assert beyond.max() <= JOINT_LIMIT_TOLERANCE, f"tau eta_JL = {product}: crossed"
        if product >= 0.1:
            assert np.all(beyond[100:] > -1e-3), f"tau eta_JL = {product}: not on a limit after 1 s"
            assert target_distance(robot, q[-1]) == pytest.approx(1.4697, abs=1e-4)
    slow = beyond_limits(runs[0.01])
    assert np.all(np.diff(slow[-100:]) > 0) and slow[-1] < -5e-3, "at 0.01 still rising, below the line"
    assert target_distance(robot, runs[0.01][-1]) == pytest.approx(1.5251, abs=1e-4)


def test_limit_sweep_above_one_overshoots_the_limits(lesson):
    """s5-22: at 1.5 and 1.9 joints overshoot their limits, by up
    to 0.0076 and 0.0114 rad, at 39 and 162 of the 401 samples; the 1.5 run is
    the what-if's (s5-18) on its first second."""
    runs = sweep_runs(lesson, "limit_sweep_q", (0.01, 0.1, 0.5, 1.0, 1.5, 1.9))
    np.testing.assert_allclose(runs[1.5][:101], lesson["fast_limit_q"], atol=1e-12)
    for product, worst, count in ((1.5, 0.0076, 39), (1.9, 0.0114, 162)):
        beyond = beyond_limits(runs[product])
        assert beyond.max() == pytest.approx(worst, abs=1e-4)
        assert (beyond > 1e-9).sum() == count


def test_damping_sweep_trades_the_first_steps_for_the_last_centimetres(lesson):
    """s4-08: the smaller lambda^2, the nearer the tip is at 4 s
    (0.0001 m at 0.001, 0.0236 m at 1, 0.1208 m at 10) and the faster the
    joints turn (267 rad/s in the first steps at 0.001, 11.4 at 1, 3.3 at
    10); at 0.001 joint 1 ends at -4.710 rad, the long way round; no run
    has stopped at 4 s (tests/notebooks/test_lesson_claims.py runs them
    three times as long)."""
    robot = SevenDofPlanarRobotDH.kinematics()
    values = (0.001, 0.01, 0.1, 0.3, 1.0, 3.0, 10.0)
    runs = sweep_runs(lesson, "damping_sweep_q", values)
    finals, speeds = [], []
    for value in values:
        q = runs[value]
        np.testing.assert_allclose(q[0], np.zeros(7))
        # The unconstrained controller with set_damping(value): its first
        # command is the closed form with lambda^2 = value.
        x = robot.fkm(q[0])
        Jt = DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q[0]), x)
        expected = closed_form(Jt, vec4(translation(x) - 7 * j_), 10.0, value)
        np.testing.assert_allclose(commands(q)[0], expected, rtol=1e-6, atol=1e-6)
        finals.append(target_distance(robot, q[-1]))
        speeds.append(np.abs(commands(q)).max())
    assert np.all(np.diff(finals) > 0) and np.all(np.diff(speeds) < 0)
    for value, final, speed in ((0.001, 0.0001, 267), (1.0, 0.0236, 11.4), (10.0, 0.1208, 3.3)):
        k = values.index(value)
        assert finals[k] == pytest.approx(final, abs=1e-4)
        assert speeds[k] == pytest.approx(speed, abs=0.5 if speed > 100 else 0.05)
    for value in values:
        distance = lesson["damping_sweep_distance"][value]
        assert distance[-2] > distance[-1], f"lambda^2 = {value} has stopped at 4 s"
    first_steps = np.abs(commands(runs[0.001])).max(axis=1)
    assert first_steps.argmax() <= 2, "the violent part is the start, at the singular stretch"
    assert runs[0.001][-1, 0] == pytest.approx(-4.710, abs=5e-4)
    assert runs[0.001][-1, 0] == pytest.approx(pi / 2 - 2 * pi, abs=0.01), "pi/2, the long way round"
    assert abs(runs[1.0][-1, 0] - pi / 2) < 0.2


def wall_distances_of(robot, q):
    """(top, bottom): each joint frame's distance to y = 2 and y = -2, per sample."""
    y = np.array([frame_y(robot, q_k) for q_k in q])
    return 2 - y, y + 2


def test_wall_sweep_larger_gains_reach_the_top_wall_sooner_without_crossing(lesson):
    """s8-14: at 4 s the tip is 0.2786 m below the top wall at
    eta_d = 0.5 and 0.0381 m at 1; within 1 mm of it from t = 1.54 s at 5,
    0.44 s at 20, 0.25 s at 100; up to tau eta_d = 1 no joint crosses a wall."""
    robot = SevenDofPlanarRobotDH.kinematics()
    gains = (0.5, 1.0, 5.0, 20.0, 100.0, 150.0, 190.0)
    runs = sweep_runs(lesson, "wall_sweep_q", gains)
    np.testing.assert_array_equal(runs[1.0], lesson["wall_q"])
    tip_final, reached = {}, {}
    for gain in gains[:5]:
        q = runs[gain]
        np.testing.assert_allclose(q[0], 0.01 * np.ones(7))
        top, bottom = wall_distances_of(robot, q)
        # At contact the distance is zero to the solver's round-off (measured
        # down to -3e-15 m): no crossing.
        assert top.min() > -1e-12 and bottom.min() > 0, f"eta_d = {gain}: a wall crossed"
        tip = top[:, -1]
        tip_final[gain] = tip[-1]
        near = np.flatnonzero(tip < 1e-3)
        reached[gain] = TAU * near[0] if near.size else None
    assert tip_final[0.5] == pytest.approx(0.2786, abs=1e-4)
    assert tip_final[1.0] == pytest.approx(0.0381, abs=1e-4)
    finals = [tip_final[g] for g in gains[:5]]
    assert np.all(np.diff(finals) <= 1e-12), "a larger eta_d never ends further from the wall"
    assert reached[0.5] is None and reached[1.0] is None
    assert (reached[5.0], reached[20.0], reached[100.0]) == pytest.approx((1.54, 0.44, 0.25))


def test_wall_sweep_beyond_tau_eta_one_the_tip_crosses_between_the_frames(lesson):
    """s8-14: at eta_d = 150 the tip is 0.1115 m beyond the top wall
    at t = 0.03 s and bounces back; at 190 it crosses at every other step, 88
    samples, 0.1416 m at worst; the frames (every fourth step) miss all but
    the tiniest crossings."""
    robot = SevenDofPlanarRobotDH.kinematics()
    runs = sweep_runs(lesson, "wall_sweep_q", (0.5, 1.0, 5.0, 20.0, 100.0, 150.0, 190.0))
    for gain, worst, count in ((150.0, 0.1115, 4), (190.0, 0.1416, 88)):
        top, bottom = wall_distances_of(robot, runs[gain])
        nearest = top.min(axis=1)
        crossing = np.flatnonzero(nearest < -1e-9)
        assert len(crossing) == count and crossing[0] == 3
        assert -nearest.min() == pytest.approx(worst, abs=1e-4) and nearest.argmin() == 3
        assert nearest[4] > 0, "it bounces back"
        assert bottom.min() > 0
        shown = nearest[::4]                       # the replay's frames
        assert shown.min() > -1e-3, f"eta_d = {gain}: a frame shows a crossing of {-shown.min():.4f} m"
    crossing = np.flatnonzero(wall_distances_of(robot, runs[190.0])[0].min(axis=1) < -1e-9)
    assert np.all(crossing % 2 == 1), "190: every other step"
