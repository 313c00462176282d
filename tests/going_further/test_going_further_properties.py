"""Property-based tests of the chapter's exercise checks (exercises 11 to 13 and 15),
as tests/lesson/test_exercise_properties.py does for the lesson's.

For each check, hypothesis generates equivalent forms of the reference
answer (arrays, lists, tuples, a row where a vector is accepted, numpy
scalars, a real DQ, rows of a QP in any order or with positive factors,
exact and approximate formulas, round-off): every one must pass. It then
generates mutations (a changed, flipped, swapped or dropped entry, a factor,
the distance where its square is meant, another point, another link, a frozen
robot, a dropped or flipped QP row, a slack on the hard rows, ...): every one
must fail, and no message may show the reference answer. The example-based
tests in test_going_further_exercises.py keep the message meant for each
typical mistake.

The profile fixes the number of examples and derandomizes them, so that a
run is reproducible and bounded (`pytest --hypothesis-show-statistics`
prints how many each test generated).
"""
import numpy as np
from dqrobotics import DQ, vec4
from dqrobotics.robot_modeling import DQ_Kinematics
from going_further_data import (BAR_END, BAR_START, LINK, N, ROBOT, bar_ends_jacobian,
                                bar_jacobian, bar_line_jacobian, closest_on_segment,
                                frame, link_closest, residual, shared_slack, tip)
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from verdicts import PROFILE, fails_without_the_answer, leaked, passes, perturbation

from robots import exercises as ex
from robots.exercises.going_further import _slack_problems

# Exercises 11 and 12 call the learner's function at nine cases per example.
CALLS = settings(PROFILE, max_examples=60)


def factor_away_from(value, margin):
    """Strategy: a factor at least `margin` (relative) away from `value`,
    either sign."""
    size = st.one_of(st.floats(0.05, 1 - margin), st.floats(1 + margin, 20))
    return st.tuples(size, st.sampled_from([1.0, -1.0])).map(lambda p: p[0] * p[1] * value)


def recorded(function):
    """function, and the list of the arguments it is called with (the
    check's own cases, at which the leak test computes the reference)."""
    calls = []

    def wrapper(*args):
        calls.append(tuple(np.array(a, copy=True) if isinstance(a, np.ndarray) else a
                           for a in args))
        return function(*args)
    return wrapper, calls


# --- Exercise 11: the Jacobian of the squared distance from the tip to a bar -------

def bar_distance(q):
    t, _ = tip(q)
    c, _ = closest_on_segment(BAR_START, BAR_END, t)
    return float(np.linalg.norm(vec4(t - c)))


def dq_calls(q):
    """DQ Robotics' own Jacobians, case by case: point-to-line where the
    closest point is inside the bar, point-to-point at its ends."""
    _, s = closest_on_segment(BAR_START, BAR_END, tip(q)[0])
    return bar_line_jacobian(q) if 0 < s < 1 else bar_ends_jacobian(q)


def diagnose_bar(function):
    return ex.diagnose_bar_jacobian(function, ROBOT, BAR_START, BAR_END)


BAR_FORMS = {
    "1-D array": lambda J: J,
    "list": lambda J: J.tolist(),
    "tuple": lambda J: tuple(J.tolist()),
    "1 x n row": lambda J: J.reshape(1, N),
    "nested list": lambda J: J.reshape(1, N).tolist(),
}


@CALLS
@given(form=st.sampled_from(sorted(BAR_FORMS)), noise=st.floats(-5e-7, 5e-7),
       dq=st.booleans())
def test_bar_jacobian_accepts_every_form(form, noise, dq):
    # noise: an error of a learner's numerics (float32, finite differences,
    # typed digits), relative to the Jacobian's largest entry.
    source = dq_calls if dq else bar_jacobian

    def answer(q):
        J = np.ravel(source(q))
        return BAR_FORMS[form](J + noise * np.abs(J).max())
    passes(diagnose_bar(answer))


def free_fraction(q):
    """s0 of the tip's foot on the bar's line (not clamped)."""
    t, a, b = vec4(tip(q)[0]), vec4(BAR_START), vec4(BAR_END)
    return float((t - a) @ (b - a) / ((b - a) @ (b - a)))


