"""The data of the chapter's exercises (those of its answer cells) and the
reference answers, computed here independently of robots/exercises/, for
the example-based and the property-based tests of its checks. The helpers
that the chapter's solutions use (closest_on_segment, the link's ends) are
written here again, so that the tests do not depend on the notebook."""
import numpy as np
from dqrobotics import E_, cross, i_, j_, normalize, translation, vec4
from dqrobotics.robot_modeling import DQ_Kinematics

from robots import SevenDofPlanarRobotDH

ROBOT = SevenDofPlanarRobotDH.kinematics()
N = 7
# Exercise 11's bar and exercise 12's link.
BAR_START, BAR_END = 3 * i_ + 2 * j_, 5 * i_ + 2 * j_
LINK = 3
# Exercise 15's data, as in its answer cell.
R, V, TAU, ETA, TOLERANCE = 0.1, 0.4, 0.004, 3.0, 0.001


# --- A learner's numerics --------------------------------------------------------
# Right answers as a learner's own numerics give them, which every check must
# accept: central differences (the course's, lesson section 7) with h from
# 1e-6 to 1e-4, float32 arithmetic, numbers typed to 7 significant digits.

def central_difference(function, q, h):
    """Central differences of a scalar function of q: one row of len(q)."""
    return np.array([(function(q + h * e) - function(q - h * e)) / (2 * h)
                     for e in np.eye(len(q))])


def seven_digits(value):
    """value (a number or an array) written with 7 significant digits."""
    array = np.asarray(value, dtype=float)
    typed = np.array([float(f"{entry:.6e}") for entry in array.ravel()]).reshape(array.shape)
    return typed if array.shape else float(typed)


def float32(value):
    """value computed in float32 (what a GPU or a careless dtype gives)."""
    return np.asarray(value, dtype=np.float32)


def closest_on_segment(a, b, p):
    ab = vec4(b - a)
    s = float(np.clip(vec4(p - a) @ ab / (ab @ ab), 0.0, 1.0))
    return a + s * (b - a), s


def frame(q, i):
    if i < 0:
        return 0 * i_, np.zeros((4, N))
    x = ROBOT.fkm(q, i)
    J = np.zeros((8, N))
    J[:, : i + 1] = ROBOT.pose_jacobian(q, i)
    return translation(x), DQ_Kinematics.translation_jacobian(J, x)


def tip(q):
    x = ROBOT.fkm(q)
    return translation(x), DQ_Kinematics.translation_jacobian(ROBOT.pose_jacobian(q), x)


# --- Exercise 11 ------------------------------------------------------------------

def bar_jacobian(q, point=tip):
    """The reference: 2 (t - c)^T J_t for the point t = point(q) (the tip)."""
    t, J_t = point(q)
    c, _ = closest_on_segment(BAR_START, BAR_END, t)
    return 2 * vec4(t - c) @ J_t


def bar_line_jacobian(q):
    """The typical mistake: the distance to the bar's infinite line (a
    Pluecker line)."""
    t, J_t = tip(q)
    direction = normalize(BAR_END - BAR_START)
    line = direction + E_ * cross(BAR_START, direction)
    return DQ_Kinematics.point_to_line_distance_jacobian(J_t, t, line)


def bar_ends_jacobian(q):
    """The other one: always the nearer end of the bar."""
    t, J_t = tip(q)
    _, s = closest_on_segment(BAR_START, BAR_END, t)
    end = BAR_START if s < 0.5 else BAR_END
    return DQ_Kinematics.point_to_point_distance_jacobian(J_t, t, end)


# --- Exercise 12 ------------------------------------------------------------------

def link_closest(q, p, link=LINK):
    """The link's ends a, b and its point closest to p with its fraction s."""
    a, _ = frame(q, link - 2)
    b, _ = frame(q, link - 1)
    return a, b, closest_on_segment(a, b, p)


def residual(q, p, p_dot, link=LINK):
    _, _, (c, _) = link_closest(q, p, link)
    return float(2 * vec4(p - c) @ vec4(p_dot))


# --- Exercise 13 ------------------------------------------------------------------

def shared_slack(H, f, W_hard, w_hard, W_soft, w_soft, rho):
    n = len(f)
    H_aug = np.block([[H, np.zeros((n, 1))], [np.zeros((1, n)), rho * np.eye(1)]])
    A = np.block([[W_hard, np.zeros((len(w_hard), 1))], [W_soft, -np.ones((len(w_soft), 1))]])
    return H_aug, np.concatenate([f, [0.0]]), A, np.concatenate([w_hard, w_soft])


# --- Exercise 14 ------------------------------------------------------------------
# The scene of its answer cell, written again: the wall x = 5.5 - 0.5 t that
# stops at x = 2.6, the joint limits +-pi/8.

EMPTY = (np.zeros((0, N)), np.zeros(0))


def soften_wall_x(t):
    return max(2.6, 5.5 - 0.5 * t)


def soften_wall_rows(q, t, margin):
    """-J_d qdot <= (d - margin) + zeta for every joint frame, from the planar
    arm's closed form: d_i = x_wall - x_i, zeta = -0.5 while the wall moves."""
    phi = np.cumsum(q)
    x = np.cumsum(np.cos(phi))
    J_x = np.array([[-np.sin(phi[j:i + 1]).sum() if j <= i else 0.0 for j in range(N)]
                    for i in range(N)])
    zeta = -0.5 if 5.5 - 0.5 * t > 2.6 else 0.0
    return J_x, soften_wall_x(t) - x - margin + zeta


def soften_joint_limits(q):
    identity = np.eye(N)
    return np.vstack([-identity, identity]), np.r_[np.pi / 8 + q, np.pi / 8 - q]


def stack(*row_sets):
    return (np.vstack([W for W, _ in row_sets]), np.concatenate([w for _, w in row_sets]))


def layered_rows(q, t):
    """The reference choice: the margin soft; the contact rows and the joint limits hard."""
    return (*soften_wall_rows(q, t, 0.5),
            *stack(soften_joint_limits(q), soften_wall_rows(q, t, 0.0)))


def soften_wall_rows_by_differences(q, t, margin, h=1e-4):
    """The same rows with J_x from central differences of the frames' x."""
    W, w = soften_wall_rows(q, t, margin)
    x = lambda q_: np.cumsum(np.cos(np.cumsum(q_)))     # noqa: E731
    J_x = np.array([central_difference(lambda q_, i=i: x(q_)[i], q, h) for i in range(N)])
    return J_x, w


def layered_rows_by_differences(q, t):
    """The layered choice, its wall rows' Jacobians from central differences."""
    return (*soften_wall_rows_by_differences(q, t, 0.5),
            *stack(soften_joint_limits(q), soften_wall_rows_by_differences(q, t, 0.0)))
