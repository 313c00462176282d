"""The exercise checks of the chapter "Going further"
(robots/exercises/going_further.py), tested as an adversary would: the
reference and equivalent answers pass; typical mistakes fail with the
message meant for them, which never shows the answer; unanswered, unreadable
and hostile answers get a clear message, never a traceback.
 The exercise
data and the reference answers are in going_further_data.py."""
import re

import nbformat
import numpy as np
import pytest
from book_pages import toc_pages
from dqrobotics import DQ, dot, vec4
from dqrobotics.robot_modeling import DQ_Kinematics
from going_further_data import (BAR_END, BAR_START, ETA, LINK, N, R, ROBOT, TAU, TOLERANCE, V,
                                bar_ends_jacobian, bar_jacobian, bar_line_jacobian,
                                closest_on_segment, frame, link_closest, residual, shared_slack,
                                tip, EMPTY, layered_rows, soften_joint_limits, soften_wall_rows,
                                stack)
from verdicts import accepts, rejects

from conftest import ROOT

from robots import exercises as ex
from robots.exercises.going_further import GOING_FURTHER


def not_answered(diagnosis, number):
    correct, message = diagnosis
    assert not correct
    assert message.startswith(f"Exercise {number} is not answered yet"), message


# --- Exercise 11: the tip and a bar ---------------------------------------------

def diagnose_bar(function):
    return ex.diagnose_bar_jacobian(function, ROBOT, BAR_START, BAR_END)


@pytest.mark.parametrize("form", [
    bar_jacobian,                                          # 1-D, as the solution
    lambda q: bar_jacobian(q).reshape(1, N),               # a 1 x n row
    lambda q: list(bar_jacobian(q)),                       # a list
    # DQ Robotics' own calls, case by case: point-to-line inside, point-to-point at the ends
    lambda q: bar_line_jacobian(q) if 0 < closest_on_segment(
        BAR_START, BAR_END, tip(q)[0])[1] < 1 else bar_ends_jacobian(q),
], ids=["1-D", "row", "list", "DQ calls"])
def test_bar_jacobian_accepts_equivalent_forms(form):
    accepts(diagnose_bar(form))


def test_bar_jacobian_accepts_a_function_that_changes_its_argument():
    def careless(q):
        J = bar_jacobian(q)
        q[:] = 0.0       # the check hands each call a copy: its cases stay intact
        return J
    accepts(diagnose_bar(careless))


@pytest.mark.parametrize("mistake, expected", [
    (lambda q: -bar_jacobian(q), "wrong sign"),
    (lambda q: bar_jacobian(q) / 2, "half of the right one"),
    (lambda q: 2 * bar_jacobian(q), "twice the right one"),
    (bar_line_jacobian, "infinite line"),
    (bar_ends_jacobian, "foot of the perpendicular"),
], ids=["sign", "half", "twice", "infinite line", "nearest end"])
def test_bar_jacobian_names_the_typical_mistakes(mistake, expected):
    rejects(diagnose_bar(mistake), expected)


def bar_distance(q):
    return float(np.linalg.norm(vec4(tip(q)[0] - closest_on_segment(BAR_START, BAR_END, tip(q)[0])[0])))


def test_bar_jacobian_names_a_distance_that_is_not_squared():
    # J of |t - c|, not of |t - c|^2: a factor 2 |t - c| that differs from case
    # to case, so no constant factor explains it.
    message = rejects(diagnose_bar(lambda q: bar_jacobian(q) / (2 * bar_distance(q))),
                      "derivative of the distance |t - c|, not of D")
    assert "wrong entry" not in message


def free_fraction(q):
    t = vec4(tip(q)[0])
    a, b = vec4(BAR_START), vec4(BAR_END)
    return float((t - a) @ (b - a) / ((b - a) @ (b - a)))


@pytest.mark.parametrize("low, high", [(0.4, 0.6), (0.1, 0.9), (0.05, 0.95)])
def test_bar_jacobian_finds_a_wrong_case_boundary(low, high):
    # "Inside" only for low < s0 < high, the nearer end otherwise: right in the
    # middle and beyond the ends, wrong inside near an end.
    def boundary(q):
        return bar_jacobian(q) if low < free_fraction(q) < high else bar_ends_jacobian(q)
    message = rejects(diagnose_bar(boundary), "inside the bar")
    if low >= 0.05:
        assert "near one of its ends" in message or "foot of the perpendicular" in message


