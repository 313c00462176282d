"""Property-based tests of every exercise check (issue 15, item 6).

For each check, hypothesis generates equivalent forms of the reference
answer (lists or arrays, ints or floats, a column where a vector is
accepted, rows in any order and with positive factors where neither changes
the feasible set, repeated rows): every one must pass. It then generates
mutations of the reference answer (sign flips, a transpose, lambda where
lambda^2 is meant, a dropped row, a factor of 2, a frozen robot, ...): every
one must fail, and no message may contain the reference answer. Last, junk
of every type in place of each answer must get a message, never an
exception.

The profile below fixes the number of examples (100 per test, 8 for
exercise 9, whose every right answer is called at all 401 configurations of
the two-wall run) and derandomizes them, so a run is reproducible and
bounded. `pytest
--hypothesis-show-statistics` prints how many forms and mutations each test
generated; a strategy with fewer distinct values stops when it has tried
them all.
"""
import numpy as np
import pytest
from dqrobotics import DQ, E_, Ad, i_, j_, k_, normalize, rotation, vec4
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from exercise_data import (BOUND_REF, D_SAFE_7, SHAFT_BOUND_REF, SHAFT_ROW_REF, EQUAL, ETA_7, ETA_8, ETA_8_DISCRETE, ETA_JL, ETA_MAX_REF,
                           F_REF, FRAME, GAP, GAP_REF, H_REF, I7, J, JL, LAM, LEFT, LEFT_WALL, N,
                           PI_TOP, ROW_REF, T_APPROACH, TAU, VFI, W_JL, W_JL_MIN, W_JL_MIN_REF,
                           W_JL_REF, W_VFI, W_VFI_REF, WALL_A, WALL_B, WALLS, X_TILDE, ZERO,
                           approach, frame_row, gain, jl, padded, predictions, qp,
                           third_wall, two_wall_run, vfi, wall_rows, keep_out, shaft_line_row)
from verdicts import PROFILE, fails_without_the_answer, passes, perturbation

from robots import exercises as ex

# Exercise 9 calls the learner's function at all 401 configurations of the run
# for a right answer: fewer examples, each covering the whole run.
SLOW = settings(PROFILE, max_examples=8)


# --- forms shared by the checks -----------------------------------------------

def container(array):
    """Strategy: the same numbers as a numpy array, a nested list or tuple."""
    array = np.asarray(array, dtype=float)
    return st.sampled_from([array, array.tolist(), tuple(map(tuple, array)) if array.ndim == 2
                            else tuple(array.tolist())])


def vector_form(vector):
    """Strategy: a vector as given, as a list, or as a column (n, 1)."""
    vector = np.asarray(vector, dtype=float)
    return st.sampled_from([vector, vector.tolist(), vector[:, None], vector[:, None].tolist()])


@st.composite
def same_constraint(draw, W, w, repeat=True):
    """W, w with their rows in any order, each row times a positive factor,
    maybe some rows repeated, as arrays or lists and w maybe as a column."""
    order = draw(st.permutations(range(len(w))))
    factors = np.array(draw(st.lists(st.floats(0.1, 10), min_size=len(w), max_size=len(w))))
    W2, w2 = W[list(order)] * factors[:, None], w[list(order)] * factors
    if repeat and draw(st.booleans()):
        extra = draw(st.lists(st.integers(0, len(w) - 1), min_size=1, max_size=3))
        W2, w2 = np.vstack([W2, W2[extra]]), np.concatenate([w2, w2[extra]])
    return draw(container(W2)), draw(vector_form(w2))


def row_mutations(W_ref, w_ref):
    """Mutations of one row of (W_ref, w_ref), the row e["row"]: its W row's
    sign, its bound's sign, a factor of 2 or a change e["delta"] on its bound."""
    def one_row(change):
        def mutate(e):
            W, w = W_ref.copy(), w_ref.copy()
            change(W, w, e["row"], e)
            return W, w
        return mutate
    return {
        "a W row's sign": one_row(lambda W, w, r, e: W.__setitem__(r, -W[r])),
        "a bound's sign": one_row(lambda W, w, r, e: w.__setitem__(r, -w[r])),
        "a factor of 2 on a bound": one_row(lambda W, w, r, e: w.__setitem__(r, 2 * w[r])),
        "a bound changed": one_row(lambda W, w, r, e: w.__setitem__(r, w[r] + e["delta"])),
    }