def _bar_mutation(name, column, other, delta, factor, frame_index, boundary=(0.4, 0.6)):
    def changed(q):
        J = bar_jacobian(q).copy()
        if name == "an entry changed":
            J[column] += delta
        elif name == "a column's sign":
            J[column] = -J[column]
        elif name == "two columns swapped":
            J[[column, other]] = J[[other, column]]
        elif name == "a column dropped":
            J[column] = 0.0
        elif name == "a factor":
            J = factor * J
        elif name == "a frozen robot":
            J = np.zeros(N)
        elif name == "the transpose":
            J = J.reshape(N, 1)
        elif name == "the distance, not its square":
            J = J / (2 * bar_distance(q))
        elif name == "a joint frame, not the tip":
            J = bar_jacobian(q, point=lambda q: frame(q, frame_index))
        elif name == "the bar's line":
            J = np.ravel(bar_line_jacobian(q))
        elif name == "the nearer end":
            J = np.ravel(bar_ends_jacobian(q))
        elif name == "c - t":        # 2 (c - t)^T J_t: the reference's negative
            J = -J
        elif name == "a wrong case boundary":   # inside only for low < s0 < high
            s0 = free_fraction(q)
            if not boundary[0] < s0 < boundary[1] and 0 < s0 < 1:
                J = np.ravel(bar_ends_jacobian(q))
        return J
    return changed


BAR_MUTATIONS = ["an entry changed", "a column's sign", "two columns swapped",
                 "a column dropped", "a factor", "a frozen robot", "the transpose",
                 "the distance, not its square", "a joint frame, not the tip",
                 "the bar's line", "the nearer end", "c - t", "a wrong case boundary"]


@CALLS
@given(name=st.sampled_from(BAR_MUTATIONS), column=st.integers(0, N - 1),
       other=st.integers(0, N - 1), delta=perturbation(),
       factor=factor_away_from(1.0, 0.01), frame_index=st.integers(0, N - 2),
       boundary=st.tuples(st.floats(0.1, 0.45), st.floats(0.55, 0.9)))
def test_bar_jacobian_rejects_every_mutation(name, column, other, delta, factor, frame_index,
                                             boundary):
    # "A wrong case boundary": the check's cases cover (0, 0.1) and (0.9, 1), so
    # any boundary that misses those bins is found.
    assume(name != "two columns swapped" or column != other)
    function, calls = recorded(_bar_mutation(name, column, other, delta, factor, frame_index,
                                             boundary))
    diagnosis = diagnose_bar(function)
    references = [bar_jacobian(q) for q, in calls]
    if name == "two columns swapped":   # two columns can be equal at every case
        assume(any(abs(J[column] - J[other]) > 1e-6 for J in references))
    fails_without_the_answer(diagnosis, *references)


# --- Exercise 12: the residual of a moving ball for a link --------------------------

RESIDUAL_FORMS = {
    "float": lambda z, q, p, p_dot: z,
    "numpy float64": lambda z, q, p, p_dot: np.float64(z),
    "numpy float32": lambda z, q, p, p_dot: np.float32(z),
    "0-d array": lambda z, q, p, p_dot: np.array(z),
    "one-entry array": lambda z, q, p, p_dot: np.array([z]),
    "1 x 1 array": lambda z, q, p, p_dot: np.array([[z]]),
    "real DQ": lambda z, q, p, p_dot: DQ([z]),
    "DQ Robotics' residual": lambda z, q, p, p_dot: DQ_Kinematics.point_to_point_residual(
        link_closest(q, p)[2][0], p, p_dot),
}


@CALLS
@given(form=st.sampled_from(sorted(RESIDUAL_FORMS)), noise=st.floats(-5e-7, 5e-7))
def test_residual_accepts_every_form(form, noise):
    # noise: a learner's numerics, relative to the residual (at least 1).
    def answer(q, p, p_dot):
        zeta = residual(q, p, p_dot)
        return RESIDUAL_FORMS[form](zeta + noise * max(1.0, abs(zeta)), q, p, p_dot)
    passes(ex.diagnose_moving_ball_residual(answer, ROBOT, LINK))


RESIDUAL_MUTATIONS = ["a factor", "an offset", "another link", "a still ball",
                      "the link's start", "the link's end", "the distance, not its square",
                      "p_dot ignored", "the link's line", "z dropped", "a wrong case boundary"]


@CALLS
@given(name=st.sampled_from(RESIDUAL_MUTATIONS), factor=factor_away_from(1.0, 0.01),
       delta=perturbation(), link=st.integers(1, N).filter(lambda n: n != LINK),
       boundary=st.tuples(st.floats(0.1, 0.45), st.floats(0.55, 0.9)))