def test_bar_jacobian_names_a_point_before_the_tip():
    def frame_five(q):     # the joint frame before the tip
        t, J_t = frame(q, 5)
        c, _ = closest_on_segment(BAR_START, BAR_END, t)
        return 2 * vec4(t - c) @ J_t
    rejects(diagnose_bar(frame_five), "The column of joint 7 is zero")


def test_bar_jacobian_names_the_first_wrong_entry():
    def one_wrong_entry(q):
        J = bar_jacobian(q).copy()
        J[4] += 0.5
        return J
    message = rejects(diagnose_bar(one_wrong_entry), "entry [0, 4]")
    assert "joint 5" in message


@pytest.mark.parametrize("answer, expected", [
    (np.zeros(N), "must be a function"),
    (lambda q: tip(q)[1], "translation Jacobian"),
    (lambda q: bar_jacobian(q).reshape(N, 1), "a column"),
    (lambda q: np.zeros(3), "must return one row of 7 entries"),
    (lambda q: tip(q)[0], "is a DQ"),
    (lambda q: "J", "cannot read as numbers"),
    (lambda q: bar_jacobian(q) * np.nan, "nan or inf"),
    (lambda q: 1 / 0, "raised ZeroDivisionError"),
    (lambda: 0, "raised TypeError"),
], ids=["array", "4 x n", "column", "3 entries", "DQ", "string", "nan", "raises",
        "no argument"])
def test_bar_jacobian_explains_unreadable_answers(answer, expected):
    rejects(diagnose_bar(answer), expected)


def test_bar_jacobian_says_when_it_is_not_answered():
    not_answered(diagnose_bar(...), 11)
    not_answered(diagnose_bar(lambda q: ...), 11)
    correct, message = diagnose_bar(lambda q: None)
    assert not correct and "returns None" in message


def test_bar_jacobian_rejects_a_bar_without_length():
    rejects(ex.diagnose_bar_jacobian(bar_jacobian, ROBOT, BAR_START, BAR_START), "same point")


# --- Exercise 12: the residual of a moving ball ---------------------------------

def diagnose_residual(function, link=LINK):
    return ex.diagnose_moving_ball_residual(function, ROBOT, link)


@pytest.mark.parametrize("form", [
    residual,
    lambda q, p, p_dot: DQ_Kinematics.point_to_point_residual(link_closest(q, p)[2][0], p, p_dot),
    lambda q, p, p_dot: 2 * dot(p - link_closest(q, p)[2][0], p_dot),     # a real DQ
    lambda q, p, p_dot: np.array([residual(q, p, p_dot)]),                # one entry
    lambda q, p, p_dot: int(np.round(residual(q, p, p_dot) * 1e12)) / 1e12,
], ids=["numpy", "DQ call", "real DQ", "one-entry array", "rounded"])
def test_residual_accepts_equivalent_forms(form):
    accepts(diagnose_residual(form))


@pytest.mark.parametrize("mistake, expected", [
    (lambda q, p, p_dot: -residual(q, p, p_dot), "wrong sign"),
    (lambda q, p, p_dot: residual(q, p, p_dot) / 2, "half of the right one"),
    (lambda q, p, p_dot: 2 * vec4(p - link_closest(q, p)[1]) @ vec4(p_dot),
     "from an end of the link"),
    (lambda q, p, p_dot: 2 * vec4(p - link_closest(q, p)[0]) @ vec4(p_dot),
     "from an end of the link"),
], ids=["sign", "half", "link end", "link start"])
def test_residual_names_the_typical_mistakes(mistake, expected):
    rejects(diagnose_residual(mistake), expected)


def test_residual_names_a_distance_that_is_not_squared():
    def unsquared(q, p, p_dot):
        c = link_closest(q, p)[2][0]
        return residual(q, p, p_dot) / (2 * np.linalg.norm(vec4(p - c)))
    rejects(diagnose_residual(unsquared), "derivative of the distance |p - c|, not of D")