# --- Exercise 1 -----------------------------------------------------------------

@PROFILE
@given(H=container(H_REF), f=vector_form(F_REF),
       noise=st.floats(-1e-12, 1e-12), single=st.booleans())
def test_qp_objective_accepts_every_form(H, f, noise, single):
    H = np.asarray(H) + noise
    if single:                  # float32: the precision of a float in single precision
        H, f = np.float32(H), np.float32(np.asarray(f))
    passes(qp(H, f))


QP_MUTATIONS = {
    "lambda for lambda^2": lambda e: (J.T @ J + LAM * np.eye(N), F_REF),
    "no damping": lambda e: (J.T @ J, F_REF),
    "F instead of F/2": lambda e: (2 * H_REF, 2 * F_REF),
    "factor 2 on H": lambda e: (2 * H_REF, F_REF),
    "factor 2 on f": lambda e: (H_REF, 2 * F_REF),
    "f sign flipped": lambda e: (H_REF, -F_REF),
    "J J^T (a transpose)": lambda e: (J @ J.T + LAM**2 * np.eye(4), F_REF),
    "J x_tilde (a transpose)": lambda e: (H_REF, J @ J.T @ X_TILDE),
    "no gain": lambda e: (H_REF, J.T @ X_TILDE),
    "the lesson's gain": lambda e: (H_REF, 10 * J.T @ X_TILDE),
    "the lesson's damping": lambda e: (J.T @ J + np.eye(N), F_REF),
    "one entry of H": lambda e: (H_REF + e["delta"] * np.outer(*e["unit_pair"]), F_REF),
    "one entry of f": lambda e: (H_REF, F_REF + e["delta"] * e["unit"]),
    "f scaled": lambda e: (H_REF, e["factor"] * F_REF),
}


@PROFILE
@given(name=st.sampled_from(sorted(QP_MUTATIONS)), delta=perturbation(),
       i=st.integers(0, N - 1), k=st.integers(0, N - 1),
       factor=st.floats(0.1, 10).filter(lambda c: abs(c - 1) > 1e-3))
def test_qp_objective_rejects_every_mutation(name, delta, i, k, factor):
    extra = {"delta": delta, "unit": np.eye(N)[i], "unit_pair": (np.eye(N)[i], np.eye(N)[k]),
             "factor": factor}
    H, f = QP_MUTATIONS[name](extra)
    fails_without_the_answer(qp(H, f), H_REF, F_REF)


# --- Exercise 2 -----------------------------------------------------------------

@PROFILE
@given(data=st.data(), tighter=st.booleans())
def test_joint_limits_accept_every_form(data, tighter):
    W, w = (W_JL_MIN, W_JL_MIN_REF) if tighter else (W_JL, W_JL_REF)
    passes(jl(*data.draw(same_constraint(W, w))))