def test_residual_rejects_every_mutation(name, factor, delta, link, boundary):
    def mutated(q, p, p_dot):
        a, b, (c, _) = link_closest(q, p)
        if name == "z dropped":           # the robot is planar; the check's balls are not
            return float(2 * vec4(p - c)[1:3] @ vec4(p_dot)[1:3])
        if name == "a wrong case boundary":
            ab = vec4(b - a)
            s0 = float(vec4(p - a) @ ab / (ab @ ab))
            if not boundary[0] < s0 < boundary[1] and 0 < s0 < 1:
                end = a if s0 < 0.5 else b
                return float(2 * vec4(p - end) @ vec4(p_dot))
            return residual(q, p, p_dot)
        if name == "a factor":
            return factor * residual(q, p, p_dot)
        if name == "an offset":
            return residual(q, p, p_dot) + delta
        if name == "another link":
            return residual(q, p, p_dot, link)
        if name == "a still ball":
            return 0.0
        if name in ("the link's start", "the link's end"):
            end = a if name == "the link's start" else b
            return float(2 * vec4(p - end) @ vec4(p_dot))
        if name == "the distance, not its square":
            return residual(q, p, p_dot) / (2 * np.linalg.norm(vec4(p - c)))
        if name == "p_dot ignored":
            return float(2 * vec4(p - c) @ np.ones(4))
        ab = vec4(b - a)
        s = float(vec4(p - a) @ ab / (ab @ ab))
        return float(2 * vec4(p - (a + s * (b - a))) @ vec4(p_dot))

    function, calls = recorded(mutated)
    diagnosis = ex.diagnose_moving_ball_residual(function, ROBOT, LINK)
    fails_without_the_answer(diagnosis, *(residual(*case) for case in calls))


# --- Exercise 13: one slack shared by every soft row ---------------------------------

#: The most rows (hard and soft) of a test problem: the problems have several
#: sizes (exercise 13 asks for any), so each draw below is cut to a problem's.
ROWS = max(len(w_hard) + len(w_soft) for _, _, _, w_hard, _, w_soft, _ in _slack_problems())
CONTAINERS = {
    "arrays": lambda x: x,
    "lists": lambda x: x.tolist(),
    "tuples": lambda x: tuple(map(tuple, x)) if x.ndim == 2 else tuple(x.tolist()),
}


@PROFILE
@given(keys=st.lists(st.floats(0, 1), min_size=ROWS, max_size=ROWS, unique=True),
       factors=st.lists(st.floats(0.1, 10), min_size=ROWS, max_size=ROWS),
       repeated=st.lists(st.integers(0, ROWS - 1), max_size=2),
       objective=st.floats(0.1, 10), delta_row=st.booleans(), plus_delta=st.booleans(),
       container=st.sampled_from(sorted(CONTAINERS)))
def test_slack_qp_accepts_every_equivalent_qp(keys, factors, repeated, objective, delta_row,
                                              plus_delta, container):
    def build(*data):
        H, f, A, b = shared_slack(*data)
        rows, hard = len(b), len(data[3])
        if plus_delta:           # +delta: the same QP in -delta
            A = A.copy()
            A[hard:, -1] = 1.0
        order = np.argsort(keys[:rows])             # the rows in another order
        scale = np.array(factors[:rows])
        A, b = A[order] * scale[:, None], b[order] * scale
        again = [r % rows for r in repeated]        # a row or two repeated
        A, b = np.vstack([A, A[again]]), np.r_[b, b[again]]
        if delta_row and not plus_delta:     # delta >= 0, which the optimum keeps anyway
            A, b = np.vstack([A, np.r_[np.zeros(len(f) - 1), -1.0]]), np.r_[b, 0.0]
        return tuple(CONTAINERS[container](np.asarray(x)) for x in
                     (objective * H, objective * f, A, b))
    passes(ex.diagnose_slack_qp(build))


SLACK_MUTATIONS = ["a row dropped", "a row's sign", "a bound's sign", "a bound changed",
                   "a factor of 2 on a bound", "the penalty scaled", "a slack on a hard row",
                   "no slack on a soft row", "f's sign", "H scaled alone", "the transpose of A",
                   "delta's linear term", "a cross term in H_aug"]


@PROFILE
@given(name=st.sampled_from(SLACK_MUTATIONS), row=st.integers(0, ROWS - 1),
       hard=st.integers(0, ROWS - 1), soft=st.integers(0, ROWS - 1), delta=perturbation(),
       factor=factor_away_from(1.0, 0.1).map(abs))
def test_slack_qp_rejects_every_mutation(name, row, hard, soft, delta, factor):
    # Each draw is cut to the problem's sizes; a mutation of a hard row leaves
    # a problem without hard rows as it is (the others find it).
    def build(*data):
        H, f, A, b = (np.array(x, dtype=float) for x in shared_slack(*data))
        n = len(f) - 1
        m_hard, m_soft = len(data[3]), len(data[5])
        r, h, k = row % len(b), (hard % m_hard if m_hard else None), m_hard + soft % m_soft
        if name == "a row dropped":
            A, b = np.delete(A, r, axis=0), np.delete(b, r)
        elif name == "a row's sign":
            A[r] = -A[r]
        elif name == "a bound's sign":
            b[r] = -b[r]
        elif name == "a bound changed":
            b[r] += delta
        elif name == "a factor of 2 on a bound":
            b[r] *= 2
        elif name == "the penalty scaled":
            H[n, n] *= factor
        elif name == "a slack on a hard row" and h is not None:
            A[h, n] = -1.0
        elif name == "no slack on a soft row":
            A[k, n] = 0.0
        elif name == "f's sign":
            f = -f
        elif name == "H scaled alone":
            H[:n, :n] *= factor
        elif name == "the transpose of A":
            A = A.T
        elif name == "delta's linear term":
            f[n] = delta
        elif name == "a cross term in H_aug":    # symmetric, H_aug still positive definite
            H[r % n, n] = H[n, r % n] = min(0.9, 0.1 * factor) * np.sqrt(H[r % n, r % n] * H[n, n])
        return H, f, A, b
    correct, message = ex.diagnose_slack_qp(build)
    assert not correct, f"a wrong QP passed ({name}): {message}"
    references = [shared_slack(*data) for data in _slack_problems()]
    assert not leaked(message, *(part for ref in references for part in ref[:2])), message


