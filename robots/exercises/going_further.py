"""The exercises of the chapter "Going further" (notebooks/dq8_going_further.ipynb),
numbered 11 to 15: the book numbers exercises through all its pages, and the
lesson before this chapter has 10 (tests/going_further checks that the
numbers stay in step with the table of contents).

11. The Jacobian of a primitive of one's own: the squared distance from the
   tip to a bar (a workspace segment), as a function of q.
12. The residual of a moving ball for a link: the rate of change of the
   squared distance while q stays still and the ball moves.
13. A QP with one slack shared by all soft rows, for QPs of any size.
14. A judgement: which rows of a scene get a slack. The check runs the
   learner's choice in the scene, with a cheap and a dear slack, and judges
   the motions; its message names the kind of row that was wrongly placed.
15. The excursion of a sampled loop beyond a keep-in sphere, and the longest
   sampling time that keeps it small.

Checks 11 to 13 take the learner's function and call it on data of their own
(random configurations, random QPs), so an answer that is right only at one
point does not pass; they never print the reference.
"""
import numpy as np
from dqrobotics import DQ, translation, vec4, vec8
from dqrobotics.robot_control import ControlObjective, DQ_ClassicQPController
from dqrobotics.robot_modeling import DQ_Kinematics
from dqrobotics.solvers import DQ_QuadprogSolver

from robots.exercises.feedback import BadInput, NotAnswered, answered, array, number, verdict
from robots.exercises import rows
from robots.exercises.registry import Chapter, exercise
from robots.seven_dof_planar import SevenDofPlanarRobotDH

#: The chapter, notebooks/dq8_going_further.ipynb.
GOING_FURTHER = Chapter("dq8_going_further.ipynb", "gf")

# The cases on which checks 11 and 12 call the learner's function, by the free
# fraction s0 of the closest point (the foot of the perpendicular on the line):
# each bin of s0 gets its number of cases, so that the inside of the segment is
# covered across (0, 1) and near both of its ends, and a wrong case boundary
# (such as "inside only when 0.4 < s0 < 0.6") is found.
BINS = (("start", -np.inf, -0.1, 1), ("start", -0.1, 0.0, 1),
        ("inside", 0.0, 0.1, 2), ("inside", 0.1, 0.9, 2), ("inside", 0.9, 1.0, 2),
        ("end", 1.0, 1.1, 1), ("end", 1.1, np.inf, 1))
KINDS = ("inside", "start", "end")


# ------------------------------------------------------------------ shared --

def _call(function, name, *args):
    """The learner's function(*args); an exception becomes a message."""
    try:
        result = function(*args)
    except Exception as error:   # the learner's code: report it, never a traceback
        raise BadInput(f"Your {name} raised {type(error).__name__}: {error}") from None
    if result is Ellipsis:
        raise NotAnswered()
    if result is None:
        raise NotAnswered(f"your {name} returns None: make it return its result "
                          "(a `return` line).")
    return result


def _function(value, name, signature):
    answered(value)
    if not callable(value):
        raise BadInput(f"{name} must be a function, {signature}; yours is a "
                       f"{type(value).__name__}. Write it with def, as the answer cell does.")
    return value


def _closest(a, b, p):
    """The point of the segment from a to b closest to p (3-vectors), its
    fraction s along the segment, and the kind of point: inside, start, end."""
    ab = b - a
    s_free = float((p - a) @ ab / (ab @ ab))
    s = min(1.0, max(0.0, s_free))
    kind = "start" if s_free <= 0 else "end" if s_free >= 1 else "inside"
    return a + s * ab, s, s_free, kind


def _position(point):
    return vec4(point)[1:]


def _samples(rng, make, fraction_of):
    """Cases for every bin of BINS: draw make(rng) until each bin has its number
    of cases, binned by fraction_of(case), the free fraction s0 (the draws are
    seeded, so every run checks the same cases). Returns [(kind, case)]."""
    found = [[] for _ in BINS]
    for _ in range(20000):
        sample = make(rng)
        s_free = fraction_of(sample)
        for cases, (_, low, high, wanted) in zip(found, BINS):
            # s0 = 0 is a start and s0 = 1 an end, as _closest says
            inside_bin = (low < s_free <= high) if high <= 0 else (low <= s_free < high)
            if inside_bin and len(cases) < wanted:
                cases.append(sample)
        if all(len(cases) == wanted for cases, (*_, wanted) in zip(found, BINS)):
            return [(kind, case) for cases, (kind, *_) in zip(found, BINS) for case in cases]
    raise RuntimeError("could not draw the check's cases")   # a bug of the check


def _tip(robot, q):
    x = robot.fkm(q)
    J_t = DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q), x)
    return _position(translation(x)), J_t[1:]


def _frame(robot, q, i):
    """Position of joint frame i (-1: the base) and its translation Jacobian,
    3 rows, padded to n columns."""
    n = robot.get_dim_configuration_space()
    if i < 0:
        return _position(translation(robot.get_reference_frame())), np.zeros((3, n))
    x = robot.fkm(q, i)
    J = np.zeros((8, n))
    J[:, : i + 1] = robot.pose_jacobian(q, i)
    return _position(translation(x)), DQ_Kinematics.translation_jacobian(J, x)[1:]


def _pure(point, name):
    if not isinstance(point, DQ):
        raise BadInput(f"{name} must be a point, a pure quaternion (DQ) such as 3*i_ + 2*j_.")
    coefficients = vec8(point)
    if abs(coefficients[0]) > 1e-12 or np.any(np.abs(coefficients[4:]) > 1e-12):
        raise BadInput(f"{name} must be a pure quaternion, such as 3*i_ + 2*j_.")
    return coefficients[1:4]


def _row(value, name, n):
    """A Jacobian row of n entries, from (n,) or (1, n), or a clear message."""
    J = array(value, name)
    if J.shape in ((n,), (1, n)):
        return J.reshape(n)
    if J.shape in ((4, n), (3, n)):
        raise BadInput(f"{name} returned a {J.shape[0]} x {n} matrix: a translation "
                       "Jacobian. The distance Jacobian has one row: the translation "
                       "Jacobian multiplied on the left by the derivative of D with "
                       "respect to the position.")
    if J.shape == (n, 1):
        raise BadInput(f"{name} returned a column ({n} x 1); a Jacobian of a scalar is "
                       f"a row: give shape (1, {n}) or ({n},).")
    raise BadInput(f"{name} must return one row of {n} entries, shape (1, {n}) or ({n},); "
                   f"yours has shape {J.shape}.")


def _real(value, name):
    """A real number from a float, a one-entry array or a real DQ."""
    if isinstance(value, DQ):
        coefficients = vec8(value)
        if np.any(np.abs(coefficients[1:]) > 1e-12):
            raise BadInput(f"{name} returned a DQ that is not a real number ({value}); "
                           "the residual is a real number.")
        return float(coefficients[0])
    if isinstance(value, np.ndarray) and value.size == 1:
        value = value.reshape(()).item()
    if isinstance(value, np.ndarray):
        raise BadInput(f"{name} returned an array of shape {value.shape}; the residual "
                       "is one real number, not a Jacobian.")
    return number(value, name)