# Any row dropped fails: a tighter one lets a joint move faster, and a loose
# one is loose at ex2_q only ("a row that happens to be loose at ex2_q still
# counts", issue 36); so does a row flipped, a loose one included.
JL_MUTATIONS = {
    **row_mutations(W_JL, W_JL_REF),
    "a dropped row": lambda e: (np.delete(W_JL, e["row"], 0), np.delete(W_JL_REF, e["row"])),
    "a transpose": lambda e: (W_JL.T, W_JL_REF),
    "position rows without eta_jl": lambda e: (W_JL, np.concatenate(
        [W_JL_REF[:2 * N] / ETA_JL_2, W_JL_REF[2 * N:]])),
    "velocity rows with eta_jl": lambda e: (W_JL, np.concatenate(
        [W_JL_REF[:2 * N], ETA_JL_2 * W_JL_REF[2 * N:]])),
    "q_minus and q_plus swapped": lambda e: (W_JL, np.concatenate(
        [-JL["eta_jl"] * (JL["q_plus"] - JL["q"]), JL["eta_jl"] * (JL["q_minus"] - JL["q"]),
         W_JL_REF[2 * N:]])),
    "a frozen robot": lambda e: (W_JL, np.zeros(4 * N)),
    "a speed cap": lambda e: (np.vstack([W_JL, I7[e["joint"]]]), np.append(W_JL_REF, 0.05)),
    "the position part only": lambda e: (W_JL[:2 * N], W_JL_REF[:2 * N]),
    "every sign flipped": lambda e: (-W_JL, W_JL_REF),
}
ETA_JL_2 = JL["eta_jl"]


@PROFILE
@given(name=st.sampled_from(sorted(JL_MUTATIONS)), row=st.integers(0, 4 * N - 1),
       joint=st.integers(0, N - 1), delta=perturbation(), data=st.data())
def test_joint_limits_reject_every_mutation(name, row, joint, delta, data):
    W, w = JL_MUTATIONS[name]({"row": row, "joint": joint, "delta": delta})
    if W.shape[1] == N and len(w) == len(W):       # and in any order, scaled
        W, w = data.draw(same_constraint(np.asarray(W), np.asarray(w), repeat=False))
    fails_without_the_answer(jl(W, w), W_JL_REF)


# --- Exercise 3 -----------------------------------------------------------------

def number_forms(value, integer=False):
    forms = [float(value), np.float64(value), np.float32(value), np.array(value)]
    if integer:
        forms.append(int(round(value)))
    return st.sampled_from(forms)


@PROFILE
@given(eta_max=number_forms(ETA_MAX_REF, integer=True), next_gap=number_forms(GAP_REF))
def test_discrete_gain_accepts_every_form(eta_max, next_gap):
    passes(gain(eta_max, next_gap))


GAIN_MUTATIONS = {
    "tau itself": lambda e: (TAU, GAP_REF),
    "the bound of |1 - tau eta| <= 1": lambda e: (2 / TAU, GAP_REF),
    "a factor on eta_max": lambda e: (e["factor"] * ETA_MAX_REF, GAP_REF),
    "the gap's sign": lambda e: (ETA_MAX_REF, -GAP_REF),
    "two steps": lambda e: (ETA_MAX_REF, (1 - TAU * ETA_JL) ** 2 * GAP),
    "the factor alone": lambda e: (ETA_MAX_REF, 1 - TAU * ETA_JL),
    "a factor of 2 on the gap": lambda e: (ETA_MAX_REF, 2 * GAP_REF),
    "the gap changed": lambda e: (ETA_MAX_REF, GAP_REF + e["delta"]),
    "the answers swapped": lambda e: (GAP_REF, ETA_MAX_REF),
}


@PROFILE
@given(name=st.sampled_from(sorted(GAIN_MUTATIONS)), delta=perturbation(),
       factor=st.floats(0.1, 10).filter(lambda c: abs(c - 1) > 1e-3))
def test_discrete_gain_rejects_every_mutation(name, delta, factor):
    eta_max, next_gap = GAIN_MUTATIONS[name]({"delta": delta, "factor": factor})
    fails_without_the_answer(gain(eta_max, next_gap), ETA_MAX_REF, GAP_REF)


# --- Exercise 4 -----------------------------------------------------------------

@PROFILE
@given(data=st.data())
def test_vfi_rows_accept_every_form(data):
    passes(vfi(*data.draw(same_constraint(W_VFI, W_VFI_REF))))