def test_residual_finds_an_answer_that_drops_z():
    # The planar robot lies in z = 0, but the check's balls do not.
    def planar(q, p, p_dot):
        c = link_closest(q, p)[2][0]
        return float(2 * vec4(p - c)[1:3] @ vec4(p_dot)[1:3])
    rejects(diagnose_residual(planar), "all three coordinates")


def test_the_checks_cover_the_segment_across_and_near_both_ends():
    # The cases of checks 11 and 12 (recorded from the learner's calls) have the
    # free fraction s0 inside (0, 0.1), (0.1, 0.9) and (0.9, 1), before 0 and
    # beyond 1, and check 12's balls are off the plane z = 0.
    seen_q, seen_p = [], []
    def spy_bar(q):
        seen_q.append(q.copy())
        return bar_jacobian(q)
    def spy_ball(q, p, p_dot):
        seen_p.append((q.copy(), p))
        return residual(q, p, p_dot)
    accepts(diagnose_bar(spy_bar))
    accepts(diagnose_residual(spy_ball))
    def bins(fractions):
        return {(s <= 0, 0 < s < 0.1, 0.1 <= s <= 0.9, 0.9 < s < 1, s >= 1).index(True)
                for s in fractions}
    assert bins([free_fraction(q) for q in seen_q]) == {0, 1, 2, 3, 4}
    ball_fractions = []
    for q, p in seen_p:
        a, b, _ = link_closest(q, p)
        ab = vec4(b - a)
        ball_fractions.append(float(vec4(p - a) @ ab / (ab @ ab)))
    assert bins(ball_fractions) == {0, 1, 2, 3, 4}
    assert all(abs(vec4(p)[3]) > 1e-3 for _, p in seen_p)


def test_residual_names_the_infinite_line():
    def on_line(q, p, p_dot):
        a, b, _ = link_closest(q, p)
        ab = vec4(b - a)
        s = vec4(p - a) @ ab / (ab @ ab)
        return 2 * vec4(p - (a + float(s) * (b - a))) @ vec4(p_dot)
    rejects(diagnose_residual(on_line), "infinite line")


def test_residual_of_another_link_fails_at_a_named_case():
    message = rejects(diagnose_residual(residual, link=4), "wrong at check case")
    assert "closest to the ball" in message


@pytest.mark.parametrize("answer, expected", [
    (lambda q, p, p_dot: np.ones(N), "not a Jacobian"),
    (lambda q, p, p_dot: p_dot, "not a real number"),
    (lambda q, p, p_dot: "zeta", "must be a number"),
    (lambda q, p, p_dot: True, "must be a number"),
    (lambda q, p, p_dot: float("inf"), "nan or inf"),
    (lambda q: 0.0, "raised TypeError"),
    (0.5, "must be a function"),
], ids=["array", "DQ", "string", "bool", "inf", "signature", "number"])
def test_residual_explains_unreadable_answers(answer, expected):
    rejects(diagnose_residual(answer), expected)


@pytest.mark.parametrize("link", [0, 8, 2.0, True, "3"])
def test_residual_rejects_a_link_that_does_not_exist(link):
    rejects(diagnose_residual(residual, link=link), "whole number from 1 to 7")


def test_residual_says_when_it_is_not_answered():
    not_answered(diagnose_residual(...), 12)
    not_answered(diagnose_residual(lambda q, p, p_dot: ...), 12)


# --- Exercise 13: one slack for all soft rows -----------------------------------

def changed(edit):
    """shared_slack, with its result passed through edit(H_aug, f_aug, A, b)."""
    return lambda *data: edit(*shared_slack(*data))


def one_slack_per_row(H, f, W_hard, w_hard, W_soft, w_soft, rho):
    n, m = len(f), len(w_soft)
    H_aug = np.block([[H, np.zeros((n, m))], [np.zeros((m, n)), rho * np.eye(m)]])
    A = np.block([[W_hard, np.zeros((len(w_hard), m))], [W_soft, -np.eye(m)]])
    return H_aug, np.concatenate([f, np.zeros(m)]), A, np.concatenate([w_hard, w_soft])


