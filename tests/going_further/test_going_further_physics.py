"""The physics claims of the chapter "Going further", checked on its own data.

The chapter notebook is run here cell by cell (tests/notebook_cells.py; the
replays are left out). The tests read the recorded trajectories by the names
the chapter gives them and recompute every distance from q, with the planar
arm's closed-form kinematics (the lesson's section 2) or the robot model,
instead of trusting the chapter's own helper functions. Every test of a
constraint also asserts that the constraint acted, so that it fails if the
constraint stops acting, not only if it is broken.

Which test backs which claim of the chapter's prose:

Section 1 (a link as a segment)
  with one VFI per joint frame, every joint frame stays outside the ball and
  the tip reaches the target, but link 3 passes through the ball's centre
      test_frame_vfis_keep_the_frames_out_while_a_link_goes_through_the_ball
  the point-to-segment Jacobian agrees with finite differences and with DQ
  Robotics' segment functions, in all three cases (start, inside, end)
      test_the_link_jacobian_is_right_in_all_three_cases,
      test_the_chapter_checked_all_three_cases
  with one VFI per link no link enters the ball; the rows acted (one at every
  step, link 3's at 280); the tip is still short of the target at 4 s
      test_link_vfis_keep_every_link_out
  (run three times as long: tests/notebooks/test_going_further_claims.py)
Section 2 (a moving wall)
  the residual is -v, as a finite difference in time says
      test_the_residual_of_the_descending_wall_is_minus_its_speed
  without the residual a joint frame goes behind the wall, deeper and deeper,
  towards v / eta_d (and never beyond it), while the wall moves (4 s; it
  stands still after)
      test_without_the_residual_the_wall_passes_into_the_arm,
      test_the_descending_wall_stops_at_4_s
  with the residual no joint frame is ever behind the wall, and a row is
  active at every step
      test_with_the_residual_the_arm_gives_way
Section 3 (constraints that conflict; the side wall never stops)
  the joint limits and the moving wall's margin make the QP infeasible at
  t = 1.99 s; quadprog says "constraints are inconsistent"; the frames are
  still far outside the margin then ((c), every row hard)
      test_the_hard_constraints_become_infeasible_while_the_wall_is_far
  the conflict is of rates: the rows of frames 3 and 4 each ask for more
  speed than the joint limits allow
      test_frames_three_and_four_ask_for_more_speed_than_the_limits_allow
  within the limits, frame 3 keeps x >= 2.0137 m, which the wall is 0.5 m
  from at 2.99 s and reaches at 3.49 s
      test_within_the_limits_frame_three_cannot_keep_the_margin
  where no row presses, the slack QP (quadratic and L1) gives the
  controller's command
      test_the_slack_qp_is_the_controllers_qp_where_nothing_conflicts
  (a) with slack on the collision rows the run never stops, the slack starts
  where (c) stopped, and a frame is behind the wall from 3.44 s, 0.5438 m at
  4 s, with the joint limits kept
      test_slack_on_the_collision_rows_lets_the_wall_into_the_arm
  (b) the layered pattern: the margin rows relaxed from 1.99 s, the hard rows
  (contact and joint limits) conflict at 2.49 s and the robot stops, never
  behind the wall (0.8596 m at the closest), within its limits
      test_the_layered_pattern_stops_where_its_hard_rows_conflict
  a stop is not safety against a wall that never stops: it reaches the
  stopped arm of (b) at 3.35 s and of (c) (1.2715 m away at its stop) at
  3.26 s, before 3.49 s; at other wall speeds too
      test_a_stop_is_not_safety_against_a_wall_that_never_stops
  (d) slack on the joint limits: the run never stops, a joint beyond its
  limit from 1.10 s, by up to 0.5738 rad, the margin kept
      test_slack_on_the_joint_limits_breaks_them
  rho changes how the runs end (15 s, settled): rho = 10 on the wall, rho =
  1000 0.4554 m (inside the margin by delta = lambda / rho = 0.0446), the L1
  penalty on the margin, no slack, the hard QP's run; the quadratic penalty
  with rho = 1000 used slack the hard QP did not need
      test_rho_changes_how_the_runs_end_and_the_l1_penalty_is_exact
Section 4 (sampled-time safety)
  the first-order VFI settles outside the keep-in sphere (10-s runs, at least
  5/eta_d after the tip first leaves at 1.60 s / 2.10 s, the last 2 s within
  3 % of the 2 s before); the exact form sqrt(R^2 + tau V^2 / eta_d) - R with
  each run's own V matches within 2 %; the approximation overestimates; a
  step half as long shrinks the excursion without removing it; V depends on
  tau
      test_the_first_order_vfi_settles_outside_the_sphere_as_the_exact_form_says,
      test_the_tip_speed_is_measured_on_the_motion
  the look-ahead (backtracking alpha u, alpha in [0, 1], a joint-speed limit)
  keeps every sample inside, shortened 842 of 1000 steps, the speed limit
  acted, the tip still follows the target
      test_the_look_ahead_keeps_every_sample_inside
  the look-ahead ends at every step at tau = 0.08 s (and 0.04 s, 1 s = 1/eta_d),
  every sample inside, where the first-order VFI leaves by 49.67 mm
      test_the_look_ahead_ends_at_every_step_with_a_long_tau
"""
from math import pi