VFI_MUTATIONS = {
    **row_mutations(W_VFI, W_VFI_REF),
    "an entry of W": lambda e: (W_VFI + e["delta"] * np.outer(np.eye(2)[e["row"]],
                                                             np.eye(N)[e["column"]]), W_VFI_REF),
    "d_safe for D_safe": lambda e: (W_VFI, np.array([1.5 * (2.56 - 0.6), 1.5 * (2.5 - 3.61)])),
    "no gain": lambda e: (W_VFI, W_VFI_REF / VFI["eta_d"]),
    "a dropped row": lambda e: (W_VFI[[1 - e["row"]]], W_VFI_REF[[1 - e["row"]]]),
    "a transpose": lambda e: (W_VFI.T, W_VFI_REF),
    "both rows keep-out": lambda e: (np.vstack([W_VFI[0], -W_VFI[1]]), W_VFI_REF),
    "a frozen robot": lambda e: (W_VFI, np.zeros(2)),
    "a speed cap": lambda e: (np.vstack([W_VFI, I7[e["column"]]]), np.append(W_VFI_REF, 0.05)),
}


@PROFILE
@given(name=st.sampled_from(sorted(VFI_MUTATIONS)), row=st.integers(0, 1),
       column=st.integers(0, N - 1), delta=perturbation(), data=st.data())
def test_vfi_rows_reject_every_mutation(name, row, column, delta, data):
    W, w = VFI_MUTATIONS[name]({"row": row, "column": column, "delta": delta})
    if W.shape[1] == N:
        W, w = data.draw(same_constraint(np.asarray(W), np.asarray(w), repeat=False))
    fails_without_the_answer(vfi(W, w), W_VFI, W_VFI_REF)


# --- Exercise 5 -----------------------------------------------------------------

def letters_as(letters):
    """Strategy: a set of letters as a set, a frozenset, a list or a tuple,
    in any order."""
    return st.permutations(sorted(letters)).flatmap(
        lambda order: st.sampled_from([set(order), frozenset(order), list(order), tuple(order)]))


@PROFILE
@given(zero=letters_as(ZERO), group=letters_as(EQUAL[0]),
       outer=st.sampled_from([list, tuple, lambda g: {frozenset(x) for x in g}]))
def test_jacobian_predictions_accept_every_form(zero, group, outer):
    passes(predictions(zero, outer([group])))


def _misplaced():
    """Every answer with one letter moved out of its place (zero, the group,
    or alone) to another one."""
    answers = []
    for letter in "ABCDEFG":
        home = "zero" if letter in ZERO else "group" if letter in EQUAL[0] else "alone"
        for place in {"zero", "group", "alone"} - {home}:
            zero, group = set(ZERO) - {letter}, set(EQUAL[0]) - {letter}
            {"zero": zero, "group": group, "alone": set()}[place].add(letter)
            answers.append((zero, [group]))
    return answers


MISPLACED = _misplaced()


@PROFILE
@given(answer=st.sampled_from(MISPLACED), container=st.sampled_from([set, list, tuple]))
def test_jacobian_predictions_reject_every_misplaced_letter(answer, container):
    zero, equal = answer
    fails_without_the_answer(predictions(container(zero), [container(g) for g in equal]))


@PROFILE
@given(split=st.integers(1, 3))
def test_jacobian_predictions_reject_a_split_group(split):
    group = sorted(EQUAL[0])
    parts = [set(group[:split]), set(group[split:])]
    fails_without_the_answer(predictions(ZERO, [g for g in parts if len(g) > 1]))


# --- Exercise 6 -----------------------------------------------------------------

@st.composite
def plane_forms(draw, normal, point, others):
    """The plane with unit `normal` through `point`, written in one of the
    ways the statement names, d_pi computed from one of its points."""
    ways = [lambda: normal, lambda: normalize(normal * 3.0),
            lambda: normal * (1 / np.sqrt(1.0)), lambda: Ad(DQ([1]), normal)]
    n_pi = draw(st.sampled_from(ways))()
    p = draw(st.sampled_from([point] + others))
    return n_pi + E_ * float(vec4(p)[1:] @ vec4(n_pi)[1:])