# --- Exercise 15: how far a sampled loop leaves a keep-in sphere --------------------

@st.composite
def sphere_data(draw):
    """Data in the chapter's ranges: radius, speed, tau, eta_d (away from 1,
    where a missing gain would not show), tolerance."""
    return (draw(st.floats(0.05, 0.5)), draw(st.floats(0.1, 1.0)),
            draw(st.floats(0.001, 0.02)), draw(st.floats(1.5, 20.0)),
            draw(st.floats(0.0005, 0.005)))


def sampled_answers(R, V, tau, eta_d, tolerance, exact):
    if exact:
        return (np.sqrt(R**2 + tau * V**2 / eta_d) - R,
                ((R + tolerance)**2 - R**2) * eta_d / V**2)
    return tau * V**2 / (2 * R * eta_d), 2 * R * eta_d * tolerance / V**2


NUMBER_FORMS = {
    "float": float, "numpy float64": np.float64, "numpy float32": np.float32,
    "0-d array": np.array,
}


@PROFILE
@given(data=sphere_data(), exact=st.booleans(), forms=st.tuples(
    st.sampled_from(sorted(NUMBER_FORMS)), st.sampled_from(sorted(NUMBER_FORMS))),
    rounding=st.tuples(st.floats(-0.005, 0.005), st.floats(-0.005, 0.005)))
def test_sampled_excursion_accepts_every_form(data, exact, forms, rounding):
    excursion, largest_tau = sampled_answers(*data, exact)
    # Typed with three significant digits: within half a percent.
    answers = [NUMBER_FORMS[form](value * (1 + change))
               for form, value, change in zip(forms, (excursion, largest_tau), rounding)]
    passes(ex.diagnose_sampled_excursion(*answers, *data))


SAMPLED_MUTATIONS = ["a factor on the excursion", "a factor on tau", "one step's miss",
                     "the excursion of D", "no gain", "V, not V^2", "negative", "swapped",
                     "tau from one step", "tau without the gain", "tau with eta_d twice",
                     "a forgotten 2", "in mm", "in ms"]


@PROFILE
@given(data=sphere_data(), name=st.sampled_from(SAMPLED_MUTATIONS),
       factor=factor_away_from(1.0, 0.03))
def test_sampled_excursion_rejects_every_mutation(data, name, factor):
    R, V, tau, eta_d, tolerance = data
    excursion, largest_tau = sampled_answers(*data, exact=False)
    answer = {
        "a factor on the excursion": (factor * excursion, largest_tau),
        "a factor on tau": (excursion, factor * largest_tau),
        "one step's miss": (tau**2 * V**2 / (2 * R), largest_tau),
        "the excursion of D": (tau * V**2 / eta_d, largest_tau),
        "no gain": (tau * V**2 / (2 * R), largest_tau),
        "V, not V^2": (tau * V / (2 * R * eta_d), largest_tau),
        "negative": (-excursion, -largest_tau),
        "swapped": (largest_tau, excursion),
        "tau from one step": (excursion, np.sqrt(2 * R * tolerance) / V),
        "tau without the gain": (excursion, 2 * R * tolerance / V**2),
        "tau with eta_d twice": (excursion, largest_tau * eta_d),
        "a forgotten 2": (tau * V**2 / (R * eta_d), largest_tau),
        "in mm": (1000 * excursion, largest_tau),
        "in ms": (excursion, 1000 * largest_tau),
    }[name]
    right = [sampled_answers(*data, exact) for exact in (False, True)]
    # A mutation that happens to land within 1 % of a right answer is a right answer.
    for value, forms in zip(answer, zip(*right)):
        assume(all(abs(value - form) > 0.011 * abs(form) for form in forms)
               or value in forms)
    assume(answer != right[0] and answer != right[1])
    fails_without_the_answer(ex.diagnose_sampled_excursion(*answer, *data),
                             excursion, largest_tau)