import numpy as np
import pytest
from dqrobotics import E_, cross, i_, j_, k_, translation, vec4
from dqrobotics.robot_modeling import DQ_Kinematics
from dqrobotics.utils import DQ_Geometry

from conftest import GOING_FURTHER
from notebook_cells import run_cells

TAU = 0.01
STEPS = 400
N = 7
# The QP solver (quadprog) solves to about machine precision: a row met with
# equality leaves a slack of order 1e-14; 1e-9 is far above it.
ACTIVE_SLACK = 1e-9
# Joint limits with tau * eta_JL <= 1 are never crossed in discrete time (the
# lesson's section 5); only the solver's round-off remains.
JOINT_LIMIT_TOLERANCE = 1e-9


@pytest.fixture(scope="module")
def chapter():
    """The chapter's variables after running all its cells but the replays."""
    return run_cells(GOING_FURTHER).namespace


def planar_frames(q):
    """(x, y) of the base and of the 7 joint frames of the planar arm (1 m
    links), from the closed form phi_i = theta_1 + ... + theta_i."""
    phi = np.cumsum(q)
    return np.vstack([[0.0, 0.0], np.cumsum(np.c_[np.cos(phi), np.sin(phi)], axis=0)])


def segment_distance(a, b, p):
    s = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return np.linalg.norm(p - (a + s * (b - a)))


def ball_distances(q_samples, centre):
    """Distances from centre to every joint frame and to every link."""
    frames, links = [], []
    for q in q_samples:
        points = planar_frames(q)
        frames.append(np.linalg.norm(points[1:] - centre, axis=1))
        links.append([segment_distance(points[k], points[k + 1], centre) for k in range(N)])
    return np.array(frames), np.array(links)


def samples(chapter, name, length=STEPS + 1):
    q = np.asarray(chapter[name])
    assert q.shape == (length, N), f"{name} has shape {q.shape}"
    return q


def active_steps(constraint, q_samples, tau=TAU):
    """(steps, rows): the rows each command met with equality."""
    active = []
    for k in range(len(q_samples) - 1):
        W, w = constraint(q_samples[k], k * tau)
        u = (q_samples[k + 1] - q_samples[k]) / tau
        active.append(w - W @ u < ACTIVE_SLACK)
    return np.array(active)


def tip_distance(q, target):
    return np.linalg.norm(planar_frames(q)[-1] - target)


# Section 1 ------------------------------------------------------------------

def test_frame_vfis_keep_the_frames_out_while_a_link_goes_through_the_ball(chapter):
    centre, radius = vec4(chapter["ball_centre"])[1:3], chapter["ball_radius"]
    np.testing.assert_allclose(centre, [1.5, 2.0])
    assert radius == 0.2
    q = samples(chapter, "frame_ball_q")
    frames, links = ball_distances(q, centre)
    assert frames.min() > radius + 0.25, "every joint frame stays well outside the ball"
    deepest = links.min(axis=1).argmin()
    assert links.min() < 0.01 and links[deepest].argmin() == 2, "link 3 goes through the centre"
    assert abs(deepest * TAU - 3.49) < 1e-9
    assert (links.min(axis=1) < radius).sum() == 86
    # The joint frames at both ends of link 3 are outside the ball then.
    assert frames[deepest, 1] > radius and frames[deepest, 2] > radius
    assert tip_distance(q[-1], [0.0, 6.0]) < 1e-3, "the tip reaches the target"