WALL_A_FORMS = plane_forms(-i_, 8 * i_, [8 * i_ + 5 * j_, 8 * i_ - 3 * k_])
WALL_B_FORMS = plane_forms(-(i_ + j_) * (1 / np.sqrt(2)), 4 * i_, [4 * j_, 4 * i_ + 2 * k_,
                                                                  2 * i_ + 2 * j_ - 7 * k_])


@PROFILE
@given(wall_a=WALL_A_FORMS, wall_b=WALL_B_FORMS)
def test_plane_normals_accept_every_form(wall_a, wall_b):
    passes(ex.diagnose_plane_normals(wall_a, wall_b))


PLANE_MUTATIONS = {
    "the whole plane negated": lambda p, e: -1 * p,
    "the normal flipped": lambda p, e: -1 * p.P() + E_ * p.D(),
    "d_pi's sign": lambda p, e: p.P() - E_ * p.D(),
    "a shifted plane": lambda p, e: p.P() + E_ * (p.D() + e["delta"]),
    "a normal not unit": lambda p, e: e["factor"] * p.P() + E_ * p.D(),
    "a rotated normal": lambda p, e: Ad(rotation(np.cos(0.1) + k_ * np.sin(0.1)), p.P()) + E_ * p.D(),
    "rounded decimals": lambda p, e: DQ(np.round(vec4(p.P()), 4)) + E_ * p.D(),
}


@PROFILE
@given(name=st.sampled_from(sorted(PLANE_MUTATIONS)), which=st.sampled_from(["a", "b"]),
       delta=perturbation(), factor=st.floats(0.5, 2).filter(lambda c: abs(c - 1) > 1e-6))
def test_plane_normals_reject_every_mutation(name, which, delta, factor):
    walls = {"a": WALL_A, "b": WALL_B}
    walls[which] = PLANE_MUTATIONS[name](walls[which], {"delta": delta, "factor": factor})
    assume(walls["a"] != WALL_A or walls["b"] != WALL_B)    # -i_ rounds to itself
    fails_without_the_answer(ex.diagnose_plane_normals(walls["a"], walls["b"]),
                             vec4(WALL_B.P()), 2 * np.sqrt(2))


# --- Exercise 7 -----------------------------------------------------------------

@PROFILE
@given(factor=st.one_of(st.just(1.0), st.floats(0.1, 10)),
       row=st.sampled_from(["1-D", "row", "list"]),
       bound=st.sampled_from([float, np.float64, lambda b: np.array([b]), np.array]))
def test_padded_row_accepts_every_form(factor, row, bound):
    W_row = factor * ROW_REF.reshape(-1)
    W_row = {"1-D": W_row, "row": W_row[None, :], "list": W_row.tolist()}[row]
    passes(padded(W_row, bound(factor * BOUND_REF)))


ROW_MUTATIONS = {
    "the row's sign": lambda e: (-ROW_REF, BOUND_REF),
    "the bound's sign": lambda e: (ROW_REF, -BOUND_REF),
    "both signs (a negative factor)": lambda e: (-e["factor"] * ROW_REF, -e["factor"] * BOUND_REF),
    "a factor of 2 on the bound": lambda e: (ROW_REF, 2 * BOUND_REF),
    "no gain": lambda e: (ROW_REF, BOUND_REF / ETA_7),
    "padded in front": lambda e: (frame_row(FRAME, pad_front=True)[0], BOUND_REF),
    "the next frame": lambda e: frame_row(FRAME + 1),
    "the previous frame": lambda e: frame_row(FRAME - 1),
    "the end effector": lambda e: frame_row(N - 1),
    "the top wall": lambda e: frame_row(FRAME, wall=PI_TOP),
    "the top wall, its margin": lambda e: frame_row(FRAME, wall=PI_TOP, d_safe=D_SAFE_7),
    "no margin": lambda e: frame_row(FRAME),
    "the margin added": lambda e: (ROW_REF, BOUND_REF + 2 * ETA_7 * D_SAFE_7),
    "a factor on the row only": lambda e: (e["factor"] * ROW_REF, BOUND_REF),
    "an entry changed": lambda e: (ROW_REF + e["delta"] * np.eye(N)[e["column"]], BOUND_REF),
    "a column": lambda e: (ROW_REF.reshape(-1, 1), BOUND_REF),
}