def with_column(value_hard, value_soft, extra_row=False):
    def edit(H, f, A, b):
        A = A.copy()
        hard = len(b) - 3
        A[:hard, -1], A[hard:, -1] = value_hard, value_soft
        if extra_row:
            A, b = np.vstack([A, np.r_[np.zeros(len(f) - 1), -1.0]]), np.r_[b, 0.0]
        return H, f, A, b
    return changed(edit)


def scaled_penalty(factor):
    def edit(H, f, A, b):
        H = H.copy()
        H[-1, -1] *= factor
        return H, f, A, b
    return changed(edit)


@pytest.mark.parametrize("form", [
    shared_slack,
    changed(lambda H, f, A, b: (H, f, A[::-1], b[::-1])),                        # row order
    changed(lambda H, f, A, b: (H, f, 3 * A, 3 * b)),                            # row scaling
    changed(lambda H, f, A, b: (2 * H, 2 * f, A, b)),                            # objective x 2
    with_column(0.0, -1.0, extra_row=True),                                      # delta >= 0
    with_column(0.0, 1.0),                                                       # +delta, free
    changed(lambda H, f, A, b: (H.tolist(), list(f), A.tolist(), list(b))),      # lists
], ids=["reference", "row order", "row scaling", "objective scaled", "delta >= 0 row",
        "plus delta", "lists"])
def test_slack_qp_accepts_equivalent_forms(form):
    accepts(ex.diagnose_slack_qp(form))


@pytest.mark.parametrize("mistake, expected", [
    (one_slack_per_row, "one slack per soft row"),
    (with_column(-1.0, -1.0), "relaxes the hard rows too"),
    (with_column(0.0, 1.0, extra_row=True), "the slack does not relax the soft rows"),
    (with_column(0.0, 0.0), "the slack does not relax the soft rows"),
    (scaled_penalty(0.5), "half what it should be"),
    (scaled_penalty(2.0), "twice what it should be"),
    (scaled_penalty(0.0), "delta has no penalty"),
    (changed(lambda H, f, A, b: (H, np.r_[f[:-1], 1.0], A, b)), "f_aug's last entry"),
    (scaled_penalty(1.5), "1.5 times what it should be"),
    # Rows that are not active in the test problems: the minimizer is right.
    (changed(lambda H, f, A, b: (H, f, np.delete(A, 1, 0), np.delete(b, 1))),
     "row 2 of W_hard is missing from A or changed"),
    (changed(lambda H, f, A, b: (H, f, np.delete(A, 4, 0), np.delete(b, 4))),
     "row 3 of W_soft is missing from A or changed"),
    (changed(lambda H, f, A, b: (H, f, np.vstack([A, np.r_[1.0, 0, 0, 0]]), np.r_[b, 50.0])),
     "neither a hard nor a soft row"),
    (changed(lambda H, f, A, b: (H + np.block([[np.zeros((3, 3)), 0.5 * np.ones((3, 1))],
                                                [0.5 * np.ones((1, 3)), np.zeros((1, 1))]]),
                                 f, A, b)), "couples qdot and delta"),
], ids=["one slack per row", "slack on hard rows", "+delta >= 0", "no slack column",
        "half penalty", "twice the penalty", "no penalty", "linear term", "penalty x 1.5",
        "inactive hard row dropped", "inactive soft row dropped", "an extra row", "cross term"])
def test_slack_qp_names_the_typical_mistakes(mistake, expected):
    rejects(ex.diagnose_slack_qp(mistake), expected)


@pytest.mark.parametrize("answer, expected", [
    (lambda *data: (1, 2, 3), "four things"),
    (lambda *data: shared_slack(*data)[:2] + (None, None), "returned nothing for A, b"),
    (changed(lambda H, f, A, b: (H[:-1, :-1], f, A, b)), "H_aug must be (n + 1) x (n + 1)"),
    (changed(lambda H, f, A, b: (H, f[:-1], A, b)), "f_aug must have n + 1"),
    (changed(lambda H, f, A, b: (H, f, A[:, :-1], b)), "A must have n + 1"),
    (changed(lambda H, f, A, b: (H * np.nan, f, A, b)), "nan or inf"),
    (changed(lambda H, f, A, b: (H, f, np.vstack([A] * 30), np.tile(b, 30))), "A has 150 rows"),
    (lambda *data: 1 / 0, "raised ZeroDivisionError"),
    (lambda H: H, "raised TypeError"),
    ("H_aug", "must be a function"),
], ids=["three things", "None inside", "H shape", "f shape", "A shape", "nan", "150 rows", "raises",
        "signature", "string"])