def test_the_link_jacobian_is_right_in_all_three_cases(chapter):
    robot, link_to_point = chapter["robot"], chapter["link_to_point"]
    centre = np.array([1.5, 2.0])
    seen = set()
    rng = np.random.default_rng(5)
    for q in rng.uniform(-pi, pi, size=(12, N)):
        for link in range(1, N + 1):
            D, J_D, s = link_to_point(robot, q, link, chapter["ball_centre"])
            seen.add("start" if s == 0 else "end" if s == 1 else "inside")
            points = planar_frames(q)
            assert abs(D - segment_distance(points[link - 1], points[link], centre)**2) < 1e-12

            def squared(q_):
                p_ = planar_frames(q_)
                return segment_distance(p_[link - 1], p_[link], centre)**2

            h = 1e-6
            numeric = [(squared(q + h * e) - squared(q - h * e)) / (2 * h) for e in np.eye(N)]
            np.testing.assert_allclose(J_D.ravel(), numeric, atol=1e-6)
            # DQ Robotics, with the vertical post from the centre as its segment.
            a, J_a, b, J_b = chapter["link_ends"](robot, q, link)
            line, J_line = chapter["link_line"](robot, q, link)
            p = chapter["ball_centre"]
            post = k_ + E_ * cross(p, k_)
            J_dq = DQ_Kinematics.line_segment_to_line_segment_distance_jacobian(
                J_line, J_a, J_b, line, a, b, post, p, p + k_)
            np.testing.assert_allclose(J_D, J_dq, atol=1e-10)
            assert abs(D - DQ_Geometry.line_segment_to_line_segment_squared_distance(
                line, a, b, post, p, p + k_)) < 1e-10
    assert seen == {"start", "inside", "end"}


def test_the_chapter_checked_all_three_cases(chapter):
    assert all(count > 0 for count in chapter["found"].values()), chapter["found"]
    assert chapter["worst"]["finite differences"] < 1e-6
    assert max(v for key, v in chapter["worst"].items() if key != "finite differences") < 1e-10


def test_link_vfis_keep_every_link_out(chapter):
    centre, radius = np.array([1.5, 2.0]), chapter["ball_radius"]
    q = samples(chapter, "link_ball_q")
    _, links = ball_distances(q, centre)
    assert links.min() > radius, "no link ever enters the ball"
    active = active_steps(chapter["link_ball_constraint"], q)
    assert active.any(axis=1).all(), "a link's row is active at every step"
    assert active[:, 2].sum() == 280, "link 3's row, the link that went through the ball"
    assert 0.3 < tip_distance(q[-1], [0.0, 6.0]) < 0.4, "the tip is short of the target at 4 s"


# Section 2 ------------------------------------------------------------------

def wall_y(chapter, t):
    return chapter["wall_start"] - chapter["wall_speed"] * t


def frame_to_wall(chapter, q_samples):
    """Nearest joint frame to the descending wall y = 4 - 0.5 t, at each sample."""
    return np.array([wall_y(chapter, k * TAU) - planar_frames(q)[1:, 1].max()
                     for k, q in enumerate(q_samples)])


def test_the_residual_of_the_descending_wall_is_minus_its_speed(chapter):
    assert (chapter["wall_start"], chapter["wall_speed"]) == (4.0, 0.5)
    for t in (0.0, 1.3, 3.9):
        point = 1.0 * i_ + 2.0 * j_
        zeta = DQ_Kinematics.point_to_plane_residual(point, chapter["moving_wall_rate"](t))
        h = 1e-6
        numeric = (DQ_Geometry.point_to_plane_distance(point, chapter["moving_wall"](t + h))
                   - DQ_Geometry.point_to_plane_distance(point, chapter["moving_wall"](t - h))
                   ) / (2 * h)
        assert abs(zeta + 0.5) < 1e-12 and abs(numeric + 0.5) < 1e-6