@PROFILE
@given(name=st.sampled_from(sorted(ROW_MUTATIONS)), column=st.integers(0, FRAME),
       delta=perturbation(), factor=st.floats(0.1, 10).filter(lambda c: abs(c - 1) > 1e-3))
def test_padded_row_rejects_every_mutation(name, column, delta, factor):
    W_row, w_entry = ROW_MUTATIONS[name]({"column": column, "delta": delta, "factor": factor})
    fails_without_the_answer(padded(W_row, w_entry), ROW_REF, BOUND_REF)


# --- Exercise 8 -----------------------------------------------------------------

@PROFILE
@given(reference=st.sampled_from([ETA_8, ETA_8_DISCRETE]),
       relative=st.floats(-0.0099, 0.0099),
       kind=st.sampled_from([float, np.float64, np.float32, np.array]))
def test_approach_gain_accepts_every_value_within_the_tolerance(reference, relative, kind):
    passes(approach(kind(reference * (1 + relative))))


APPROACH_MUTATIONS = {
    "1/T": 1 / T_APPROACH,
    "not divided by T": np.log(1 / LEFT),
    "log10": np.log10(1 / LEFT) / T_APPROACH,
    "the fraction covered": np.log(1 / (1 - LEFT)) / T_APPROACH,
    "a factor of 2": 2 * ETA_8,
    "half": ETA_8 / 2,
    "the sign": -ETA_8,
    "tau eta_d > 1": 150.0,
}


@PROFILE
@given(value=st.one_of(st.sampled_from(sorted(APPROACH_MUTATIONS.values())),
                       st.floats(0.0102, 0.5).map(lambda r: ETA_8 * (1 + r)),
                       st.floats(0.0102, 0.5).map(lambda r: ETA_8_DISCRETE * (1 - r))))
def test_approach_gain_rejects_every_value_outside_the_tolerance(value):
    fails_without_the_answer(approach(value), ETA_8, ETA_8_DISCRETE)


# --- Exercise 9 -----------------------------------------------------------------

ALL_WALLS = WALLS + (LEFT_WALL,)


@SLOW
@given(data=st.data(), returns=st.sampled_from([tuple, list]))
def test_third_wall_accepts_every_form(data, returns):
    # The same reordering, factors and repeats at every q: drawn once.
    order = data.draw(st.permutations(range(3 * N)))
    factors = np.array(data.draw(st.lists(st.floats(0.1, 10), min_size=3 * N, max_size=3 * N)))
    repeated = data.draw(st.lists(st.integers(0, 3 * N - 1), max_size=3))
    as_list, column = data.draw(st.booleans()), data.draw(st.booleans())

    def constraint(robot, q):
        W, w = wall_rows(q, ALL_WALLS)
        rows = list(order) + repeated
        W, w = W[rows] * factors[rows, None], w[rows] * factors[rows]
        w = w[:, None] if column else w
        return returns([W.tolist(), w.tolist()] if as_list else [W, w])
    passes(third_wall(LEFT_WALL, constraint))


def _changed(change):
    """constraint(robot, q): the three walls' rows, changed by `change`."""
    def constraint_for(e):
        def constraint(robot, q):
            W, w = wall_rows(q, ALL_WALLS)
            return change(W, w, e)
        return constraint
    return constraint_for


def _cap(cap):
    return _changed(lambda W, w, e: (np.vstack([W, I7, -I7]),
                                     np.concatenate([w, cap * np.ones(2 * N)])))


class Hostile:
    """An object that breaks whatever numpy or Python does with it."""
    def __array__(self, *args, **kwargs):
        raise RuntimeError("no array for you")

    def __iter__(self):
        raise RuntimeError("no iteration either")

    def __float__(self):
        raise RuntimeError("nor a float")


