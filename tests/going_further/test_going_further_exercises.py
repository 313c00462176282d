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
from dqrobotics import DQ, dot, i_, vec4
from dqrobotics.robot_modeling import DQ_Kinematics
from going_further_data import (BAR_END, BAR_START, ETA, LINK, N, R, ROBOT, TAU, TOLERANCE, V,
                                bar_ends_jacobian, bar_jacobian, bar_line_jacobian,
                                central_difference, closest_on_segment, float32, frame,
                                layered_rows, layered_rows_by_differences, link_closest, residual,
                                seven_digits, shared_slack, tip, EMPTY, soften_joint_limits,
                                soften_wall_rows, stack)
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


def bar_squared_distance(q):
    t = tip(q)[0]
    return float(vec4(t - closest_on_segment(BAR_START, BAR_END, t)[0]) @ vec4(
        t - closest_on_segment(BAR_START, BAR_END, t)[0]))


#: Right answers at the precision of a learner's own numerics.
BAR_NUMERICS = {
    "central differences, h = 1e-4": lambda q: central_difference(bar_squared_distance, q, 1e-4),
    "central differences, h = 1e-6": lambda q: central_difference(bar_squared_distance, q, 1e-6),
    "float32": lambda q: float32(bar_jacobian(q)),
    "7 digits": lambda q: seven_digits(bar_jacobian(q)),
}


@pytest.mark.parametrize("name", list(BAR_NUMERICS))
def test_bar_jacobian_accepts_a_learners_numerics(name):
    accepts(diagnose_bar(BAR_NUMERICS[name]))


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


def right_where(message):
    """The kinds of closest point a message says the answer is right at, every case."""
    found = re.search(r"right at every case where the closest point is (.*?), and wrong", message)
    if not found:
        return set()
    names = {"inside the bar": "inside", "bar_start": "start", "bar_end": "end",
             "inside the link": "inside", "its start": "start", "its end": "end"}
    return {names[part] for part in found.group(1).split(" or ")}


@pytest.mark.parametrize("wrong_where", [
    lambda q: q[0] > 0,                      # about half of every kind of case
    lambda q: free_fraction(q) > 1.05,       # only some of the cases at bar_end
    lambda q: free_fraction(q) < -0.05,      # only some at bar_start
    lambda q: 0.5 < free_fraction(q) < 1,    # only some inside
], ids=["half of every kind", "some end cases", "some start cases", "some inside cases"])
def test_bar_jacobian_never_calls_a_kind_right_where_a_case_of_it_is_wrong(wrong_where):
    # Wrong at some cases only (an entry off where wrong_where(q) holds): a kind
    # the message calls right must be right at every one of its cases.
    seen = []
    def partly_wrong(q):
        seen.append(q.copy())
        J = bar_jacobian(q).copy()
        if wrong_where(q):
            J[2] += 0.5
        return J
    message = rejects(diagnose_bar(partly_wrong), "first wrong entry")
    def kind(q):
        s0 = free_fraction(q)
        return "start" if s0 <= 0 else "end" if s0 >= 1 else "inside"
    wrong_kinds = {kind(q) for q in seen if wrong_where(q)}
    assert not right_where(message) & wrong_kinds, message
    assert right_where(message) == {kind(q) for q in seen} - wrong_kinds, message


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


def squared_distance_to_link(q, p):
    _, _, (c, _) = link_closest(q, p)
    return float(vec4(p - c) @ vec4(p - c))


def residual_by_differences(h):
    """zeta as a learner may compute it: central differences of D in time,
    the ball moved by +-h p_dot."""
    return lambda q, p, p_dot: (squared_distance_to_link(q, p + h * p_dot)
                                - squared_distance_to_link(q, p - h * p_dot)) / (2 * h)


@pytest.mark.parametrize("form", [
    residual_by_differences(1e-4),
    residual_by_differences(1e-6),
    lambda q, p, p_dot: float32(residual(q, p, p_dot)),
    lambda q, p, p_dot: seven_digits(residual(q, p, p_dot)),
], ids=["central differences, h = 1e-4", "central differences, h = 1e-6", "float32", "7 digits"])
def test_residual_accepts_a_learners_numerics(form):
    accepts(diagnose_residual(form))


def test_the_generic_residual_message_names_no_mistake_it_did_not_find():
    # Wrong at one kind of case only, by an offset: neither a wrong link nor a
    # dropped coordinate, so the message says neither.
    def offset_at_the_ends(q, p, p_dot):
        a, b, (c, s) = link_closest(q, p)
        return residual(q, p, p_dot) + (0.5 if s in (0.0, 1.0) else 0.0)
    message = rejects(diagnose_residual(offset_at_the_ends), "wrong at check case")
    assert "coordinates" not in message and "link 4" not in message
    assert "right at every case where the closest point is inside the link" in message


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