def test_without_the_residual_the_wall_passes_into_the_arm(chapter):
    d = frame_to_wall(chapter, samples(chapter, "static_q"))
    first_behind = np.argmax(d < 0)
    assert d[first_behind] < 0 and abs(first_behind * TAU - 2.19) < 1e-9
    assert np.all(d[first_behind:] < 0), "once behind, the frame stays behind"
    assert np.all(np.diff(d[300:]) < 0), "and goes deeper and deeper in the last second"
    assert -0.5 < d.min() < -0.4, "at 4 s on its way to -v / eta_d = -0.5 m"
    np.testing.assert_allclose(chapter["static_distance"], d, atol=1e-12)


def test_the_descending_wall_stops_at_4_s(chapter):
    # It moves for the 4 s of the runs, then stands still at y = 2: the scene
    # the longer runs of tests/notebooks/test_going_further_claims.py extend.
    for t, y, rate in ((0.0, 4.0, 0.5), (3.99, 4.0 - 0.5 * 3.99, 0.5), (4.0, 2.0, 0.0),
                       (9.0, 2.0, 0.0)):
        point = 1.0 * i_ + 0.5 * j_
        assert abs(DQ_Geometry.point_to_plane_distance(point, chapter["moving_wall"](t))
                   - (y - 0.5)) < 1e-12
        assert abs(DQ_Kinematics.point_to_plane_residual(point, chapter["moving_wall_rate"](t))
                   + rate) < 1e-12


def test_with_the_residual_the_arm_gives_way(chapter):
    q = samples(chapter, "residual_q")
    d = frame_to_wall(chapter, q)
    assert d.min() >= 0, "no joint frame is ever behind the wall"
    assert d.min() < 0.1, "the arm presses on the wall"
    rows = lambda q_, t: chapter["moving_wall_rows"](q_, t, True)     # noqa: E731
    assert active_steps(rows, q).any(axis=1).all(), "a row is active at every step"
    # The wall came down 2 m: the arm that reached above y = 2 was pushed down.
    assert planar_frames(q[-1])[1:, 1].max() < wall_y(chapter, 4.0)


# Section 3 ------------------------------------------------------------------

def side_wall_x(t, speed=1.0):
    return 5.5 - speed * t          # it never stops


def side_rows(q, t, margin=0.5, speed=1.0):
    """The side wall's rows built here from the closed form: d_i = x_wall - x_i,
    d_dot = -x_i_dot - (wall speed), eta_d = 1."""
    phi = np.cumsum(q)
    x = np.cumsum(np.cos(phi))
    # dx_i / dtheta_j = -sum_{k = j..i} sin(phi_k), for j <= i
    J_x = np.array([[-np.sin(phi[j:i + 1]).sum() if j <= i else 0.0 for j in range(N)]
                    for i in range(N)])
    # -J_d qdot <= eta_d (d - margin) + zeta, with J_d = -J_x and zeta = -speed
    return J_x, (side_wall_x(t, speed) - x - margin) - speed


def planar_limit_rows(q):
    identity = np.eye(N)
    return np.vstack([-identity, identity]), np.r_[pi / 8 + q, pi / 8 - q]


def side_distance(q_samples):
    """Nearest joint frame to the moving wall at every sample [m]."""
    return np.array([side_wall_x(k * TAU) - planar_frames(q)[1:, 0].max()
                     for k, q in enumerate(q_samples)])


def within_limits(q):
    return np.all(q <= pi / 8 + JOINT_LIMIT_TOLERANCE) and np.all(q >= -pi / 8 - JOINT_LIMIT_TOLERANCE)


def test_the_hard_constraints_become_infeasible_while_the_wall_is_far(chapter):
    assert chapter["stopped"] == 199
    hard_q = samples(chapter, "hard_q", length=200)
    q = hard_q[-1]
    W, w = side_rows(q, 1.99)
    W_ch, w_ch = chapter["side_wall_rows"](q, 1.99)
    np.testing.assert_allclose(W_ch, W, atol=1e-12)
    np.testing.assert_allclose(w_ch, w, atol=1e-12)
    x = planar_frames(q)[1:, 0]
    assert (side_wall_x(1.99) - x).min() > 1.27, "every frame is far outside the margin"
    assert np.all(hard_q <= chapter["q_plus"] + JOINT_LIMIT_TOLERANCE)
    # The controller itself, at that state: quadprog's error.
    controller = chapter["translation_controller"](chapter["robot"])
    W_jl, w_jl = chapter["joint_limit_rows"](q)
    controller.set_inequality_constraint(np.vstack([W_jl, W]), np.concatenate([w_jl, w]))
    with pytest.raises(ValueError, match="constraints are inconsistent"):
        controller.compute_setpoint_control_signal(q, vec4(7 * j_))
    # One step earlier the same QP had a solution.
    previous = hard_q[-2]
    W0, w0 = side_rows(previous, 1.98)
    W_jl0, w_jl0 = chapter["joint_limit_rows"](previous)
    controller.set_inequality_constraint(np.vstack([W_jl0, W0]), np.concatenate([w_jl0, w0]))
    controller.compute_setpoint_control_signal(previous, vec4(7 * j_))