NEW = np.arange(2, 3 * N, 3)        # the new wall's rows, one per frame
THIRD_WALL_MUTATIONS = {
    "the old walls with a speed cap": lambda e: (lambda robot, q: (
        np.vstack([wall_rows(q, WALLS)[0], I7, -I7]),
        np.concatenate([wall_rows(q, WALLS)[1], 0.5 * np.ones(2 * N)]))),
    "a frozen robot": _cap(1e-3),
    "a speed cap": _cap(0.5),
    "the old walls only": lambda e: (lambda robot, q: wall_rows(q, WALLS)),
    "a new row dropped": _changed(lambda W, w, e: (np.delete(W, NEW[e["frame"]], 0),
                                                   np.delete(w, NEW[e["frame"]]))),
    "an old row dropped": _changed(lambda W, w, e: (np.delete(W, 3 * e["frame"], 0),
                                                    np.delete(w, 3 * e["frame"]))),
    "a new row's sign": _changed(lambda W, w, e: (W * np.where(
        np.arange(3 * N) == NEW[e["frame"]], -1, 1)[:, None], w)),
    "a factor of 2 on the new bounds": _changed(lambda W, w, e: (W, w * np.where(
        np.isin(np.arange(3 * N), NEW), 2, 1))),
    "eta_d = 0 (bounds zero)": _changed(lambda W, w, e: (W, 0 * w)),
    "the bounds' signs": _changed(lambda W, w, e: (W, -w)),
    "a transpose": _changed(lambda W, w, e: (W.T, w)),
    "the rows of q(0) at every q": lambda e: (lambda robot, q: wall_rows(two_wall_run()[0],
                                                                         ALL_WALLS)),
    # Issue 24: a cap that restricts qdot at 18 configurations of the run,
    # none of the nine a coarser check sampled, and the right rows with
    # bounds clamped at zero (the wall is crossed between those samples).
    "a cap that binds between samples": _cap(50.0),
    "bounds clamped at zero": _changed(lambda W, w, e: (W, np.maximum(w, 0.0))),
    "a complex W": _changed(lambda W, w, e: (W + 1e-3j, w)),
    "a W whose __array__ raises": lambda e: (lambda robot, q: (Hostile(), wall_rows(q, ALL_WALLS)[1])),
    "end-effector rows only": lambda e: (lambda robot, q: (
        wall_rows(q, ALL_WALLS)[0][-3:], wall_rows(q, ALL_WALLS)[1][-3:])),
}


@SLOW
@given(name=st.sampled_from(sorted(THIRD_WALL_MUTATIONS)), frame=st.integers(1, N - 1))
def test_third_wall_rejects_every_mutation(name, frame):
    constraint = THIRD_WALL_MUTATIONS[name]({"frame": frame})
    references = wall_rows(two_wall_run()[0], ALL_WALLS)
    fails_without_the_answer(third_wall(LEFT_WALL, constraint), *references)


# --- Exercise 10 ------------------------------------------------------------------

@PROFILE
@given(factor=st.one_of(st.just(1.0), st.floats(0.1, 10)),
       row=st.sampled_from(["1-D", "1 x n", "list"]), bound=st.sampled_from(["float", "array"]))
def test_shaft_keep_out_accepts_every_form(factor, row, bound):
    W_row = factor * SHAFT_ROW_REF
    W_row = {"1-D": W_row, "1 x n": W_row[None, :], "list": W_row.tolist()}[row]
    w_entry = factor * SHAFT_BOUND_REF
    passes(keep_out(W_row, w_entry if bound == "float" else np.array([w_entry])))