@pytest.mark.parametrize("answered_link, checked_link", [(3, 4), (2, 3), (4, 3), (1, 7)])
def test_residual_of_another_link_is_named(answered_link, checked_link):
    # An off-by-one in link_ends, or the residual written for another link:
    # the message names both links, and does not blame the coordinates.
    message = rejects(diagnose_residual(
        lambda q, p, p_dot: residual(q, p, p_dot, answered_link), link=checked_link),
        f"the one of link {answered_link}, not of link {checked_link}")
    assert "coordinates" not in message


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
    """shared_slack, with its result passed through edit(H_aug, f_aug, A, b,
    hard), hard the number of hard rows (the first rows of A)."""
    return lambda *data: edit(*shared_slack(*data), len(data[3]))


def one_slack_per_row(H, f, W_hard, w_hard, W_soft, w_soft, rho):
    n, m = len(f), len(w_soft)
    H_aug = np.block([[H, np.zeros((n, m))], [np.zeros((m, n)), rho * np.eye(m)]])
    A = np.block([[W_hard, np.zeros((len(w_hard), m))], [W_soft, -np.eye(m)]])
    return H_aug, np.concatenate([f, np.zeros(m)]), A, np.concatenate([w_hard, w_soft])


def with_column(value_hard, value_soft, extra_row=False):
    def edit(H, f, A, b, hard):
        A = A.copy()
        A[:hard, -1], A[hard:, -1] = value_hard, value_soft
        if extra_row:
            A, b = np.vstack([A, np.r_[np.zeros(len(f) - 1), -1.0]]), np.r_[b, 0.0]
        return H, f, A, b
    return changed(edit)


def scaled_penalty(factor):
    def edit(H, f, A, b, hard):
        H = H.copy()
        H[-1, -1] *= factor
        return H, f, A, b
    return changed(edit)


def hard_coded(H, f, W_hard, w_hard, W_soft, w_soft, rho):
    """The reference, written for the chapter's example only: n = 3, 2 hard
    and 3 soft rows."""
    H_aug = np.block([[H, np.zeros((3, 1))], [np.zeros((1, 3)), rho * np.eye(1)]])
    A = np.block([[W_hard, np.zeros((2, 1))], [W_soft, -np.ones((3, 1))]])
    return H_aug, np.r_[f, 0.0], A, np.r_[w_hard, w_soft]


def by_stacking(H, f, W_hard, w_hard, W_soft, w_soft, rho):
    """Another right answer: the blocks stacked by hand, sizes from the rows."""
    n = H.shape[0]
    H_aug = np.zeros((n + 1, n + 1))
    H_aug[:n, :n], H_aug[n, n] = H, rho
    A = np.vstack([np.hstack([W_hard, np.zeros((W_hard.shape[0], 1))]),
                   np.hstack([W_soft, -np.ones((W_soft.shape[0], 1))])])
    return H_aug, np.append(f, 0.0), A, np.append(w_hard, w_soft)


def delta_first(H, f, W_hard, w_hard, W_soft, w_soft, rho):
    """The right QP in the order [delta; qdot]."""
    H_aug, f_aug, A, b = shared_slack(H, f, W_hard, w_hard, W_soft, w_soft, rho)
    order = np.r_[len(f), np.arange(len(f))]
    return H_aug[np.ix_(order, order)], f_aug[order], A[:, order], b


def float32_qp(*data):
    return tuple(float32(part) for part in shared_slack(*data))


def seven_digit_qp(*data):
    return tuple(seven_digits(part) for part in shared_slack(*data))