#: The feedback for the derivative of the distance where its square is meant.
UNSQUARED = ("Your answer is the derivative of the distance |t - c|, not of D, its square: "
             "D = |t - c|^2, and the derivative of a squared norm is 2 (t - c)^T times the "
             "derivative of t - c (lesson, section 7).")


#: An answer of exercises 11 and 12 matches the reference when no entry is off
#: by more than this, relative to the reference's largest entry (at least 1):
#: what a learner's own numerics give stays far below it (central differences
#: with h from 1e-6 to 1e-4, float32 arithmetic, numbers typed to 7 digits:
#: tests/going_further), and an entry that is wrong is off by far more.
MATCH = 1e-6


def _tolerance(reference):
    return MATCH * max(1.0, float(np.abs(reference).max(initial=0.0)))


def _matches(answer, reference):
    """answer has reference's shape and is within _tolerance(reference) of it."""
    answer, reference = np.asarray(answer, dtype=float), np.asarray(reference, dtype=float)
    return (answer.shape == reference.shape
            and float(np.abs(answer - reference).max(initial=0.0)) <= _tolerance(reference))


def _first_wrong_entry(answer, reference):
    """Index of the first entry off by more than the tolerance."""
    return int(np.flatnonzero(np.abs(np.ravel(answer) - np.ravel(reference))
                              > _tolerance(reference))[0])


def _boundary_hint(answers, cases, reference, fraction_of):
    """A hint when every wrong case is an inside case near an end of the
    segment (s0 within 0.1 of 0 or 1): a wrong boundary between the cases."""
    wrong = [fraction_of(case) for answer, (kind, case) in zip(answers, cases)
             if not _matches(answer, reference((kind, case)))]
    if wrong and all(0 < s < 0.1 or 0.9 < s < 1 for s in wrong):
        return (" It is wrong only where the closest point is inside the segment but near "
                "one of its ends: the foot of the perpendicular is the closest point for "
                "every s0 with 0 < s0 < 1, however near 0 or 1.")
    return ""


def _all(answers, variant, cases):
    """answers match variant(case) at every case."""
    return all(_matches(answer, variant(case)) for answer, case in zip(answers, cases))


def _kinds_hint(answers, cases, reference, where):
    """Where the answer is right at every case of a kind of closest point and
    wrong at some case of another kind, a sentence that says so (`where`
    names each kind); "" when every kind has a wrong case."""
    right, wrong = set(), set()
    for answer, (kind, case) in zip(answers, cases):
        (right if _matches(answer, reference((kind, case))) else wrong).add(kind)
    right -= wrong
    if not right:
        return ""
    def listed(kinds):
        return " or ".join(where[kind] for kind in KINDS if kind in kinds)
    return (f" It is right at every case where the closest point is {listed(right)}, and "
            f"wrong where it is {listed(wrong)}: look at that case.")


def _inner_frame(answers, cases, reference):
    """The first joint (1 ... n) whose column is zero in every answer though
    not in the reference, or None."""
    answers = np.array(answers)
    references = np.array([reference(case) for case in cases])
    for column in range(answers.shape[1]):
        if np.all(np.abs(answers[:, column]) < 1e-12) and np.any(np.abs(references[:, column]) > 1e-6):
            return column + 1
    return None


# ---------------------------------------------------------------------------
# Exercise 11: the squared distance from the tip to a bar (section 1)

@exercise(GOING_FURTHER, 11)
def diagnose_bar_jacobian(jacobian, robot, bar_start, bar_end):
    """jacobian(q) -> J_D, the 1 x n Jacobian of D(q), the squared distance
    from the robot's tip t(q) to the bar from bar_start to bar_end (a fixed
    segment): J_D = 2 vec4(t - c)^T J_t, with c the bar's point closest to t."""
    jacobian = _function(jacobian, "gf11_jacobian", "gf11_jacobian(q) returning J_D at q")
    e1, e2 = _pure(bar_start, "bar_start"), _pure(bar_end, "bar_end")
    if np.linalg.norm(e2 - e1) < 1e-9:
        raise BadInput("bar_start and bar_end are the same point: a bar has two ends.")
    n = robot.get_dim_configuration_space()

    def fraction_of(q):
        return _closest(e1, e2, _tip(robot, q)[0])[2]

    cases = _samples(np.random.default_rng(17), lambda rng: rng.uniform(-np.pi, np.pi, n),
                     fraction_of)

    def with_point(point):
        """2 (t - c)^T J_t for a point c chosen by point(t, (c, s, s_free, kind))."""
        def variant(case):
            _, q = case
            t, J_t = _tip(robot, q)
            return 2 * (t - point(t, _closest(e1, e2, t))) @ J_t
        return variant

    reference = with_point(lambda t, closest: closest[0])

    def unsquared(case):
        """The Jacobian of the distance |t - c| itself: J_D / (2 |t - c|)."""
        t = _tip(robot, case[1])[0]
        return reference(case) / (2 * np.linalg.norm(t - _closest(e1, e2, t)[0]))

    on_line = with_point(lambda t, closest: e1 + closest[2] * (e2 - e1))
    nearest_end = with_point(lambda t, closest: e1 if closest[1] < 0.5 else e2)
    answers = [_row(_call(jacobian, "gf11_jacobian", q.copy()), "gf11_jacobian", n)
               for _, q in cases]

    if _all(answers, reference, cases):
        return verdict([], f"Your Jacobian matches the analytic one at {len(cases)} "
                       "configurations, with the bar's closest point inside it and at "
                       "either end.")
    scaled = {factor: _all(answers, lambda c, f=factor: f * reference(c), cases)
              for factor in (-1.0, 0.5, 2.0, -0.5, -2.0)}
    if scaled[-1.0]:
        problem = ("Every entry has the wrong sign: D = |t - c|^2 grows when the tip moves "
                   "away from c, so its Jacobian is 2 (t - c)^T J_t, not 2 (c - t)^T J_t.")
    elif scaled[0.5] or scaled[-0.5]:
        problem = ("Your Jacobian is half of the right one: the derivative of a squared norm "
                   "brings a factor 2 (lesson, section 7).")
    elif scaled[2.0] or scaled[-2.0]:
        problem = "Your Jacobian is twice the right one: the factor 2 appears once."
    elif _all(answers, on_line, cases):
        problem = ("Right where the tip's closest point lies inside the bar, wrong where it "
                   "is an end of the bar: you measured the distance to the bar's infinite "
                   "line. Clamp s to [0, 1], as closest_on_segment does.")
    elif _inner_frame(answers, cases, reference):
        joint = _inner_frame(answers, cases, reference)
        problem = (f"The column of joint {joint} is zero at every configuration, but joint "
                   f"{joint} moves the tip: your point is a joint frame before the tip. The "
                   "tip is robot.fkm(q), with the Jacobian robot.pose_jacobian(q).")
    elif _all(answers, nearest_end, cases):
        problem = ("Right where the tip is nearest an end of the bar, wrong where its "
                   "closest point lies inside the bar: there c is not an end but the foot "
                   "of the perpendicular from t to the bar.")
    elif _all(answers, unsquared, cases):
        problem = (UNSQUARED + " For the tip and the bar, J_D = 2 vec4(t - c)^T J_t, which "
                   "is 2 |t - c| times the distance's Jacobian.")
    else:
        index = next(k for k, (answer, case) in enumerate(zip(answers, cases))
                     if not _matches(answer, reference(case)))
        kind, _ = cases[index]
        entry = _first_wrong_entry(answers[index], reference(cases[index]))
        where = {"inside": "inside the bar", "start": "bar_start", "end": "bar_end"}
        problem = (f"At check configuration {index + 1} (the tip's closest point is "
                   f"{where[kind]}), entry [0, {entry}], the column of joint {entry + 1}, is the "
                   "first wrong entry.")
        problem += _kinds_hint(answers, cases, reference, where)
        problem += _boundary_hint(answers, cases, reference,
                                  lambda q: _closest(e1, e2, _tip(robot, q)[0])[2])
        problem += (" Is t the tip, robot.fkm(q), and c the bar's point closest to it at "
                    "that q?")
    return verdict([problem], "")