KEEP_OUT_MUTATIONS = {
    "the safe zone's row": lambda e: (-SHAFT_ROW_REF, -SHAFT_BOUND_REF),
    "a W sign": lambda e: (-SHAFT_ROW_REF, SHAFT_BOUND_REF),
    "a bound sign": lambda e: (SHAFT_ROW_REF, -SHAFT_BOUND_REF),
    "the line along z": lambda e: shaft_line_row(direction=k_)[:2],
    "one entry changed": lambda e: (SHAFT_ROW_REF + e["delta"] * np.eye(N)[e["column"]],
                                    SHAFT_BOUND_REF),
    "the bound changed": lambda e: (SHAFT_ROW_REF, SHAFT_BOUND_REF + e["delta"]),
    "different factors": lambda e: (2 * SHAFT_ROW_REF, SHAFT_BOUND_REF),
    "a complex row": lambda e: (SHAFT_ROW_REF + 1e-3j, SHAFT_BOUND_REF),
    "a raising row": lambda e: (Hostile(), SHAFT_BOUND_REF),
}


@PROFILE
@given(name=st.sampled_from(sorted(KEEP_OUT_MUTATIONS)), column=st.integers(0, N - 1),
       delta=perturbation())
def test_shaft_keep_out_rejects_every_mutation(name, column, delta):
    W_row, w_entry = KEEP_OUT_MUTATIONS[name]({"column": column, "delta": delta})
    fails_without_the_answer(keep_out(W_row, w_entry), SHAFT_ROW_REF, SHAFT_BOUND_REF)


# --- junk in place of every answer ------------------------------------------------

JUNK = st.one_of(
    st.none(), st.just(Ellipsis), st.booleans(), st.integers(-10**6, 10**6),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5),
    st.lists(st.one_of(st.floats(), st.text(max_size=2)), max_size=4),
    st.just(np.full((3, 3), np.nan)), st.just(np.zeros((0, 7))), st.just(np.ones((2, 2, 2))),
    st.just(np.array(["a", "b"])), st.just({"W": 1}), st.just(Hostile()), st.just(1j),
    st.just(H_REF + 1e-3j), st.just(np.random.default_rng(0).random((3000, N))),
    st.just(DQ([1, 2, 3, 4])), st.just(lambda *args: None), st.just(lambda *args: 1 / 0),
)

ANSWERS = {   # each check with its valid data, and which arguments are the answer
    "qp_objective": (lambda a, b: qp(a, b)),
    "joint_limits": (lambda a, b: jl(a, b)),
    "discrete_gain": (lambda a, b: gain(a, b)),
    "vfi_rows": (lambda a, b: vfi(a, b)),
    "jacobian_predictions": (lambda a, b: predictions(a, b)),
    "plane_normals": (lambda a, b: ex.diagnose_plane_normals(a, b)),
    "padded_row": (lambda a, b: padded(a, b)),
    "approach_gain": (lambda a, b: approach(a)),
    "third_wall": (lambda a, b: third_wall(a, b)),
    "shaft_keep_out": (lambda a, b: keep_out(a, b)),
}
REFERENCES = {
    "qp_objective": (H_REF, F_REF), "joint_limits": (W_JL, W_JL_REF),
    "discrete_gain": (ETA_MAX_REF, GAP_REF), "vfi_rows": (W_VFI, W_VFI_REF),
    "jacobian_predictions": (ZERO, EQUAL), "plane_normals": (WALL_A, WALL_B),
    "padded_row": (ROW_REF, BOUND_REF), "approach_gain": (ETA_8, None),
    "third_wall": (LEFT_WALL, lambda robot, q: wall_rows(q, ALL_WALLS)),
    "shaft_keep_out": (SHAFT_ROW_REF, SHAFT_BOUND_REF),
}


def test_every_check_is_fuzzed():
    assert {e.diagnose.__name__.replace("diagnose_", "") for e in ex.exercises(ex.LESSON)} \
        == set(ANSWERS)


@pytest.mark.parametrize("name", sorted(ANSWERS))
@settings(PROFILE, max_examples=40)
@given(junk=JUNK, slot=st.integers(0, 1))
def test_junk_gets_a_message_never_an_exception(name, junk, slot):
    answer = list(REFERENCES[name])
    answer[slot] = junk
    correct, message = ANSWERS[name](*answer)
    assert isinstance(message, str) and message
    if not (name == "approach_gain" and slot == 1):        # exercise 8 has one answer
        assert not correct, f"junk passed: {message}"