@pytest.mark.parametrize("form", [
    shared_slack,
    by_stacking,
    changed(lambda H, f, A, b, hard: (H, f, A[::-1], b[::-1])),                  # row order
    changed(lambda H, f, A, b, hard: (H, f, 3 * A, 3 * b)),                      # row scaling
    changed(lambda H, f, A, b, hard: (2 * H, 2 * f, A, b)),                      # objective x 2
    with_column(0.0, -1.0, extra_row=True),                                      # delta >= 0
    with_column(0.0, 1.0),                                                       # +delta, free
    changed(lambda H, f, A, b, hard: (H.tolist(), list(f), A.tolist(), list(b))),  # lists
    float32_qp,
    seven_digit_qp,
], ids=["reference", "stacked by hand", "row order", "row scaling", "objective scaled",
        "delta >= 0 row", "plus delta", "lists", "float32", "7 digits"])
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
    (changed(lambda H, f, A, b, hard: (H, np.r_[f[:-1], 1.0], A, b)), "f_aug's last entry"),
    (scaled_penalty(1.5), "1.5 times what it should be"),
    # Rows that are not active in the test problems: the minimizer is right.
    (changed(lambda H, f, A, b, hard: (H, f, np.delete(A, 1, 0), np.delete(b, 1))),
     "row 2 of W_hard is missing from A or changed"),
    (changed(lambda H, f, A, b, hard: (H, f, np.delete(A, 4, 0), np.delete(b, 4))),
     "row 3 of W_soft is missing from A or changed"),
    (changed(lambda H, f, A, b, hard: (H, f, np.vstack([A, np.r_[1.0, np.zeros(len(f) - 1)]]),
                                       np.r_[b, 50.0])),
     "neither a hard nor a soft row"),
    (changed(lambda H, f, A, b, hard: (H + np.block([[np.zeros((3, 3)), 0.5 * np.ones((3, 1))],
                                                      [0.5 * np.ones((1, 3)), np.zeros((1, 1))]]),
                                       f, A, b)), "couples qdot and delta"),
    (changed(lambda H, f, A, b, hard: (H, np.r_[np.zeros(len(f) - 1), 0.0], A, b)),
     "f_aug has no f"),
    (delta_first, "in the order [delta; qdot]"),
    (hard_coded, "must work for any sizes"),
], ids=["one slack per row", "slack on hard rows", "+delta >= 0", "no slack column",
        "half penalty", "twice the penalty", "no penalty", "linear term", "penalty x 1.5",
        "inactive hard row dropped", "inactive soft row dropped", "an extra row", "cross term",
        "f dropped", "delta first", "hard-coded sizes"])
def test_slack_qp_names_the_typical_mistakes(mistake, expected):
    message = rejects(ex.diagnose_slack_qp(mistake), expected)
    if expected != "f_aug's last entry":
        assert "f_aug's last entry" not in message, message
    if expected != "check the rows of A":
        assert "check the rows of A" not in message, message