# ---------------------------------------------------------------------------
# Exercise 12: the residual of a moving ball for a link (section 2)

@exercise(GOING_FURTHER, 12)
def diagnose_moving_ball_residual(residual, robot, link):
    """residual(q, p, p_dot) -> zeta: the rate of change of D, the squared
    distance from link `link` (1 ... n, a segment) to the point p, when p
    moves at p_dot and q stays still: zeta = 2 <p - c, p_dot>, c the link's
    point closest to p."""
    residual = _function(residual, "gf12_residual", "gf12_residual(q, p, p_dot) returning zeta")
    n = robot.get_dim_configuration_space()
    if isinstance(link, bool) or not isinstance(link, (int, np.integer)) or not 1 <= link <= n:
        raise BadInput(f"the link must be a whole number from 1 to {n}; yours is {link!r}.")
    link = int(link)

    def ends(q, which=link):
        a, _ = _frame(robot, q, which - 2)
        b, _ = _frame(robot, q, which - 1)
        return a, b

    def make(rng):
        q = rng.uniform(-np.pi, np.pi, n)
        a, b = ends(q)
        # The ball anywhere around the link, off the robot's plane z = 0 too.
        p = a + rng.uniform(-0.6, 1.6) * (b - a) + rng.normal(0, 0.6, 3)
        return q, p, rng.normal(0, 1.0, 3)

    cases = _samples(np.random.default_rng(23), make,
                     lambda case: _closest(*ends(case[0]), case[1])[2])

    def with_point(point, which=link, coordinates=3):
        """2 <p - c, p_dot> for the point c = point(a, b, p) of link `which`,
        over the first `coordinates` coordinates."""
        def variant(case):
            _, (q, p, p_dot) = case
            a, b = ends(q, which)
            return 2 * (p - point(a, b, p))[:coordinates] @ p_dot[:coordinates]
        return variant

    reference = with_point(lambda a, b, p: _closest(a, b, p)[0])

    def unsquared(case):
        """The rate of the distance |p - c| itself: zeta / (2 |p - c|)."""
        _, (q, p, _) = case
        return reference(case) / (2 * np.linalg.norm(p - _closest(*ends(q), p)[0]))

    on_line = with_point(lambda a, b, p: a + _closest(a, b, p)[2] * (b - a))
    link_end = with_point(lambda a, b, p: b)
    link_start = with_point(lambda a, b, p: a)
    planar = with_point(lambda a, b, p: _closest(a, b, p)[0], coordinates=2)

    def as_dq(point):
        return DQ(np.r_[0.0, point])

    answers = [_real(_call(residual, "gf12_residual", q.copy(), as_dq(p), as_dq(p_dot)),
                     "gf12_residual") for _, (q, p, p_dot) in cases]

    def other_link():
        """The other link whose residual the answers are, or None."""
        return next((other for other in range(1, n + 1) if other != link and _all(
            answers, with_point(lambda a, b, p: _closest(a, b, p)[0], which=other), cases)),
            None)

    if _all(answers, reference, cases):
        return verdict([], f"Your residual matches at {len(cases)} positions and velocities "
                       "of the ball, with the link's closest point inside it and at either "
                       "end.")
    if _all(answers, lambda c: -reference(c), cases):
        problem = ("Your residual has the wrong sign: a ball that moves away from the link "
                   "makes D grow, so zeta = 2 <p - c, p_dot> is positive then.")
    elif _all(answers, lambda c: 0.5 * reference(c), cases):
        problem = "Your residual is half of the right one: D is a squared norm (a factor 2)."
    elif _all(answers, lambda c: 2 * reference(c), cases):
        problem = "Your residual is twice the right one: the factor 2 appears once."
    elif _all(answers, on_line, cases):
        problem = ("Right where the closest point lies inside the link, wrong where it is "
                   "an end: you used the link's infinite line. Clamp s to [0, 1].")
    elif _all(answers, unsquared, cases):
        problem = (UNSQUARED.replace("t - c", "p - c") + " Here zeta = 2 <p - c, p_dot>.")
    elif _all(answers, link_end, cases) or _all(answers, link_start, cases):
        problem = ("You measured from an end of the link, always the same one. D is the "
                   "distance to the link's point closest to the ball, which moves along "
                   "the link (section 1).")
    elif _all(answers, planar, cases):
        problem = ("Right in x and y, but the check's balls are not always in the robot's "
                   "plane: with the ball above or below it, p - c and p_dot have a z "
                   "coordinate too. Use all three coordinates (vec4 gives them all).")
    elif (other := other_link()) is not None:
        problem = (f"Your residual is the one of link {other}, not of link {link} "
                   f"(gf12_link): link k runs from the joint frame fkm(q, k - 2) to "
                   "fkm(q, k - 1), and link 1 from the base (section 1's link_ends).")
    else:
        index = next(k for k, (answer, case) in enumerate(zip(answers, cases))
                     if not _matches(answer, reference(case)))
        kind = cases[index][0]
        where = {"inside": "inside the link", "start": "at its start",
                 "end": "at its end"}[kind]
        problem = (f"Your residual is wrong at check case {index + 1}, where the link's point "
                   f"closest to the ball is {where}. With q still, only p moves: "
                   "differentiate |p - c|^2 with c held where it is (section 1 shows why "
                   "that is enough).")
        problem += _kinds_hint(answers, cases, reference, {
            "inside": "inside the link", "start": "its start", "end": "its end"})
        problem += _boundary_hint(answers, cases, reference,
                                  lambda case: _closest(*ends(case[0]), case[1])[2])
    return verdict([problem], "")


# ---------------------------------------------------------------------------
# Exercise 13: one slack shared by all soft rows (section 3)

