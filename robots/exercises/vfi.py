"""Exercises 4, 8 and 10 of the lesson: vector-field inequality rows with
squared distances (section 6), the gain eta_d from an approach time
(section 8.1), and a keep-out row for the shaft's line (section 8.2)."""
from math import log

import numpy as np

from robots.exercises import rows
from robots.exercises.feedback import (CORRECT, NOT_YET, BadInput, answered, array, close,
                                       first_difference, number, one_row, positive_factor,
                                       verdict)
from robots.exercises.registry import LESSON, exercise


def _paired(W, w, W_ref):
    """The answer's two rows in the reference's order (the order whose rows
    lie best along the reference's, up to sign), each scaled back to the
    reference row's norm where it is parallel to it: (W, w, order)."""
    def fit(i, j):
        norms = np.linalg.norm(W[i]) * np.linalg.norm(W_ref[j])
        return abs(W[i] @ W_ref[j]) / norms if norms > 0 else 0.0

    order = [0, 1] if fit(0, 0) + fit(1, 1) >= fit(1, 0) + fit(0, 1) else [1, 0]
    W, w = W[order].copy(), w[order].copy()
    for j in range(2):
        norm = np.linalg.norm(W[j])
        if norm > 0 and fit(j, j) > 1 - 1e-9:
            factor = np.linalg.norm(W_ref[j]) / norm
            W[j], w[j] = W[j] * factor, w[j] * factor
    return W, w, order


@exercise(LESSON, 4)
def diagnose_vfi_rows(W, w, D_obstacle, J_obstacle, d_obstacle,
                      D_anchor, J_anchor, d_anchor, eta_d):
    """Two rows of W qdot <= w with squared distances: one keeps the point
    at least d_obstacle from the obstacle (a restricted zone), the other
    keeps it within d_anchor of the anchor (a safe zone). The statement puts
    the obstacle's row first; the other order, or a positive factor on a
    row, is the same constraint and is accepted."""
    answered(W, w)
    J_obstacle, J_anchor = array(J_obstacle, "J_obstacle"), array(J_anchor, "J_anchor")
    J_o, J_a = J_obstacle.reshape(-1), J_anchor.reshape(-1)
    n = len(J_o)
    D_o, D_a = number(D_obstacle, "D_obstacle"), number(D_anchor, "D_anchor")
    r_o, r_a = number(d_obstacle, "d_obstacle"), number(d_anchor, "d_anchor")
    eta_d = number(eta_d, "eta_d")
    W_ref = np.vstack([-J_o, J_a])
    w_ref = np.array([eta_d * (D_o - r_o**2), eta_d * (r_a**2 - D_a)])

    if array(W, "W").shape == (n, 2):
        raise BadInput(f"W is transposed: one row per constraint, 2 x {n}.")
    W, w = rows.read(W, w, n)
    if rows.compare(W, w, W_ref, w_ref).same:
        return True, (CORRECT + " One row keeps the point out of the obstacle's ball, the "
                      "other keeps it in the anchor's ball.")
    if W.shape[0] != 2:
        return False, (NOT_YET + f" W has {W.shape[0]} rows; the exercise has 2, one for "
                       "the obstacle and one for the anchor.")

    W, w, order = _paired(W, w, W_ref)
    problems = []
    zones = ("keep-out zone (restricted: D_tilde = D - D_safe)",
             "keep-in zone (safe: D_tilde = D_safe - D)")
    for row, (zone, D_now, r) in enumerate(((zones[0], D_o, r_o), (zones[1], D_a, r_a))):
        yours = order[row]              # the answer's own row number
        if not close(W[row], W_ref[row]):
            if close(W[row], -W_ref[row]):
                rule = "-J_D" if row == 0 else "+J_D"
                problems.append(f"Row {yours} of W has the wrong sign: a {zone} gives "
                                f"{rule} qdot <= eta_d D_tilde.")
            else:
                index = first_difference(W[row], W_ref[row])[0]
                problems.append(f"W[{yours}, {index}] is the first wrong entry: the row is "
                                "plus or minus the distance Jacobian.")
        if not close(w[row], w_ref[row]):
            sign = -1 if row == 0 else 1
            if close(w[row], -w_ref[row]):
                problems.append(f"w[{yours}] has the wrong sign: for a {zone}, D_tilde is "
                                "positive on the allowed side.")
            elif close(w[row], eta_d * sign * (r - D_now)):
                problems.append(f"w[{yours}]: you used d_safe where D_safe = d_safe^2 is "
                                "meant; with squared distances both sides are squared.")
            elif eta_d != 1 and close(w[row], w_ref[row] / eta_d):
                problems.append(f"w[{yours}] lacks the gain eta_d.")
            else:
                problems.append(f"w[{yours}] is wrong: it is eta_d times D_tilde for a {zone}.")
    if not problems:
        problems.append("Your rows are nearly those of the two zones, but not within the "
                        "check's tolerance: compute them from the given values, unrounded.")
    return verdict(problems, "")