def test_slack_qp_explains_unreadable_answers(answer, expected):
    rejects(ex.diagnose_slack_qp(answer), expected)


def test_slack_qp_says_when_it_is_not_answered():
    not_answered(ex.diagnose_slack_qp(...), 13)
    not_answered(ex.diagnose_slack_qp(lambda *data: ...), 13)


def test_the_slack_qp_test_problems_need_the_slack_and_its_weight():
    # The check is only as strict as its problems: in each one the soft rows
    # cannot all hold (no slack: no solution), in one of them the weight of
    # the slack changes the minimizer, and no row follows from the others (so
    # that a dropped row shows, active or not).
    from robots.exercises.going_further import _shared_slack_reference, _slack_problems, _solve
    from robots.exercises.rows import restricts
    weight_matters = False
    for data in _slack_problems():
        H, f, W_hard, w_hard, W_soft, w_soft, rho = data
        A = np.block([[W_hard, np.zeros((2, 1))], [W_soft, -np.ones((3, 1))]])
        b = np.r_[w_hard, w_soft]
        for row in range(len(b)):
            others = np.delete(np.arange(len(b)), row)
            assert restricts(A[row], b[row], A[others], b[others]), f"row {row} is implied"
        reference = _shared_slack_reference(*data)
        assert reference[-1] > 1e-3, "the slack is used"
        without = W_soft @ _solve(H, f, W_hard, w_hard)[:len(f)] - w_soft
        assert without.max() > 1e-3, "without the slack a soft row would be broken"
        halved = _shared_slack_reference(*data, weight=0.5)
        weight_matters |= not np.allclose(halved, reference, atol=1e-6)
    assert weight_matters


# --- Exercise 14: how long may the step be? --------------------------------------

EXCURSION = TAU * V**2 / (2 * R * ETA)
LARGEST_TAU = 2 * R * ETA * TOLERANCE / V**2


def diagnose_sampled(excursion, largest_tau):
    return ex.diagnose_sampled_excursion(excursion, largest_tau, R, V, TAU, ETA, TOLERANCE)


@pytest.mark.parametrize("excursion, largest_tau", [
    (EXCURSION, LARGEST_TAU),
    (np.sqrt(R**2 + TAU * V**2 / ETA) - R, ((R + TOLERANCE)**2 - R**2) * ETA / V**2),
    (np.float32(EXCURSION), np.float64(LARGEST_TAU)),
    (0.00107, 0.00375),                             # typed with its digits
], ids=["approximate", "exact", "numpy scalars", "typed"])
def test_sampled_excursion_accepts_equivalent_forms(excursion, largest_tau):
    accepts(diagnose_sampled(excursion, largest_tau))


@pytest.mark.parametrize("excursion, largest_tau, expected", [
    (TAU**2 * V**2 / (2 * R), LARGEST_TAU, "what one step leaves"),
    (TAU * V**2 / ETA, LARGEST_TAU, "squared distance D"),
    (TAU * V**2 / (2 * R), LARGEST_TAU, "leaves out the VFI gain"),
    (TAU * V / (2 * R * ETA), LARGEST_TAU, "uses V where V^2 is meant"),
    (-EXCURSION, LARGEST_TAU, "must be positive"),
    (EXCURSION, np.sqrt(2 * R * TOLERANCE) / V, "one step's miss"),
    (EXCURSION, 2 * R * TOLERANCE / V**2, "leaves out eta_d"),
    (EXCURSION, -LARGEST_TAU, "positive time"),
    (TAU * V**2 / (R * ETA), LARGEST_TAU, "about 2R, not R"),
    (1000 * EXCURSION, LARGEST_TAU, "looks like millimetres"),
    (EXCURSION, 1000 * LARGEST_TAU, "looks like milliseconds"),
], ids=["one step", "in D", "no gain", "V not squared", "negative", "tau from one step",
        "tau without gain", "negative tau", "a forgotten 2", "in mm", "in ms"])