#: The test problems of exercise 13 in rotated coordinates y = R^T qdot: for
#: each, n, the hard rows and the soft rows as (row of y, bound), and whether
#: the soft rows conflict with a hard row or with the objective (then the
#: unconstrained minimizer y_free breaks a soft row, so that rho matters).
#: Their sizes differ, because the exercise asks for any sizes: the first
#: three are those of the chapter's example, the others have 1, 0 and 3 hard
#: rows. In each, no row follows from the others, so that a dropped or
#: changed row shows in _slack_structure even where it is not active.
SLACK_PROBLEMS = (
    (3, [([1, 0, 0], 0.0), ([0, 1, 0], 0.5)],
     [([-1, 0, 0], -1.0), ([0, 0, 1], -0.2), ([0, 1, -1], 2.0)], None),
    (3, [([1, 0, 0], 0.0), ([0, 1, 0], 0.5)],
     [([-1, 0, 0], -1.0), ([0, 0, 1], -0.2), ([0, 1, -1], 2.0)], None),
    (3, [([1, 0, 0], 5.0), ([0, 1, 0], 0.5)],
     [([-1, 0, 0], -1.0), ([0, 0, 1], -0.2), ([0, 1, -1], 2.0)], [-2.0, 0.0, 0.5]),
    (5, [([1, 0, 0, 0, 0], 0.0)],
     [([-1, 0, 0, 0, 0], -1.0), ([0, 1, 0, 0, 0], -0.2), ([0, 0, 1, -1, 0], 2.0),
      ([0, 1, 0, 0, 1], 1.0)], None),
    (7, [],
     [([-1, 0, 0, 0, 0, 0, 0], -1.0), ([0, 1, -1, 0, 0, 0, 0], -0.5)],
     [-2.0, 0.5, 0.0, 0.3, 0.0, -0.1, 0.0]),
    (2, [([1, 0], 0.0), ([0, 1], 0.5), ([-1, -1], 3.0)], [([-1, 0], -1.0)], None),
)


def _slack_problems():
    """The test problems of SLACK_PROBLEMS, as (H, f, W_hard, w_hard, W_soft,
    w_soft, rho): a random H, rotation and f (seeded: every run checks the
    same problems), and rho between 50 and 200."""
    rng = np.random.default_rng(31)
    problems = []
    for n, hard, soft, y_free in SLACK_PROBLEMS:
        M = rng.normal(size=(n, n))
        H = M @ M.T + np.eye(n)
        rotation, _ = np.linalg.qr(rng.normal(size=(n, n)))

        def rows(pairs):
            W = np.array([row for row, _ in pairs], dtype=float).reshape(len(pairs), n)
            return W @ rotation.T, np.array([bound for _, bound in pairs], dtype=float)

        W_hard, w_hard = rows(hard)
        W_soft, w_soft = rows(soft)
        f = rng.normal(size=n) if y_free is None else -H @ (rotation @ np.array(y_free))
        problems.append((H, f, W_hard, w_hard, W_soft, w_soft, float(rng.uniform(50, 200))))
    return problems


def _sizes(data):
    """The sizes of a test problem, in words."""
    _, f, _, w_hard, _, w_soft, _ = data
    def rows(count, kind):
        return f"{count} {kind} row" + ("" if count == 1 else "s")
    return f"n = {len(f)}, {rows(len(w_hard), 'hard')} and {rows(len(w_soft), 'soft')}"


def _solve(H, f, A, b):
    solver = DQ_QuadprogSolver()      # kept in a name while it is used
    return np.asarray(solver.solve_quadratic_program(H, f, A, b, None, None), dtype=float)


def _shared_slack_reference(H, f, W_hard, w_hard, W_soft, w_soft, rho, weight=1.0,
                            slack_on_hard=False):
    n, m_hard, m_soft = len(f), len(w_hard), len(w_soft)
    H_aug = np.block([[H, np.zeros((n, 1))], [np.zeros((1, n)), weight * rho * np.eye(1)]])
    f_aug = np.r_[f, 0.0]
    hard_column = -np.ones((m_hard, 1)) if slack_on_hard else np.zeros((m_hard, 1))
    A = np.block([[W_hard, hard_column], [W_soft, -np.ones((m_soft, 1))]])
    return _solve(H_aug, f_aug, A, np.r_[w_hard, w_soft])


#: More rows in A than this is not the shared-slack QP of a test problem
#: (5 rows), and each unexpected row costs the comparison a linear program.
MAX_SLACK_ROWS = 100

#: The feedback for a linear term on delta.
LINEAR_TERM = ("f_aug's last entry is not 0: the penalty on delta is quadratic only, so delta "
               "has no linear term.")


def _penalty_message(factor):
    """The feedback for a penalty `factor` times rho."""
    named = {0.5: "half", 2.0: "twice"}
    size = next((name for value, name in named.items() if abs(factor - value) < 1e-6),
                f"{factor:.3g} times")
    return (f"Your penalty is {size} what it should be: with 1/2 rho delta^2 in the objective, "
            "delta's diagonal entry of H_aug is rho (the 1/2 is the QP's own).")


def _slack_structure(H_aug, f_aug, A, b, data):
    """What differs between the learner's QP and the shared-slack QP beyond
    what the test problems' minimizers show (a row that is not active there,
    an objective term that happens not to move the minimizer), or None.

    Allowed: rows in any order, repeated or scaled by positive factors; the
    slack as delta or as -delta (its column +1 on the soft rows); rows that
    cut only delta < 0, such as delta >= 0 (the optimum never has delta < 0:
    raising delta to 0 keeps every soft row and lowers the penalty); the
    objective times a positive number."""
    H, f, W_hard, w_hard, W_soft, w_soft, rho = data
    n, m_hard = len(f), len(w_hard)
    H_ref = np.block([[H, np.zeros((n, 1))], [np.zeros((1, n)), rho * np.eye(1)]])
    scale = H_aug[0, 0] / H_ref[0, 0]

    def same(a, b):
        return np.allclose(a, b, rtol=1e-6, atol=1e-9)

    if scale > 0 and same(H_aug[:n, :], scale * H_ref[:n, :]) and same(f_aug[:n], scale * f):
        if not same(H_aug[n, n], scale * rho):
            return _penalty_message(H_aug[n, n] / (scale * rho))
        if not same(f_aug[n], 0.0):
            return LINEAR_TERM
    if not (scale > 0 and same(H_aug, scale * H_ref) and same(f_aug, scale * np.r_[f, 0.0])):
        return ("Your QP has the right minimizer on the test problems, but its objective is "
                "not 1/2 qdot^T H qdot + f^T qdot + 1/2 rho delta^2 (times a positive "
                "number): H_aug is H with rho added on the diagonal for delta, f_aug is f "
                "with a 0 for delta.")
    A_ref = np.block([[W_hard, np.zeros((m_hard, 1))], [W_soft, -np.ones((len(w_soft), 1))]])
    b_ref = np.r_[w_hard, w_soft]
    findings = []
    for sign in (1.0, -1.0):          # the slack as delta, or as -delta
        mirrored = A_ref.copy()
        mirrored[:, n] *= sign
        nonnegative = np.r_[np.zeros(n), -sign]      # delta >= 0, which may be there or not
        comparison = rows.compare(A, b, np.vstack([mirrored, nonnegative]), np.r_[b_ref, 0.0])
        if not comparison.restricting and set(comparison.loosening) <= {len(b_ref)}:
            return None
        findings.append(comparison)
    comparison = min(findings, key=lambda c: len(c.restricting) + len(c.loosening))
    missing = [j for j in comparison.loosening if j < len(b_ref)]
    if missing:
        j = missing[0]
        which = (f"row {j + 1} of W_hard" if j < m_hard else f"row {j - m_hard + 1} of W_soft")
        return (f"Your QP has the right minimizer on the test problems, but {which} is "
                "missing from A or changed. It is not active in those problems, so the "
                "minimizer does not show it; in other QPs it can be. Every hard row stays as "
                "it is, with 0 for delta; every soft row gets -1 for delta.")
    return ("Your QP has the right minimizer on the test problems, but a row of A that is "
            "neither a hard nor a soft row cuts off part of the QP's feasible set (one that is "
            "not active there). A holds the hard rows and the soft rows, nothing else.")