@pytest.mark.parametrize("answer, expected", [
    (lambda *data: (1, 2, 3), "four things"),
    (lambda *data: shared_slack(*data)[:2] + (None, None), "returned nothing for A, b"),
    (changed(lambda H, f, A, b, hard: (H[:-1, :-1], f, A, b)), "H_aug must be (n + 1) x (n + 1)"),
    (changed(lambda H, f, A, b, hard: (H, f[:-1], A, b)), "f_aug must have n + 1"),
    (changed(lambda H, f, A, b, hard: (H, f, A[:, :-1], b)), "A must have n + 1"),
    (changed(lambda H, f, A, b, hard: (H * np.nan, f, A, b)), "nan or inf"),
    (changed(lambda H, f, A, b, hard: (H, f, np.vstack([A] * 30), np.tile(b, 30))),
     "A has 150 rows"),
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
    # cannot all hold (no slack: no solution), in some of them the weight of
    # the slack changes the minimizer, and no row follows from the others (so
    # that a dropped row shows, active or not).
    from robots.exercises.going_further import _shared_slack_reference, _slack_problems, _solve
    from robots.exercises.rows import restricts
    weight_matters = 0
    for data in _slack_problems():
        H, f, W_hard, w_hard, W_soft, w_soft, rho = data
        n, m_hard, m_soft = len(f), len(w_hard), len(w_soft)
        A = np.block([[W_hard, np.zeros((m_hard, 1))], [W_soft, -np.ones((m_soft, 1))]])
        b = np.r_[w_hard, w_soft]
        for row in range(len(b)):
            others = np.delete(np.arange(len(b)), row)
            assert restricts(A[row], b[row], A[others], b[others]), f"row {row} is implied"
        reference = _shared_slack_reference(*data)
        assert reference[-1] > 1e-3, "the slack is used"
        if m_hard:
            free = _solve(H, f, W_hard, w_hard)[:n]
        else:
            free = np.linalg.solve(H, -f)
        assert (W_soft @ free - w_soft).max() > 1e-3, "without the slack a soft row would be broken"
        halved = _shared_slack_reference(*data, weight=0.5)
        weight_matters += not np.allclose(halved, reference, atol=1e-6)
    assert weight_matters >= 2


def test_the_slack_qp_check_runs_at_other_sizes():
    # "For any sizes of the inputs": the check's problems have other sizes than
    # the chapter's example (n = 3, 2 hard and 3 soft rows), down to no hard
    # row and up to the planar arm's 7 joints; the answer is called at each.
    from robots.exercises.going_further import _slack_problems
    sizes = {(len(f), len(w_hard), len(w_soft))
             for _, f, _, w_hard, _, w_soft, _ in _slack_problems()}
    assert len(sizes) >= 4 and (3, 2, 3) in sizes
    assert min(m for _, m, _ in sizes) == 0 and max(n for n, _, _ in sizes) == 7
    assert any(m_hard > 2 for _, m_hard, _ in sizes) and any(m_soft == 1 for *_, m_soft in sizes)
    called = []
    def spy(*data):
        called.append((len(data[1]), len(data[3]), len(data[5])))
        return shared_slack(*data)
    accepts(ex.diagnose_slack_qp(spy))
    assert set(called) == sizes


# --- Exercise 14: which row may give way? -----------------------------------------
# The check runs the learner's rows in its own scene, with a cheap and a dear
# slack, and judges the motions, so the tests give it choices, not wordings.

def all_hard(q, t):
    return (*EMPTY, *stack(soften_joint_limits(q), soften_wall_rows(q, t, 0.5),
                           soften_wall_rows(q, t, 0.0)))


def rows_in(convert):
    """layered_rows with every part passed through convert."""
    return lambda q, t: tuple(convert(np.asarray(part)) for part in layered_rows(q, t))


@pytest.mark.parametrize("choice", [
    layered_rows,
    # the hard rows first in the stack, the soft rows scaled by a positive factor
    lambda q, t: (*[3 * part for part in soften_wall_rows(q, t, 0.5)],
                  *stack(soften_wall_rows(q, t, 0.0), soften_joint_limits(q))),
    # lists
    rows_in(lambda part: part.tolist()),
    # a learner's numerics: the wall rows' Jacobians from central differences,
    # every row in float32, every number typed to 7 digits
    layered_rows_by_differences,
    rows_in(float32),
    rows_in(seven_digits),
], ids=["layered", "reordered and scaled", "lists", "central differences", "float32",
        "7 digits"])
def test_softening_accepts_every_choice_whose_runs_are_safe(choice):
    diagnosis = ex.diagnose_softened_constraint(choice)
    accepts(diagnosis)
    assert "both ran to the end" in diagnosis[1]


#: The natural mistakes, each with the words its message must contain: the
#: kind of row that was put in the wrong place, and what to do.
SOFTEN_MISTAKES = {
    "every row hard": (all_hard, ["your margin rows are hard", "only a soft row can"]),
    "no margin": (lambda q, t: (*EMPTY, *stack(soften_joint_limits(q), soften_wall_rows(q, t, 0.0))),
                  ["rho = 1000", "your rows keep no margin at all"]),
    "margin soft, no contact rows": (
        lambda q, t: (*soften_wall_rows(q, t, 0.5), *soften_joint_limits(q)),
        ["rho = 10,", "behind the wall", "nothing hard kept the frames off the wall"]),
    "contact rows soft": (
        lambda q, t: (*stack(soften_wall_rows(q, t, 0.5), soften_wall_rows(q, t, 0.0)),
                      *soften_joint_limits(q)),
        ["behind the wall", "your contact rows (margin 0) are soft"]),
    "joint limits soft": (
        lambda q, t: (*soften_joint_limits(q), *stack(soften_wall_rows(q, t, 0.5),
                                                      soften_wall_rows(q, t, 0.0))),
        ["beyond its limit", "a slack let the joint limits give way"]),
    "joint limits soft, layered wall": (
        lambda q, t: (*stack(soften_wall_rows(q, t, 0.5), soften_joint_limits(q)),
                      *soften_wall_rows(q, t, 0.0)),
        ["beyond its limit", "a slack let the joint limits give way"]),
    "every row soft": (
        lambda q, t: (*stack(soften_wall_rows(q, t, 0.5), soften_wall_rows(q, t, 0.0),
                             soften_joint_limits(q)), *EMPTY),
        ["every row of yours is soft"]),
    "no joint limits": (
        lambda q, t: (*soften_wall_rows(q, t, 0.5), *soften_wall_rows(q, t, 0.0)),
        ["beyond its limit", "your rows have no joint limits"]),
    "no rows": (lambda q, t: (*EMPTY, *EMPTY), ["your rows are empty"]),
    # A robot told to stand (almost) still, |u_j| <= 0.001: the wall comes to it.
    "stand still": (lambda q, t: (*EMPTY, np.vstack([np.eye(7), -np.eye(7)]), np.full(14, 1e-3)),
                    ["behind the wall", "nothing hard kept the frames off the wall"]),
}


@pytest.mark.parametrize("name", list(SOFTEN_MISTAKES))
def test_softening_names_every_wrong_choice(name):
    choice, words = SOFTEN_MISTAKES[name]
    message = rejects(ex.diagnose_softened_constraint(choice), words[0])
    for word in words[1:]:
        assert word in message, message


def test_softening_names_a_mistake_the_same_way_at_a_learners_numerics():
    # The message comes from where each kind of row is, found at the rows'
    # own precision: rows from central differences name the same mistake.
    def margin_only_by_differences(q, t):
        W, w = layered_rows_by_differences(q, t)[:2]
        return W, w, *soften_joint_limits(q)
    rejects(ex.diagnose_softened_constraint(margin_only_by_differences),
            "nothing hard kept the frames off the wall")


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
    not_answered(ex.diagnose_softened_constraint(...), 14)
    not_answered(ex.diagnose_softened_constraint(lambda q, t: ...), 14)


def test_softening_judges_the_motion_not_the_learners_rows():
    # A learner who tampers with the scene (rows that claim the wall is far away)
    # is judged by the check's own geometry: the frames go behind the real wall.
    def far_wall(q, t):
        W, w = soften_wall_rows(q, t, 0.0)
        return (*EMPTY, *stack(soften_joint_limits(q), (W, w + 10.0)))
    rejects(ex.diagnose_softened_constraint(far_wall), "behind the wall")


def test_the_softening_scene_is_the_answer_cells():
    # The check runs its own copy of the scene (SOFTEN_SCENE); the answer cell
    # states it to the learner, and the two must be the same scene.
    from robots.exercises.going_further import SOFTEN_SCENE
    cells = {cell.get("id"): cell.source for cell in nbformat.read(
        ROOT / "notebooks" / GOING_FURTHER.notebook, as_version=4).cells}
    given = {}
    exec(cells["gf14-answer"].split("\n\n\ndef ")[0], {"i_": i_}, given)
    assert (given["gf14_wall_start"], given["gf14_wall_speed"], given["gf14_wall_stop"]) == (
        SOFTEN_SCENE["wall_start"], SOFTEN_SCENE["wall_speed"], SOFTEN_SCENE["wall_stop"])
    assert given["gf14_margin"] == SOFTEN_SCENE["margin"]
    assert given["gf14_rhos"] == SOFTEN_SCENE["rhos"]
    assert given["gf14_steps"] * SOFTEN_SCENE["tau"] == SOFTEN_SCENE["duration"]
    assert vec4(given["gf14_target"])[1:].tolist() == list(SOFTEN_SCENE["target"])


# --- Exercise 15: how long may the step be? --------------------------------------

EXCURSION = TAU * V**2 / (2 * R * ETA)
LARGEST_TAU = 2 * R * ETA * TOLERANCE / V**2


def diagnose_sampled(excursion, largest_tau):
    return ex.diagnose_sampled_excursion(excursion, largest_tau, R, V, TAU, ETA, TOLERANCE)


@pytest.mark.parametrize("excursion, largest_tau", [
    (EXCURSION, LARGEST_TAU),
    (np.sqrt(R**2 + TAU * V**2 / ETA) - R, ((R + TOLERANCE)**2 - R**2) * ETA / V**2),
    (np.float32(EXCURSION), np.float64(LARGEST_TAU)),
    (0.00107, 0.00375),                             # typed with its digits
    (seven_digits(EXCURSION), seven_digits(LARGEST_TAU)),
    (float32(np.sqrt(R**2 + TAU * V**2 / ETA) - R), float32(LARGEST_TAU)),
], ids=["approximate", "exact", "numpy scalars", "typed", "7 digits", "float32"])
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
    not_answered(diagnose_sampled(..., LARGEST_TAU), 15)
    not_answered(diagnose_sampled(EXCURSION, None), 15)


def test_checks_print_their_feedback_wrapped(capsys):
    assert ex.check_sampled_excursion(-EXCURSION, LARGEST_TAU, R, V, TAU, ETA, TOLERANCE) is None
    printed = capsys.readouterr().out
    assert printed.startswith("Not yet. gf15_excursion must be positive")
    assert max(len(line) for line in printed.splitlines()) <= ex.WIDTH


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