def test_frames_three_and_four_ask_for_more_speed_than_the_limits_allow(chapter):
    q = samples(chapter, "hard_q", length=200)[-1]
    W, w = side_rows(q, 1.99)
    lower, upper = -(pi / 8) - q, (pi / 8) - q          # eta_JL = 1
    smallest = np.minimum(W * lower, W * upper).sum(axis=1)   # min of W_i u over the box
    impossible = np.flatnonzero(smallest > w) + 1
    assert list(impossible) == [3, 4]
    np.testing.assert_allclose(q[:5], q[0], atol=1e-12)
    assert abs((pi / 8 - q[0]) - 0.0266) < 5e-5


def test_within_the_limits_frame_three_cannot_keep_the_margin(chapter):
    rng = np.random.default_rng(2)
    x3 = [planar_frames(q)[3, 0] for q in rng.uniform(-pi / 8, pi / 8, size=(2000, N))]
    bound = chapter["nearest_x"]
    assert min(x3) >= bound - 1e-12
    assert abs(planar_frames(np.full(N, pi / 8))[3, 0] - bound) < 1e-12
    # The wall, which never stops, is 0.5 m from there at 2.99 s and on it at 3.49 s.
    assert abs((5.5 - 0.5 - bound) - 2.99) < 0.005 and abs((5.5 - bound) - 3.49) < 0.005


def test_the_slack_qp_is_the_controllers_qp_where_nothing_conflicts(chapter):
    # Both penalties (the cell leaves the last, the L1 one, in u_slack and delta).
    assert np.abs(chapter["delta"]).max() < 1e-9
    np.testing.assert_allclose(chapter["u_slack"], chapter["u_controller"], atol=1e-8)
    # A comparison that means something: the command moves, and the hard rows
    # (the joint limits) press on it in both QPs.
    u, q0 = chapter["u_controller"], chapter["conflict_q0"]
    assert np.linalg.norm(u) > 0.1
    np.testing.assert_allclose(u, pi / 8 - q0, atol=1e-9)
    W_jl, w_jl = chapter["joint_limit_rows"](q0)
    W, w = side_rows(q0, 0.0)
    quadratic = chapter["slack_command"](chapter["check_controller"], q0, 7 * j_, W_jl, w_jl,
                                         W, w, 1000.0, "quadratic")
    np.testing.assert_allclose(quadratic[0], u, atol=1e-8)
    assert np.abs(quadratic[1]).max() < 1e-9


def test_slack_on_the_collision_rows_lets_the_wall_into_the_arm(chapter):
    # (a): the margin rows soft, the only rows between the frames and the wall.
    q, slack = samples(chapter, "collision_q"), np.asarray(chapter["collision_slack"])
    distance = side_distance(q)
    used = slack.max(axis=1) > 1e-6
    assert np.argmax(used) == chapter["stopped"] == 199, "the slack starts where (c) stopped"
    behind = np.flatnonzero(distance < 0)
    assert len(behind) and abs(behind[0] * TAU - 3.44) < 1e-9, "a frame behind the wall from 3.44 s"
    assert abs(-distance.min() - 0.5438) < 5e-5 and distance.argmin() == STEPS
    assert within_limits(q), "the joint limits held: no error, no stop, a collision"
    assert q.max() > pi / 8 - 0.01, "the joints press on their limits"