# Exercise 8 accepts eta_d within this relative distance of either exact value,
# the continuous-time one or the discrete-time one, about 1 % below it here
# (the statement and the feedback name both): "about 2 per second" is right.
APPROACH_TOLERANCE = 0.01


@exercise(LESSON, 8)
def diagnose_approach_gain(eta_d, approach_time, fraction_left, tau):
    """eta_d such that a point approaching a wall at the fastest rate the
    VFI allows has `fraction_left` of its initial distance left after
    `approach_time` seconds, within APPROACH_TOLERANCE (1 %) of the
    continuous-time value ln(1/fraction_left)/approach_time or of the
    discrete-time one, (1 - fraction_left^(tau/approach_time))/tau."""
    answered(eta_d)
    eta_d = number(eta_d, "eta_d")
    T, left = number(approach_time, "approach_time"), number(fraction_left, "fraction_left")
    tau = number(tau, "tau")
    if not (T > 0 and 0 < left < 1 and tau > 0):
        raise BadInput("The given values must have approach_time > 0, tau > 0 and "
                       "0 < fraction_left < 1: keep the ones of the cell above.")
    steps = max(1, int(round(T / tau)))
    eta_continuous = log(1 / left) / T
    eta_discrete = (1 - left ** (1 / steps)) / tau

    def near(a, b, tolerance=APPROACH_TOLERANCE):
        return abs(a - b) <= tolerance * abs(b)

    accepted = (f"the check accepts eta_d within {APPROACH_TOLERANCE * 100:g} % of either "
                "of two values: the continuous-time one, from e^(-eta_d T), or the "
                "discrete-time one, from the sampled loop's (1 - tau eta_d)^(T/tau)")
    if near(eta_d, eta_continuous) or near(eta_d, eta_discrete):
        return True, (CORRECT + f" At the fastest allowed approach, {left * 100:g} % of "
                      f"the distance is left after {T:g} s: {accepted}, here "
                      f"{eta_continuous:.4f} and {eta_discrete:.4f} per second.")
    if eta_d <= 0:
        return False, NOT_YET + " eta_d must be positive: it is a gain."
    if tau * eta_d > 1:
        return False, (NOT_YET + " With this eta_d, tau eta_d > 1: in discrete time the "
                       "wall can be crossed in a single step (section 5).")
    if near(eta_d, 1 / T):
        hint = ("1/T is the time constant: after one time constant e^-1, about 37 %, "
                "of the distance is left, not the fraction asked for.")
    elif near(eta_d, log(1 / left)):
        hint = "you forgot to divide by the approach time."
    elif near(eta_d, np.log10(1 / left) / T):
        hint = "that is log10; the exponential e^(-eta_d t) needs the natural logarithm."
    elif near(eta_d, log(1 / (1 - left)) / T):
        hint = "you used the fraction covered where the fraction left is meant."
    elif near(eta_d, eta_continuous, 0.1):
        hint = ("you are close, but outside both tolerances: compute eta_d from the given "
                "values instead of rounding by hand.")
    else:
        hint = ("the distance left decays like e^(-eta_d t), section 6: solve "
                "e^(-eta_d T) = fraction_left for eta_d.")
    left_with_yours = np.exp(-eta_d * T)
    return False, (NOT_YET + f" With your eta_d, e^(-eta_d T) leaves {left_with_yours:.1%} "
                   f"of the distance after {T:g} s, at the fastest allowed approach; "
                   f"{accepted}. Hint: {hint}")