@exercise(GOING_FURTHER, 13)
def diagnose_slack_qp(build):
    """build(H, f, W_hard, w_hard, W_soft, w_soft, rho) -> (H_aug, f_aug, A, b):
    the QP in x = [qdot; delta], one slack delta shared by every soft row,
    minimize 1/2 qdot^T H qdot + f^T qdot + 1/2 rho delta^2 subject to
    W_hard qdot <= w_hard and W_soft qdot - delta <= w_soft. Any equivalent
    QP passes (rows in any order or scaled by a positive number, an extra
    delta >= 0 row, the objective scaled by a positive number). The
    minimizers are compared on the test problems of SLACK_PROBLEMS, of several
    sizes, then the QPs themselves (_slack_structure), so that a row that is
    not active there still counts."""
    build = _function(build, "gf13_slack_qp",
                      "gf13_slack_qp(H, f, W_hard, w_hard, W_soft, w_soft, rho)")
    test_problems = _slack_problems()
    problems = []
    for index, data in enumerate(test_problems):
        H, f, W_hard, w_hard, W_soft, w_soft, rho = data
        n = len(f)
        # From the first problem of other sizes on, a message says which sizes,
        # for an answer written for the first problem's sizes only.
        other_sizes = "" if _sizes(data) == _sizes(test_problems[0]) else (
            f" (test problem {index + 1} has {_sizes(data)}: your function must work for any "
            "sizes, so take them from its inputs, len(f), len(w_hard) and len(w_soft), and "
            "build the blocks with them)")
        try:
            result = _call(build, "gf13_slack_qp",
                           *(np.array(d, copy=True) if isinstance(d, np.ndarray) else d
                             for d in data))
        except BadInput as error:
            raise BadInput(str(error) + other_sizes) from None
        if not (isinstance(result, tuple) and len(result) == 4):
            raise BadInput("gf13_slack_qp must return four things: return H_aug, f_aug, A, b.")
        names = ("H_aug", "f_aug", "A", "b")
        missing = [name for name, part in zip(names, result) if part is None or part is Ellipsis]
        if missing:
            raise BadInput(f"gf13_slack_qp returned nothing for {', '.join(missing)}: return "
                           "the four arrays H_aug, f_aug, A, b.")
        H_aug, f_aug, A, b = (array(part, name) for part, name in zip(result, names))
        size = H_aug.shape[0] if H_aug.ndim == 2 else -1
        if H_aug.ndim == 2 and size == n + len(w_soft) != n + 1:
            raise BadInput(f"Your QP has n + {len(w_soft)} variables: one slack per soft row, "
                           "like the chapter's. This exercise shares one slack delta among "
                           f"all the soft rows: n + 1 = {n + 1} variables.")
        if H_aug.shape != (n + 1, n + 1):
            raise BadInput(f"H_aug must be (n + 1) x (n + 1) = {n + 1} x {n + 1}, the "
                           f"variables qdot and delta; yours has shape {H_aug.shape}."
                           + other_sizes)
        if f_aug.shape != (n + 1,):
            raise BadInput(f"f_aug must have n + 1 = {n + 1} entries; yours has shape "
                           f"{f_aug.shape}." + other_sizes)
        if A.ndim != 2 or A.shape[1] != n + 1 or b.shape != (A.shape[0],):
            raise BadInput(f"A must have n + 1 = {n + 1} columns and b one entry per row of "
                           f"A; yours have shapes {A.shape} and {b.shape}." + other_sizes)
        if A.shape[0] > MAX_SLACK_ROWS:
            raise BadInput(f"A has {A.shape[0]} rows; this QP has one per hard and soft row "
                           f"({len(w_hard) + len(w_soft)} here), and perhaps a row delta >= 0.")
        if abs(H_aug[n, n]) < 1e-12:
            problems.append("delta has no penalty: H_aug's last diagonal entry is 0, so the "
                            "solver could relax the soft rows for free (and quadprog refuses "
                            "a Hessian that is not positive definite). Put rho there.")
            break
        try:
            x = _solve(H_aug, f_aug, A, b)
        except ValueError as error:
            if "inconsistent" in str(error):
                problems.append("Your QP has no solution: the slack does not relax the soft "
                                "rows. In the rows of W_soft, delta's column is -1 (W_soft qdot "
                                "- delta <= w_soft); the hard rows get 0." + other_sizes)
            else:
                problems.append(f"quadprog cannot solve your QP ({error}): is H_aug "
                                "symmetric and positive definite?")
            break
        reference = _shared_slack_reference(*data)

        def same_minimizer(qdot, delta):
            return (np.allclose(qdot, reference[:n], atol=1e-6)
                    and abs(abs(delta) - reference[n]) < 1e-6)

        if same_minimizer(x[:n], x[n]):
            problem = _slack_structure(H_aug, f_aug, A, b, data)
            if problem is None:
                continue
            problems.append(problem)
            break
        if same_minimizer(x[1:], x[0]):
            problems.append("Your QP is right with its variables in the order [delta; qdot]: "
                            "the exercise's x is [qdot; delta], qdot's n entries first and "
                            "delta last, which is how the controller reads x (x[:n] is the "
                            "command).")
            break
        if np.any(W_hard @ x[:n] > w_hard + 1e-6):
            if np.allclose(x, _shared_slack_reference(*data, slack_on_hard=True), atol=1e-6):
                problems.append("Your slack relaxes the hard rows too: their column for delta "
                                "must be 0, so that no slack ever breaks them.")
            else:
                problems.append("Your solution breaks a hard row: W_hard qdot <= w_hard must "
                                "hold as it is, without delta." + other_sizes)
            break
        scale = H_aug[0, 0] / H[0, 0]
        weight = next((w for w in (0.5, 2.0) if np.allclose(
            x, _shared_slack_reference(*data, weight=w), atol=1e-6)), None)
        if weight is not None:
            problems.append(_penalty_message(weight))
        elif np.abs(f).max() > 1e-9 and np.all(np.abs(f_aug[:n]) < 1e-12):
            problems.append("f_aug has no f: its first n entries are 0, so your QP forgets the "
                            "linear term f^T qdot of the objective, the task's pull. f_aug is f "
                            "with a 0 for delta.")
        elif abs(f_aug[n]) > 1e-12:
            problems.append(LINEAR_TERM)
        elif np.any(np.abs(H_aug[:n, n]) > 1e-12) or np.any(np.abs(H_aug[n, :n]) > 1e-12):
            problems.append("H_aug couples qdot and delta: its last row and column have "
                            "entries off the diagonal. The objective 1/2 qdot^T H qdot + "
                            "f^T qdot + 1/2 rho delta^2 has no cross term, so those blocks "
                            "are 0.")
        elif not np.allclose(H_aug[:n, :n] / H_aug[n, n] * rho, H, atol=1e-9):
            problems.append("The top-left block of H_aug must be the controller's H (the "
                            "objective in qdot does not change).")
        elif not np.allclose(f_aug[:n], scale * f, rtol=1e-6, atol=1e-9):
            problems.append("The first n entries of f_aug must be the controller's f (the "
                            "objective in qdot does not change), and the last one 0.")
        else:
            problems.append(f"Your QP's solution differs from the reference in test problem "
                            f"{index + 1} (qdot or delta): check the rows of A and b, hard rows "
                            "first then soft rows, with delta's column 0 and -1." + other_sizes)
        break
    return verdict(problems, f"Your QP has the minimizer of the shared-slack QP on "
                   f"{len(test_problems)} test problems of different sizes whose soft rows "
                   "cannot all hold, and it is that QP.")