def test_the_layered_pattern_stops_where_its_hard_rows_conflict(chapter):
    # (b): the margin soft, the contact rows and the joint limits hard.
    assert chapter["layered_stop"] == 249
    q, slack = samples(chapter, "layered_q", length=250), np.asarray(chapter["layered_slack"])
    distance = side_distance(q)
    assert distance.min() >= 0 and abs(distance.min() - 0.8596) < 5e-5, "never behind the wall"
    assert within_limits(q)
    used = slack.max(axis=1) > 1e-6
    assert np.argmax(used) == 199 and used[199:].all(), "the margin gave way from 1.99 s"
    # What gave way was the margin rows' rate: the frames were still outside the
    # margin when the hard rows conflicted.
    assert distance.min() > 0.5
    # The stop was needed: at the last state the hard rows alone have no solution.
    last = q[-1]
    W_jl, w_jl = chapter["joint_limit_rows"](last)
    W_c, w_c = side_rows(last, 2.49, margin=0.0)
    controller = chapter["translation_controller"](chapter["robot"])
    controller.set_inequality_constraint(np.vstack([W_jl, W_c]), np.concatenate([w_jl, w_c]))
    with pytest.raises(ValueError, match="constraints are inconsistent"):
        controller.compute_setpoint_control_signal(last, vec4(7 * j_))
    # And the contact rows acted before the stop, one step earlier they had a solution.
    W_c0, w_c0 = side_rows(q[-2], 2.48, margin=0.0)
    W_jl0, w_jl0 = chapter["joint_limit_rows"](q[-2])
    controller.set_inequality_constraint(np.vstack([W_jl0, W_c0]), np.concatenate([w_jl0, w_c0]))
    controller.compute_setpoint_control_signal(q[-2], vec4(7 * j_))


def test_the_hard_run_is_reported_at_its_stop(chapter):
    # (c)'s distance is the one at its stop, not its nearest over the run
    # (0.9234 m, frame 7 at t = 0).
    q = samples(chapter, "hard_q", length=200)
    distance = side_distance(q)
    np.testing.assert_allclose(chapter["hard_distance"], distance, atol=1e-12)
    assert abs(distance[-1] - 1.2715) < 5e-5 and abs(distance.min() - 0.9234) < 5e-5
    assert distance.argmin() == 0


def reached_at(q_stopped, stop_time, speed=1.0):
    """When the wall that never stops reaches the arm stopped at q_stopped."""
    return stop_time + (side_wall_x(stop_time, speed) - planar_frames(q_stopped)[1:, 0].max()) / speed


def test_a_stop_is_not_safety_against_a_wall_that_never_stops(chapter):
    # Within the limits frame 3 keeps x >= 2.0137 m, so no configuration is out
    # of the wall's reach after (5.5 - 2.0137) / v; a stopped arm is reached at
    # or before that, and here before.
    for name, stop, at in (("layered_q", 249, 3.35), ("hard_q", 199, 3.26)):
        q = samples(chapter, name, length=stop + 1)
        reached = reached_at(q[-1], stop * TAU)
        assert abs(reached - at) < 0.005 and reached < 3.49, (name, reached)
        # The stopped arm, held still: the wall is on it at that time, not before.
        times_after = np.arange(stop, 1200) * TAU
        gaps = np.array([side_wall_x(t) - planar_frames(q[-1])[1:, 0].max() for t in times_after])
        assert gaps[0] > 0 and abs(times_after[np.argmax(gaps <= 0)] - at) < 0.015
    # The same at other speeds of the wall: the layered pattern stops, and the
    # wall reaches the stopped arm no later than it reaches any configuration.
    bound = chapter["nearest_x"]
    for speed in (0.5, 0.75, 1.5, 2.0):
        def rows(q, t):
            W, w = side_rows(q, t, 0.0, speed)
            return (*side_rows(q, t, 0.5, speed),
                    *(np.vstack([planar_limit_rows(q)[0], W]), np.r_[planar_limit_rows(q)[1], w]))
        q, _, stop = chapter["run_with_slack"](rows, steps=2000)
        assert stop is not None, speed
        assert reached_at(q[-1], stop * TAU, speed) <= (5.5 - bound) / speed + 1e-9, speed