def test_sampled_excursion_names_the_typical_mistakes(excursion, largest_tau, expected):
    message = rejects(diagnose_sampled(excursion, largest_tau), expected)
    for value in (EXCURSION, LARGEST_TAU):       # the answer is never shown
        assert f"{value:.4f}" not in message and f"{value:g}" not in message


#: The exercise's typical mistakes on the excursion, by name.
EXCURSION_MISTAKES = {
    "one step": TAU**2 * V**2 / (2 * R), "in D": TAU * V**2 / ETA,
    "no gain": TAU * V**2 / (2 * R), "V not squared": TAU * V / (2 * R * ETA),
    "a forgotten 2": TAU * V**2 / (R * ETA), "in mm": 1000 * EXCURSION,
    "no gain and a forgotten 2": TAU * V**2 / R, "the gain upside down": TAU * V**2 * ETA / (2 * R),
}


def test_the_exercise_data_keep_every_mistake_apart():
    # With eta_d = 2, "a forgotten 2" and "no gain" gave the same number and one
    # message for both. The data must keep every mistake, and the right answer,
    # more than the check's 1 % apart (here at least 10 %).
    values = sorted([EXCURSION, *EXCURSION_MISTAKES.values()])
    assert all(b > 1.1 * a for a, b in zip(values, values[1:])), values


@pytest.mark.parametrize("excursion, largest_tau, expected", [
    ("0.0025", LARGEST_TAU, "must be a number"),
    (EXCURSION, [LARGEST_TAU], "must be a number"),
    (True, LARGEST_TAU, "must be a number"),
    (float("nan"), LARGEST_TAU, "nan or inf"),
    (DQ([EXCURSION]), LARGEST_TAU, "must be a number"),
], ids=["string", "list", "bool", "nan", "DQ"])
def test_sampled_excursion_explains_unreadable_answers(excursion, largest_tau, expected):
    rejects(diagnose_sampled(excursion, largest_tau), expected)


def test_sampled_excursion_says_when_it_is_not_answered():
    not_answered(diagnose_sampled(..., LARGEST_TAU), 14)
    not_answered(diagnose_sampled(EXCURSION, None), 14)


def test_checks_print_their_feedback_wrapped(capsys):
    assert ex.check_sampled_excursion(-EXCURSION, LARGEST_TAU, R, V, TAU, ETA, TOLERANCE) is None
    printed = capsys.readouterr().out
    assert printed.startswith("Not yet. gf14_excursion must be positive")
    assert max(len(line) for line in printed.splitlines()) <= ex.WIDTH


# --- Exercise 15: which row may give way? -----------------------------------------
# The check runs the learner's rows in its own scene and judges the motion, so
# the tests give it choices, not wordings.

def all_hard(q, t):
    return (*EMPTY, *stack(soften_joint_limits(q), soften_wall_rows(q, t, 0.5),
                           soften_wall_rows(q, t, 0.0)))


@pytest.mark.parametrize("choice", [
    layered_rows,
    # the hard rows first in the stack, the soft rows scaled by a positive factor
    lambda q, t: (*[3 * part for part in soften_wall_rows(q, t, 0.5)],
                  *stack(soften_wall_rows(q, t, 0.0), soften_joint_limits(q))),
    # no margin at all: the contact rows and the joint limits hard (safe, and it goes on)
    lambda q, t: (*EMPTY, *stack(soften_joint_limits(q), soften_wall_rows(q, t, 0.0))),
    # lists and a 1-D soft part of one row per frame
    lambda q, t: tuple(np.asarray(part).tolist() for part in layered_rows(q, t)),
], ids=["layered", "reordered and scaled", "no margin", "lists"])
def test_softening_accepts_every_choice_whose_run_is_safe(choice):
    diagnosis = ex.diagnose_softened_constraint(choice)
    accepts(diagnosis)
    assert "ran to the end" in diagnosis[1]