# ---------------------------------------------------------------------------
# Exercise 14: which rows may give way (section 3), judged on the runs

#: The scene of exercise 14, as its answer cell states it: the planar arm from
#: q(0) = pi/16 (1, ..., 1), the lesson's joint limits +-pi/8 (eta_JL = 1), a
#: wall x = 5.5 - 0.5 t (normal -i, towards the robot) that stops at x = 2.6
#: (t = 5.8 s), a margin of 0.5 m from it, the target 7 i beyond it, the
#: translation controller (gain 10, damping 1), eta_d = 1, tau = 0.01 s, 8 s.
#: The learner's choice runs twice, with a slack of weight rho on every soft
#: row: cheap (10), where the task pushes the soft rows all the way, and dear
#: (1000), where a soft margin gives way only a little (section 3, what rho
#: changes). With the dear slack the margin must be kept where it can be: at
#: the end, 2.2 s after the wall stopped where the curled arm can keep 0.5 m
#: from it, the nearest frame at least `kept` of the margin from the wall.
SOFTEN_SCENE = dict(wall_start=5.5, wall_speed=0.5, wall_stop=2.6, margin=0.5,
                    q0=np.pi / 16, limit=np.pi / 8, target=(7.0, 0.0, 0.0),
                    rhos=(10.0, 1000.0), tau=0.01, duration=8.0, kept=0.5)
#: Rows that one step's QP may have: 7 frames x a few kinds, 14 joint limits,
#: with room; more is not a choice among this scene's rows.
MAX_SOFTEN_ROWS = 200
#: A joint beyond its limit, or a frame behind the wall, by more than this is
#: a broken row: far above the solver's round-off (1e-14) and a learner's
#: numerics (rows from finite differences or float32, 1e-8), far below any
#: mistake (centimetres).
SOFTEN_TOLERANCE = 1e-6


def _soften_rows(result, n):
    """W_soft, w_soft, W_hard, w_hard from the learner's gf14_rows, checked."""
    if not (isinstance(result, tuple) and len(result) == 4):
        raise BadInput("gf14_rows must return four things: return W_soft, w_soft, W_hard, "
                       "w_hard (an empty soft or hard part is np.zeros((0, n)), np.zeros(0)).")
    names = ("W_soft", "w_soft", "W_hard", "w_hard")
    # Read up to a generous size here: the row count gets its own message below.
    W_soft, w_soft, W_hard, w_hard = (array(part, name, max_entries=100_000)
                                      for part, name in zip(result, names))
    for W, w, which in ((W_soft, w_soft, "soft"), (W_hard, w_hard, "hard")):
        if W.size == 0 and w.size == 0:
            continue
        if W.ndim != 2 or W.shape[1] != n or w.shape != (W.shape[0],):
            raise BadInput(f"The {which} rows must be W_{which} with {n} columns and w_{which} "
                           f"with one entry per row; yours have shapes {W.shape} and {w.shape}.")
        if W.shape[0] > MAX_SOFTEN_ROWS:
            raise BadInput(f"gf14_rows returned {W.shape[0]} {which} rows; this scene has 14 "
                           "joint-limit rows and 7 per kind of wall row.")
    return (W_soft.reshape(-1, n), w_soft.reshape(-1), W_hard.reshape(-1, n), w_hard.reshape(-1))


def _soften_command(controller, robot, solver, q, target, W_soft, w_soft, W_hard, w_hard, rho):
    """The controller's objective with a slack on every soft row (the chapter's
    quadratic penalty 1/2 rho |delta|^2)."""
    n = len(q)
    x = robot.fkm(q)
    J = DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q), x)
    x_tilde = vec4(translation(x) - target)
    H = controller.compute_objective_function_symmetric_matrix(J, x_tilde)
    f = controller.compute_objective_function_linear_component(J, x_tilde)
    m = len(w_soft)
    H_aug = np.block([[H, np.zeros((n, m))], [np.zeros((m, n)), rho * np.eye(m)]])
    A = np.block([[W_hard, np.zeros((len(w_hard), m))], [W_soft, -np.eye(m)]])
    b = np.concatenate([w_hard, w_soft])
    if len(b) == 0:                    # no rows at all: quadprog wants one, a row that is always met
        A, b = np.zeros((1, n)), np.ones(1)
    solution = solver.solve_quadratic_program(H_aug, np.r_[f, np.zeros(m)], A, b, None, None)
    return np.asarray(solution, dtype=float)[:n]


def _soften_wall_x(t):
    scene = SOFTEN_SCENE
    return max(scene["wall_stop"], scene["wall_start"] - scene["wall_speed"] * t)


def _soften_scene_rows(robot, q, t):
    """The scene's own rows at (q, t), by kind: the joint limits, the margin
    rows (d_safe = the margin) and the contact rows (d_safe = 0), each (W, w),
    computed here from the robot model: what gf14_joint_limits and
    gf14_wall_rows give."""
    scene = SOFTEN_SCENE
    n = len(q)
    moving = scene["wall_start"] - scene["wall_speed"] * t > scene["wall_stop"]
    zeta = -scene["wall_speed"] if moving else 0.0
    J_x, x = [], []
    for i in range(n):
        position, J_t = _frame(robot, q, i)
        J_x.append(J_t[0])
        x.append(position[0])
    J_x, x = np.array(J_x), np.array(x)

    def wall(margin):        # -J_d qdot <= eta_d (d - margin) + zeta, J_d = -J_x
        return J_x, _soften_wall_x(t) - x - margin + zeta

    identity = np.eye(n)
    return {"joint limits": (np.vstack([-identity, identity]),
                             np.r_[scene["limit"] + q, scene["limit"] - q]),
            "margin": wall(scene["margin"]), "contact": wall(0.0)}