def test_slack_on_the_joint_limits_breaks_them(chapter):
    # (d): the joint limits soft, the wall's margin rows hard.
    q = samples(chapter, "limits_soft_q")
    assert chapter["limits_soft_stop"] is None
    beyond = np.maximum(q - pi / 8, -pi / 8 - q).max(axis=1)
    assert abs(beyond.max() - 0.5738) < 5e-5, "up to 0.5738 rad beyond a limit"
    assert abs(np.argmax(beyond > 1e-6) * TAU - 1.10) < 1e-9
    assert side_distance(q).min() >= 0.5 - 1e-9, "the margin, kept hard, holds"
    assert abs(side_distance(q).min() - 0.7929) < 5e-5
    # The rows the QP was given: the chapter's, against the closed form.
    W, w = chapter["side_wall_rows"](q[100], 1.0)
    np.testing.assert_allclose(np.c_[W, w], np.c_[side_rows(q[100], 1.0)], atol=1e-12)


def rest_nearest(q_samples):
    return np.array([3.0 - planar_frames(q_)[1:, 1].max() for q_ in q_samples])


def test_rho_changes_how_the_runs_end_and_the_l1_penalty_is_exact(chapter):
    runs, slacks = chapter["rho_runs"], chapter["rho_slacks"]
    low, high, l1 = (np.asarray(runs[key]) for key in
                     (("quadratic", 10.0), ("quadratic", 1000.0), ("l1", 100.0)))
    steps = chapter["rest_steps"]
    assert steps == 1500 and len(low) == len(high) == len(l1) == steps + 1
    # rho = 10: the task wins, the frames end on the wall (the contact row holds).
    assert abs(np.argmax(low < 0.5) * TAU - 1.78) < 1e-9
    assert 0 <= low[-1] < 5e-5 and low.min() >= -1e-9
    # rho = 1000: the margin gives way by delta = lambda / rho, at rest.
    assert abs(np.argmax(high < 0.5) * TAU - 3.98) < 1e-9
    assert abs(high[-1] - 0.4554) < 5e-5
    delta = np.asarray(slacks["quadratic", 1000.0])[-1].max()
    assert abs(delta - 0.0446) < 5e-5 and abs((0.5 - delta) - high[-1]) < 1e-5
    assert abs(1000 * delta - 44.6) < 0.05
    # Settled: the last 3 s move the nearest frame by less than its printed digit.
    for nearest in (low, high, l1):
        assert np.ptp(nearest[-300:]) < 5e-5
    # The L1 run: no slack at any step, so it is the run of the hard QP. Run that
    # here with the controller itself and compare.
    assert np.abs(np.asarray(slacks["l1", 100.0])).max() < 1e-9
    rows = chapter["rest_wall_rows"]
    controller = chapter["translation_controller"](chapter["robot"])
    q = np.full(N, 0.01)
    hard = [q]
    for k in range(steps):
        controller.set_inequality_constraint(*rows(q))
        q = q + TAU * controller.compute_setpoint_control_signal(q, vec4(7 * j_))
        hard.append(q)
    hard_nearest = rest_nearest(hard)
    np.testing.assert_allclose(l1, hard_nearest, atol=1e-6)
    assert abs(l1[-1] - 0.5) < 5e-5 and l1.min() >= 0.5 - 1e-6
    # The quadratic penalty with rho = 1000 used slack where the hard QP did not need
    # any: its frames came closer than the hard run's.
    assert high.min() < hard_nearest.min() - 0.01


# Section 4 ------------------------------------------------------------------

def outside(chapter, q_samples):
    """How far the VS050's tip is beyond the sphere at each sample [m]."""
    vs050, centre = chapter["vs050"], vec4(chapter["keep_in_centre"])[1:]
    tips = np.array([vec4(translation(vs050.fkm(q)))[1:] for q in q_samples])
    return np.linalg.norm(tips - centre, axis=1) - chapter["keep_in_radius"]


def settled(values, step):
    return values[-int(round(2.0 / step)):]


def exact_excursion(tau, V, R=0.05, eta_d=1.0):
    return np.sqrt(R**2 + tau * V**2 / eta_d) - R