@pytest.mark.parametrize("choice, expected", [
    (all_hard, "your hard rows conflict"),
    (lambda q, t: (*soften_wall_rows(q, t, 0.5), *soften_joint_limits(q)), "behind the wall"),
    (lambda q, t: (*stack(soften_wall_rows(q, t, 0.5), soften_wall_rows(q, t, 0.0)),
                   *soften_joint_limits(q)), "behind the wall"),
    (lambda q, t: (*soften_joint_limits(q), *stack(soften_wall_rows(q, t, 0.5),
                                                   soften_wall_rows(q, t, 0.0))),
     "beyond its limit"),
    (lambda q, t: (*EMPTY, *EMPTY), "behind the wall"),
    # A robot told to stand (almost) still, |u_j| <= 0.001: the wall comes to it.
    (lambda q, t: (*EMPTY, np.vstack([np.eye(7), -np.eye(7)]), np.full(14, 1e-3)),
     "behind the wall"),
    # The contact rows hard but the joint limits left out: the arm goes past them.
    (lambda q, t: (*soften_wall_rows(q, t, 0.5), *soften_wall_rows(q, t, 0.0)),
     "beyond its limit"),
], ids=["all hard", "margin soft, no contact", "contact soft too", "limits soft", "no rows",
        "stand still", "no joint limits"])
def test_softening_judges_the_run_of_every_wrong_choice(choice, expected):
    rejects(ex.diagnose_softened_constraint(choice), expected)


@pytest.mark.parametrize("answer, expected", [
    (lambda q, t: layered_rows(q, t)[:2], "four things"),
    (lambda q, t: (np.ones((7, 6)), np.ones(7), *EMPTY), "7 columns"),
    (lambda q, t: (*EMPTY, np.ones((500, 7)), np.ones(500)), "500 hard rows"),
    (lambda q, t: (*EMPTY, np.full((1, 7), np.nan), np.ones(1)), "nan or inf"),
    (lambda q, t: 1 / 0, "raised ZeroDivisionError"),
    (lambda q: layered_rows(q, 0.0), "raised TypeError"),
    ("layered", "must be a function"),
], ids=["two things", "columns", "too many rows", "nan", "raises", "signature", "string"])
def test_softening_explains_unreadable_answers(answer, expected):
    rejects(ex.diagnose_softened_constraint(answer), expected)


def test_softening_says_when_it_is_not_answered():
    not_answered(ex.diagnose_softened_constraint(...), 15)
    not_answered(ex.diagnose_softened_constraint(lambda q, t: ...), 15)


def test_softening_judges_the_motion_not_the_learners_rows():
    # A learner who tampers with the scene (rows that claim the wall is far away)
    # is judged by the check's own geometry: the frames go behind the real wall.
    def far_wall(q, t):
        W, w = soften_wall_rows(q, t, 0.0)
        return (*EMPTY, *stack(soften_joint_limits(q), (W, w + 10.0)))
    rejects(ex.diagnose_softened_constraint(far_wall), "behind the wall")


# --- the numbers the book shows --------------------------------------------------

def exercise_directives(page):
    """How many {exercise} directives a page of the book holds."""
    directive = re.compile(r"^:{3,}\{exercise\}", re.M)
    notebook = ROOT / f"{page}.ipynb"
    if notebook.is_file():
        return sum(len(directive.findall(cell.source))
                   for cell in nbformat.read(notebook, as_version=4).cells
                   if cell.cell_type == "markdown")
    return len(directive.findall((ROOT / f"{page}.md").read_text()))


def test_the_exercise_numbers_are_the_ones_the_book_shows():
    # sphinx-exercise numbers exercises through the whole book, in the order
    # of _toc.yml: the chapter's first is one more than all those before it,
    # and its checks ("Exercise N is not answered yet") and answer cells must
    # say the same N.
    pages = toc_pages()
    chapter = "notebooks/" + GOING_FURTHER.notebook.removesuffix(".ipynb")
    before = sum(exercise_directives(page) for page in pages[:pages.index(chapter)])
    numbers = [e.number for e in ex.exercises(GOING_FURTHER)]
    assert numbers == list(range(before + 1, before + 1 + exercise_directives(chapter))), (
        f"the book numbers this chapter's exercises from {before + 1}; the registry has "
        f"{numbers}: renumber them (cell ids, @exercise numbers, answer-cell comments)")