def _soften_choice(robot, q, t, W_soft, w_soft, W_hard, w_hard):
    """Where each kind of the scene's rows is in the learner's choice at (q, t):
    "hard", "soft", "absent" or "partly" (some rows of the kind missing, or
    split), found row by row up to order and positive factors."""
    choice = {}
    soft, hard = rows.normalized(W_soft, w_soft), rows.normalized(W_hard, w_hard)
    for kind, (W, w) in _soften_scene_rows(robot, q, t).items():
        reference = rows.normalized(W, w)
        in_soft = [i is not None for i in rows.match(*soft, *reference)]
        in_hard = [i is not None for i in rows.match(*hard, *reference)]
        if all(in_hard) and not any(in_soft):
            choice[kind] = "hard"
        elif all(in_soft) and not any(in_hard):
            choice[kind] = "soft"
        elif not any(in_soft) and not any(in_hard):
            choice[kind] = "absent"
        else:
            choice[kind] = "partly"
    return choice


def _soften_run(rows_of, robot, rho):
    """The scene, run with the learner's rows and a slack of weight rho on
    each soft row. Returns q at every sample up to the end or the stop, the
    step of the stop (None if it never stopped) and the rows at every step."""
    scene = SOFTEN_SCENE
    n = robot.get_dim_configuration_space()
    solver = DQ_QuadprogSolver()          # kept in a name while the controller lives
    controller = DQ_ClassicQPController(robot, solver)
    controller.set_control_objective(ControlObjective.Translation)
    controller.set_gain(10.0)
    controller.set_damping(1.0)
    tau = scene["tau"]
    target = DQ(np.r_[0.0, scene["target"]])
    q = np.full(n, scene["q0"])
    samples, chosen = [q], []
    for k in range(int(round(scene["duration"] / tau))):
        chosen.append(_soften_rows(rows_of(q.copy(), k * tau), n))
        try:
            u = _soften_command(controller, robot, solver, q, target, *chosen[-1], rho)
        except ValueError as error:
            if "inconsistent" not in str(error):
                raise BadInput(f"quadprog cannot solve the QP of your rows at t = {k * tau:.2f} s "
                               f"({error}): are they finite numbers?") from None
            return np.array(samples), k, chosen
        q = q + tau * u
        samples.append(q)
    return np.array(samples), None, chosen


#: What a wrong choice is told, by the kind of rows it got wrong. {what}: what
#: happened in the run; each names the mistake and what to do instead.
SOFTEN_MESSAGES = {
    "no rows": "{what}: your rows are empty, so nothing keeps the joints within their limits "
               "or the frames off the wall. Return the rows of the scene, each kind soft or "
               "hard.",
    "every row soft": "{what}: every row of yours is soft (W_hard is empty). A slack is a price, "
                      "and when the slack is cheap the task pays it: the joint limits and the "
                      "contact rows, which must never give way, are hard rows.",
    "limits soft": "{what}: a slack let the joint limits give way. A real joint stops at its "
                   "mechanical limit, so the motion the QP planned is not the one the robot "
                   "makes: the joint limits stay hard.",
    "limits absent": "{what}: your rows have no joint limits (gf14_joint_limits(q)), so nothing "
                     "kept the joints within +-pi/8. They are hard rows: the hardware cannot "
                     "follow a command beyond them.",
    "limits": "{what}: the joint limits must be among your hard rows, as gf14_joint_limits(q) "
              "gives them.",
    "contact soft": "{what}: your contact rows (margin 0) are soft, and the task pulled the "
                    "frames through them. The row that keeps the frames off the wall must "
                    "never soften: make the contact rows hard.",
    "contact absent": "{what}: nothing hard kept the frames off the wall. A soft row may be "
                      "broken whenever the task pulls hard enough, so the collision itself "
                      "needs a row that never softens: the contact rows, "
                      "gf14_wall_rows(q, t, 0), hard, beneath the soft margin.",
    "contact": "{what}: nothing hard kept the frames off the wall: the contact rows, "
               "gf14_wall_rows(q, t, 0), belong with your hard rows.",
    "margin hard": "{what}: your margin rows are hard. The margin is a preference: while the "
                   "wall comes in faster than the arm can curl away from it, the margin has to "
                   "give way, and only a soft row can.",
    "stop": "{what}. Yet a motion that breaks neither the joint limits nor the wall exists for "
            "the whole run: one of your hard rows is a preference that may give way.",
    "margin absent": "{what}: your rows keep no margin at all. The margin is a preference, so it "
                     "is soft, but it must be there: the margin rows, "
                     "gf14_wall_rows(q, t, gf14_margin), soft, above the hard contact rows.",
    "margin": "{what}: your soft rows do not keep the margin where it can be kept. The margin "
              "rows are gf14_wall_rows(q, t, gf14_margin), soft.",
}


def _soften_mistake(failure, choice, W_soft, W_hard):
    """The key of SOFTEN_MESSAGES for a run's failure ("limits", "contact",
    "stop" or "margin") and the learner's choice of rows where it happened."""
    if len(W_soft) == 0 and len(W_hard) == 0:
        return "no rows"
    if len(W_hard) == 0 and failure in ("limits", "contact"):
        return "every row soft"
    kind = {"limits": "joint limits", "contact": "contact", "margin": "margin"}.get(failure)
    if failure == "stop":
        return "margin hard" if choice["margin"] == "hard" else "stop"
    specific = f"{failure} {choice[kind]}"
    return specific if specific in SOFTEN_MESSAGES else failure