def test_the_first_order_vfi_settles_outside_the_sphere_as_the_exact_form_says(chapter):
    np.testing.assert_allclose(vec4(chapter["keep_in_centre"])[1:], [0.45, 0.0, 0.08])
    assert chapter["keep_in_radius"] == 0.05 and chapter["settle_time"] == 10.0
    for name, step, first_out_at in (("first", TAU, 1.60), ("short", TAU / 2, 2.10)):
        out = outside(chapter, np.asarray(chapter[f"{name}_q"]))
        assert len(out) == round(10.0 / step) + 1
        assert out[0] < 0, "the tip starts inside"
        assert abs(step * np.argmax(out > 0) - first_out_at) < 1e-9
        # Settled: at least 5 time constants 1/eta_d after it first left, and the
        # last 2 s within 3 % of the 2 s before.
        assert 10.0 - first_out_at >= 5.0
        last, before = settled(out, step).max(), out[-int(4 / step):-int(2 / step)].max()
        assert abs(last - before) < 0.03 * last
        # The exact form, with the speed of this run (the tip's speed from q).
        speed = np.asarray(chapter[f"{name}_speed"])
        V = settled(speed, step).mean()
        assert abs(exact_excursion(step, V) - last) < 0.02 * last, "the exact form: within 2 %"
        approximate = step * V**2 / (2 * 0.05)
        assert approximate > exact_excursion(step, V), "the approximation overestimates"
    first = outside(chapter, np.asarray(chapter["first_q"]))
    short = outside(chapter, np.asarray(chapter["short_q"]))
    assert 0.012 < settled(first, TAU).max() < 0.013
    assert 0 < settled(short, TAU / 2).max() < settled(first, TAU).max() / 2, (
        "a step half as long shrinks it more than in proportion, without removing it")
    # V depends on tau: the two runs slide at different speeds.
    V_first = settled(np.asarray(chapter["first_speed"]), TAU).mean()
    V_short = settled(np.asarray(chapter["short_speed"]), TAU / 2).mean()
    assert V_first - V_short > 0.03


def test_the_tip_speed_is_measured_on_the_motion(chapter):
    # first_speed is |J_t u| at each step; check it against the tip's displacement.
    vs050 = chapter["vs050"]
    q = np.asarray(chapter["first_q"])[-201:]
    tips = np.array([vec4(translation(vs050.fkm(q_)))[1:] for q_ in q])
    displacement = np.linalg.norm(np.diff(tips, axis=0), axis=1) / TAU
    assert abs(displacement.mean() - np.asarray(chapter["first_speed"])[-200:].mean()) < 0.01


def test_the_look_ahead_keeps_every_sample_inside(chapter):
    fixed = outside(chapter, np.asarray(chapter["fixed_q"]))
    assert len(fixed) == 1001
    assert fixed.max() <= 0, "no sample outside the sphere"
    assert fixed.max() > -1e-4, "the tip rides on the border: the constraint acts"
    alpha = np.asarray(chapter["fixed_alpha"])
    assert np.all((alpha >= 0) & (alpha <= 1)) and np.sum(alpha < 1) == 842, "steps shortened"
    # The joint-speed limit holds, and acted.
    speeds = np.abs(np.diff(np.asarray(chapter["fixed_q"]), axis=0)) / TAU
    assert speeds.max() <= 1.5 + 1e-9 and speeds.max() > 1.5 - 1e-6
    vs050 = chapter["vs050"]
    target = vec4(chapter["circling_target"](10.0))[1:]
    tip = vec4(translation(vs050.fkm(chapter["fixed_q"][-1])))[1:]
    assert np.linalg.norm(tip - target) < 0.1, "and the tip still follows the target"


@pytest.mark.parametrize("step", [0.08, 0.04, 1.0])
def test_the_look_ahead_ends_at_every_step_with_a_long_tau(chapter, step):
    # tau = 0.08 s made the earlier look-ahead raise at step 0. The backtracking one
    # ends at every step for any tau <= 1 / eta_d, and every sample is inside.
    q, _, alpha = chapter["simulate_keep_in"](step, look_ahead=True, duration=max(2.0, 3 * step))
    out = outside(chapter, q)
    assert len(alpha) == round(max(2.0, 3 * step) / step)
    assert out.max() <= 0
    assert np.any(alpha < 1), "the look-ahead acted"
    # Without it the first-order VFI leaves the sphere at this tau.
    if step == 0.08:
        assert abs(outside(chapter, chapter["long_first_q"]).max() - 0.04967) < 5e-5
        assert outside(chapter, chapter["long_q"]).max() <= 0