def shaft_keep_out_row(robot, q, point, safe_distance, eta_d, direction=None):
    """The row (-J_D, eta_d (D - d_safe^2)) keeping the line of the
    effector's x axis (the shaft of section 8.2; `direction` another axis)
    at least safe_distance from `point`: a restricted zone, squared
    line-to-point distance."""
    from dqrobotics import E_, Ad, cross, i_, rotation, translation
    from dqrobotics.robot_modeling import DQ_Kinematics
    from dqrobotics.utils import DQ_Geometry

    direction = i_ if direction is None else direction
    x = robot.fkm(q)
    l = Ad(rotation(x), direction)
    line = l + E_ * cross(translation(x), l)
    Jl = DQ_Kinematics.line_jacobian(robot.pose_jacobian(q), x, direction)
    D = DQ_Geometry.point_to_line_squared_distance(point, line)
    J_D = DQ_Kinematics.line_to_point_distance_jacobian(Jl, line, point).reshape(-1)
    return -J_D, eta_d * (D - safe_distance**2), D


@exercise(LESSON, 10)
def diagnose_shaft_keep_out(W_row, w_entry, robot, q, point, safe_distance, eta_d):
    """The row (W_row, w_entry) that keeps the shaft's line (the x axis of
    robot's effector, as in section 8.2) at least safe_distance from `point`
    at q: a restricted zone with the squared line-to-point distance, the row
    -J_D qdot <= eta_d (D - d_safe^2), or a positive multiple of both."""
    from dqrobotics import DQ, k_

    answered(W_row, w_entry)
    if not isinstance(point, DQ):
        raise BadInput("point must be the DQ of the exercise's cell; keep the given values.")
    q = array(q, "q", (7,))
    r, eta_d = number(safe_distance, "safe_distance"), number(eta_d, "eta_d")
    W_ref, w_ref, D = shaft_keep_out_row(robot, q, point, r, eta_d)
    n = len(W_ref)
    W_row, w_entry = one_row(W_row, w_entry, n, ": the distance Jacobian is 1 x n")
    # A positive factor on both sides is the same constraint: take it out.
    # The bound is then judged as the row is (near is close): a row of
    # central differences, of float32 or typed to 7 digits, and its right
    # bound pass.
    factor = positive_factor(W_row, W_ref)
    W_row, w_entry = W_row / factor, w_entry / factor
    near = close

    problems = []
    if not close(W_row, W_ref):
        if close(W_row, -W_ref):
            problems.append("W_row has the sign of a safe zone (section 8.2's entry sphere, "
                            "+J_D). Keeping the line away from a point is a restricted "
                            "zone, D_tilde = D - D_safe, whose row is -J_D qdot <= eta_d "
                            "D_tilde.")
        elif any(close(W_row, sign * shaft_keep_out_row(robot, q, point, r, eta_d, k_)[0])
                 for sign in (1, -1)):
            problems.append("W_row is the row of the line along z of the tip frame: the "
                            "shaft lies along its x axis, line_jacobian(Jx, x, i_).")
        else:
            index = first_difference(W_row, W_ref)[0]
            problems.append(f"W_row[{index}] is the first wrong entry: the row is minus "
                            "the line-to-point distance Jacobian of the shaft's line.")
    if not near(w_entry, w_ref):
        if near(w_entry, -w_ref):
            problems.append("w_entry has the wrong sign: D_tilde = D - D_safe is positive "
                            "while the line is farther than d_safe from the point.")
        elif near(w_entry, eta_d * (D - r)):
            problems.append("w_entry: you used d_safe where D_safe = d_safe^2 is meant; "
                            "with squared distances both sides are squared.")
        elif near(w_entry, eta_d * (np.sqrt(D) - r)):
            problems.append("w_entry uses the distance itself; the row's Jacobian is that of "
                            "the squared distance D, so its bound is eta_d (D - d_safe^2).")
        elif eta_d != 1 and near(w_entry, w_ref / eta_d):
            problems.append("w_entry lacks the gain eta_d.")
        else:
            problems.append("w_entry is wrong: it is eta_d times D_tilde = D - D_safe, with "
                            "D the squared distance from the point to the shaft's line.")
    return verdict(problems, "This row keeps the shaft's line out of the ball around the "
                   "point: the restricted-zone twin of the entry sphere's row.")