@exercise(GOING_FURTHER, 14)
def diagnose_softened_constraint(rows_of):
    """rows_of(q, t) -> (W_soft, w_soft, W_hard, w_hard): the learner's choice
    of which rows of exercise 14's scene get a slack. The check runs the scene
    itself (SOFTEN_SCENE: its own robot, controller and slack QP; only the rows
    come from the learner), once with a cheap slack and once with a dear one,
    and judges each motion with its own geometry: no joint beyond its limits,
    no joint frame behind the wall, no stop (hard rows that conflict) in the
    8 s, where a safe motion exists; and, with the dear slack, the margin kept
    where it can be, at the end. Which message a failure gets depends on where
    the learner put each kind of the scene's rows (_soften_choice)."""
    rows_of = _function(rows_of, "gf14_rows",
                        "gf14_rows(q, t) returning W_soft, w_soft, W_hard, w_hard")
    scene = SOFTEN_SCENE
    tau, limit, margin = scene["tau"], scene["limit"], scene["margin"]
    robot = SevenDofPlanarRobotDH.kinematics()
    n = robot.get_dim_configuration_space()

    def learners(q, t):
        return _call(rows_of, "gf14_rows", q, t)

    stands_still = (scene["wall_start"] - scene["wall_stop"]) / scene["wall_speed"]
    nearest = {}
    for rho in scene["rhos"]:
        samples, stop, chosen = _soften_run(learners, robot, rho)
        beyond = np.maximum(samples - limit, -limit - samples).max(axis=1)
        frames_x = np.array([[_frame(robot, q, i)[0][0] for i in range(n)] for q in samples])
        gap = (np.array([_soften_wall_x(k * tau) for k in range(len(samples))])
               - frames_x.max(axis=1))
        what = f"With rho = {rho:g}"
        failure = None
        # k: the step whose rows are read for the message (for a broken row,
        # the step that led to the first sample where it is broken).
        if beyond.max() > SOFTEN_TOLERANCE:
            k = max(int(np.argmax(beyond > SOFTEN_TOLERANCE)) - 1, 0)
            failure = "limits"
            what += (f", from t = {(k + 1) * tau:.2f} s a joint is beyond its limit "
                     f"({beyond.max():.4f} rad at the most)")
        elif gap.min() < -SOFTEN_TOLERANCE:
            k = max(int(np.argmax(gap < -SOFTEN_TOLERANCE)) - 1, 0)
            failure = "contact"
            what += (f", from t = {(k + 1) * tau:.2f} s a joint frame is behind the wall "
                     f"({-gap.min():.4f} m at the deepest)")
        elif stop is not None:
            k = stop
            failure = "stop"
            what += (f", at t = {stop * tau:.2f} s your hard rows conflict (quadprog: "
                     "constraints are inconsistent) and the robot has to stop, with the wall "
                     f"still {gap[-1]:.4f} m from the nearest joint frame")
        elif rho == max(scene["rhos"]) and gap[-1] < scene["kept"] * margin:
            k = len(chosen) - 1
            failure = "margin"
            what += (f", the slack is dear: from t = {stands_still:.2f} s the wall stands still, "
                     f"where the arm can keep {margin:g} m from it, yet at the end your nearest "
                     f"joint frame is {gap[-1]:.4f} m from the wall, less than half the margin")
        if failure is not None:
            W_soft, w_soft, W_hard, w_hard = chosen[k]
            choice = _soften_choice(robot, samples[k], k * tau, W_soft, w_soft, W_hard, w_hard)
            mistake = _soften_mistake(failure, choice, W_soft, W_hard)
            return verdict([SOFTEN_MESSAGES[mistake].format(what=what)], "")
        nearest[rho] = (gap.min(), gap[-1])
    cheap, dear = min(scene["rhos"]), max(scene["rhos"])
    return verdict([], f"The check ran your rows for {scene['duration']:g} s with rho = "
                   f"{cheap:g} and rho = {dear:g}: both ran to the end, no joint beyond its "
                   f"limits, no joint frame behind the wall (with rho = {cheap:g} the nearest "
                   f"came {nearest[cheap][0]:.4f} m from it), and with rho = {dear:g} the frames "
                   f"ended {nearest[dear][1]:.4f} m from the wall once it stood still. Your soft "
                   "rows gave way where needed, your hard rows held.")


# ---------------------------------------------------------------------------
# Exercise 15: how far a sampled loop leaves a keep-in sphere (section 4)

def _either(value, forms, relative=0.01):
    """value is within `relative` of one of the forms."""
    return any(abs(value - form) <= relative * abs(form) for form in forms)


@exercise(GOING_FURTHER, 15)
def diagnose_sampled_excursion(excursion, largest_tau, radius, speed, tau, eta_d, tolerance):
    """excursion: the steady distance beyond a keep-in sphere of radius R of a
    tip sliding along its border at speed V, sampled at tau with the VFI gain
    eta_d: tau V^2 / (2 R eta_d) (or sqrt(R^2 + tau V^2 / eta_d) - R, its
    exact balance); largest_tau: the longest sampling time whose excursion
    stays within `tolerance`: 2 R eta_d tolerance / V^2 (or
    ((R + tolerance)^2 - R^2) eta_d / V^2)."""
    answered(excursion, largest_tau)
    excursion = number(excursion, "gf15_excursion")
    largest_tau = number(largest_tau, "gf15_largest_tau")
    R, V = number(radius, "radius"), number(speed, "speed")
    tau, eta_d, tolerance = number(tau, "tau"), number(eta_d, "eta_d"), number(tolerance, "tolerance")

    excursion_forms = (tau * V**2 / (2 * R * eta_d), np.sqrt(R**2 + tau * V**2 / eta_d) - R)
    tau_forms = (2 * R * eta_d * tolerance / V**2, ((R + tolerance)**2 - R**2) * eta_d / V**2)
    problems = []
    if not _either(excursion, excursion_forms):
        if _either(excursion, tuple(1000 * form for form in excursion_forms)):
            problems.append("gf15_excursion looks like millimetres: give it in metres, the "
                            "unit of the data (1 mm = 0.001 m).")
        elif excursion <= 0:
            problems.append("gf15_excursion must be positive: it is how far the tip ends up "
                            "outside the sphere.")
        elif _either(excursion, (tau**2 * V**2 / (2 * R),)):
            problems.append("gf15_excursion is what one step leaves: the row then pulls back "
                            "only tau eta_d times the excursion per step, so the excursion "
                            "grows until what it pulls back equals what one step leaves.")
        elif _either(excursion, (tau * V**2 / eta_d,)):
            problems.append("gf15_excursion is the excursion of the squared distance D, in "
                            "m^2: convert it to a distance, d - R = (D - R^2) / (d + R), "
                            "about (D - R^2) / (2R).")
        elif _either(excursion, (tau * V**2 / (R * eta_d),)):
            problems.append("gf15_excursion is twice the settled excursion: the distance "
                            "beyond the border is d - R = (D - R^2) / (d + R), and d + R is "
                            "about 2R, not R.")
        elif eta_d != 1 and _either(excursion, (tau * V**2 / (2 * R),)):
            problems.append("gf15_excursion leaves out the VFI gain: a larger eta_d pulls the "
                            "tip back faster, and the excursion shrinks with it.")
        elif _either(excursion, (tau * V / (2 * R * eta_d),)):
            problems.append("gf15_excursion uses V where V^2 is meant: one step of length "
                            "tau V along the tangent ends (tau V)^2 / (2R) outside.")
        else:
            problems.append("gf15_excursion is not the balance of section 4: one tangential "
                            "step adds (tau V)^2 to D, the row removes tau eta_d (D - R^2).")
    if not _either(largest_tau, tau_forms):
        if _either(largest_tau, tuple(1000 * form for form in tau_forms)):
            problems.append("gf15_largest_tau looks like milliseconds: give it in seconds, "
                            "the unit of the data (1 ms = 0.001 s).")
        elif largest_tau <= 0:
            problems.append("gf15_largest_tau must be a positive time.")
        elif _either(largest_tau, (np.sqrt(2 * R * tolerance) / V,)):
            problems.append("gf15_largest_tau keeps one step's miss within the tolerance, but "
                            "the excursion the loop settles at is larger than one step's miss: "
                            "solve the excursion formula for tau.")
        elif _either(largest_tau, (2 * R * tolerance / V**2,)) and eta_d != 1:
            problems.append("gf15_largest_tau leaves out eta_d: solve your excursion formula, "
                            "with eta_d in it, for tau.")
        else:
            problems.append("gf15_largest_tau: the excursion grows in proportion to tau; "
                            "solve excursion(tau) = tolerance for tau.")
    return verdict(problems, "Both numbers follow from the balance of section 4 (the "
                   "approximate and the exact forms both pass).")


