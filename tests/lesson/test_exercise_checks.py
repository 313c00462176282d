"""The lesson's exercise checks (robots/exercises/), by example: each
accepts the reference answer and the equivalent forms the issue names,
rejects typical wrong answers with the specific message meant for them,
answers bad input with a clear message (never a traceback), and never
prints the reference answer. tests/lesson/test_exercise_properties.py
generates many more forms and mistakes.

The exercise data are those of the lesson's answer cells (exercise_data.py)."""
import numpy as np
import pytest
from dqrobotics import E_, i_, j_, k_, normalize, vec4

from exercise_data import (D_SAFE_7, PI_TOP, ETA_10, NERVE_SAFE, SHAFT_BOUND_REF, SHAFT_D,
                           SHAFT_ROW_REF, keep_out, shaft_line_row, BOUND_REF, EQUAL, ETA, ETA_7, ETA_8, ETA_8_DISCRETE, ETA_D, ETA_JL,
                           ETA_MAX_REF, F_REF, FRAME, GAP, GAP_REF, H_REF, I7, J, J_A, J_O, JL,
                           LAM, LEFT, LEFT_WALL, LOWER, N, NORMAL_B, Q_SECTION_7, ROBOT, ROW_REF,
                           T_APPROACH, TAU, UPPER, W_JL, W_JL_MIN, W_JL_MIN_REF, W_JL_REF, W_VFI,
                           W_VFI_REF, WALL_A, WALL_B, WALLS, X_TILDE, ZERO, approach,
                           frame_distances, frame_row, gain, jl, padded, predictions, qp,
                           third_wall, three_walls, two_wall_run, vfi, wall_rows)
from exercise_data import (SPHERE_Q0, WALL_Q0, central_differences, frame_distance, in_float32,
                           seven_digits, shaft_squared_distance, wall_rows_by_differences)
from verdicts import accepts, rejects

from robots import exercises as ex
from robots.exercises import jacobians


def test_checks_print_their_feedback_wrapped(capsys):
    assert ex.check_discrete_gain(..., ..., 0.004, 400.0, 0.05) is None
    assert "Exercise 3 is not answered yet" in capsys.readouterr().out
    ex.check_qp_objective(H_REF, -F_REF, J, X_TILDE, ETA, LAM)
    printed = capsys.readouterr().out
    assert printed.startswith("Not yet. f has the wrong sign.")
    assert max(len(line) for line in printed.splitlines()) <= ex.WIDTH


# Placeholder answers (and valid data) for every check of the lesson.
UNANSWERED = {
    ex.diagnose_qp_objective: (..., ..., np.eye(2), np.ones(2), 1.0, 1.0),
    ex.diagnose_joint_limits: (None, ..., np.zeros(2), -np.ones(2), np.ones(2), 1.0, np.ones(2)),
    ex.diagnose_discrete_gain: (..., 1.0, 0.01, 1.0, 1.0),
    ex.diagnose_vfi_rows: (..., ..., 1.0, np.ones(2), 0.5, 1.0, np.ones(2), 2.0, 1.0),
    ex.diagnose_jacobian_predictions: (..., ..., np.zeros(N)),
    ex.diagnose_plane_normals: (..., ...),
    ex.diagnose_padded_row: (..., ..., ROBOT, np.zeros(N), 2, j_ - 2 * E_, 1.0),
    ex.diagnose_approach_gain: (..., 1.5, 0.05, 0.01),
    ex.diagnose_third_wall: (..., ..., (), 1.0, np.zeros((2, N))),
    ex.diagnose_shaft_keep_out: (..., ..., None, None, None, 0.3, 1.0),
}


@pytest.mark.parametrize("exercise", ex.exercises(ex.LESSON), ids=lambda e: f"ex{e.number}")
def test_unanswered_exercise_says_so(exercise):
    assert exercise.diagnose in UNANSWERED, f"give exercise {exercise.number} a placeholder answer here"
    correct, message = exercise.diagnose(*UNANSWERED[exercise.diagnose])
    assert not correct
    assert f"Exercise {exercise.number} is not answered yet" in message


# --- Exercise 1 --------------------------------------------------------------

def test_qp_objective_accepts_the_reference():
    accepts(qp(H_REF, F_REF))


def test_qp_objective_accepts_what_the_controller_accepts():
    # Issue 15, item 4: f as a (7, 1) column; also nested lists.
    accepts(qp(H_REF, F_REF.reshape(-1, 1)))
    accepts(qp(H_REF.tolist(), F_REF.tolist()))


@pytest.mark.parametrize("H, f, expected", [
    (J.T @ J + LAM * np.eye(N), F_REF, "You passed lambda where lambda^2 is meant"),
    (2 * H_REF, 2 * F_REF, "H is twice what the controller builds"),
    (H_REF, -F_REF, "f has the wrong sign"),
    (J.T @ J, F_REF, "H has no damping term"),
    (H_REF, J.T @ X_TILDE, "f lacks the gain"),
    (H_REF, 10 * J.T @ X_TILDE, "f uses the lesson's gain"),
    (H_REF, 3 * F_REF, "f points the right way but is scaled wrongly"),
    (J @ J.T + LAM**2 * np.eye(4), F_REF, "the size of J J^T"),
    (H_REF, J @ J.T @ X_TILDE, "transpose J"),
])
def test_qp_objective_diagnoses(H, f, expected):
    rejects(qp(H, f), expected, H_REF, F_REF)


def test_qp_objective_points_to_the_first_wrong_entry():
    H = H_REF.copy()
    H[2, 5] += 0.3
    H[5, 2] += 0.3
    rejects(qp(H, F_REF), "H[2, 5] is the first wrong entry", H_REF, F_REF)


def test_qp_objective_bad_input():
    rejects(qp("H", F_REF), "must be a numpy array of numbers")
    rejects(qp(H_REF, F_REF.reshape(1, -1)), "f has shape (1, 7), a row")
    rejects(qp(np.ones((3, 3)), F_REF), "must have shape (7, 7)")


# --- Exercise 2 --------------------------------------------------------------

def test_joint_limits_accept_the_reference():
    accepts(jl(W_JL, W_JL_REF))


def test_the_velocity_limits_matter_at_this_configuration():
    assert np.any(LOWER > JL["qdot_max"]) and np.any(UPPER > JL["qdot_max"])


def test_joint_limits_accept_the_combined_minimum():
    combined = np.concatenate([np.minimum(LOWER, JL["qdot_max"]), np.minimum(UPPER, JL["qdot_max"])])
    accepts(jl(np.vstack([-I7, I7]), combined))


def test_joint_limits_accept_any_order_and_positive_factors():
    # Issue 15, item 4: the velocity blocks first; rows shuffled and scaled.
    velocity_first = np.r_[2 * N:4 * N, 0:2 * N]
    accepts(jl(W_JL[velocity_first], W_JL_REF[velocity_first]))
    order = np.random.default_rng(3).permutation(4 * N)
    factor = np.linspace(0.5, 4, 4 * N)[:, None]
    accepts(jl(W_JL[order] * factor, W_JL_REF[order] * factor[:, 0]))
    accepts(jl(W_JL.astype(int).tolist(), W_JL_REF[:, None]))        # lists, ints, a column


def test_joint_limits_accept_a_repeated_row_but_not_a_dropped_one():
    accepts(jl(np.vstack([W_JL, W_JL[3]]), np.append(W_JL_REF, W_JL_REF[3])))
    # Row 0 is looser than the velocity row of joint 1 here: without it the
    # rows still hold every tighter row, beside rows of the blocks (the form
    # the statement accepts, issue 24); row 1 is the tighter one, and
    # dropping it lets joint 2 run faster towards its limit.
    assert LOWER[0] > JL["qdot_max"][0] and LOWER[1] < JL["qdot_max"][1]
    rejects(jl(np.delete(W_JL, 1, 0), np.delete(W_JL_REF, 1)), "W has 27 rows", W_JL_REF)
    # Issue 24: the tighter rows pass beside all the position rows or all the
    # velocity rows (each a formula right at every q).
    accepts(jl(np.vstack([W_JL, W_JL_MIN]), np.concatenate([W_JL_REF, W_JL_MIN_REF])))
    accepts(jl(np.vstack([W_JL_MIN, W_JL[2 * N:]]), np.concatenate([W_JL_MIN_REF, W_JL_REF[2 * N:]])))
    accepts(jl(np.vstack([W_JL_MIN, W_JL[:2 * N]]), np.concatenate([W_JL_MIN_REF, W_JL_REF[:2 * N]])))
    accepts(jl(np.vstack([W_JL_MIN, W_JL_MIN[0]]), np.append(W_JL_MIN_REF, W_JL_MIN_REF[0])))


LOOSE = [i for i in range(4 * N) if W_JL_REF[i] > W_JL_MIN_REF[(i // N) % 2 * N + i % N]]


def test_the_statements_loose_rows_exist_at_ex2_q():
    # The statement's "a row that happens to be loose at ex2_q": there are
    # such rows in both kinds, so leaving them out is a mistake to judge.
    assert {row // (2 * N) for row in LOOSE} == {0, 1}, LOOSE


@pytest.mark.parametrize("dropped", [[LOOSE[0]], [LOOSE[-1]], LOOSE[:3],
                                     [r for r in LOOSE if r < N]])
def test_joint_limits_reject_rows_left_out_because_they_are_loose(dropped):
    # Issue 36, item 4: "a row that happens to be loose at ex2_q still
    # counts", yet 28 rows less one loose row were accepted, told "(14 rows)".
    # Left out alone, a few at once, or every loose row of one block: the
    # feasible set at ex2_q is the same, and the check says which are missing.
    message = rejects(jl(np.delete(W_JL, dropped, 0), np.delete(W_JL_REF, dropped)),
                      "A row that is loose at this q still counts", W_JL_REF)
    for row in dropped:
        kind, side = ("position", "velocity")[row // (2 * N)], ("lower", "upper")[(row // N) % 2]
        assert f"the {side} {kind} limit of joint {row % N + 1}" in message, message
    assert "(14 rows)" not in message


def test_joint_limits_name_what_they_accept_in_their_own_counts():
    # The message counts the answer's rows as it has them.
    correct, message = jl(W_JL_MIN, W_JL_MIN_REF)
    assert correct and "(14 rows)" in message and "beside" not in message, message
    correct, message = jl(np.vstack([W_JL_MIN, W_JL[2 * N:]]),
                          np.concatenate([W_JL_MIN_REF, W_JL_REF[2 * N:]]))
    assert correct and "beside all the velocity rows" in message, message
    correct, message = jl(W_JL, W_JL_REF)
    assert correct and "four blocks (28 rows)" in message, message


def test_joint_limits_name_the_wrong_bound_whatever_the_order():
    velocity_first = np.r_[2 * N:4 * N, 0:2 * N]
    w = np.concatenate([-LOWER, UPPER, JL["qdot_max"], JL["qdot_max"]])
    rejects(jl(W_JL[velocity_first], w[velocity_first]),
            "w has the wrong sign in the rows of the lower position limits", W_JL_REF)
    w = W_JL_REF.copy()
    w[24] += 0.25                        # the statement's row 24 is the answer's row 10
    rejects(jl(W_JL[velocity_first], w[velocity_first]),
            "w[10] is the first wrong velocity entry", W_JL_REF)


def test_joint_limits_reject_a_speed_cap_that_the_limits_do_not_ask_for():
    rejects(jl(np.vstack([W_JL, I7[:1]]), np.append(W_JL_REF, 0.1)),
            "row 28 forbids velocities that the joint limits allow", W_JL_REF)


@pytest.mark.parametrize("W, w, expected", [
    (W_JL.T, W_JL_REF, "W is transposed"),
    (np.vstack([I7, I7, -I7, I7]), W_JL_REF, "W has the wrong sign in rows 0-6 (position, lower)"),
    (W_JL, np.concatenate([-LOWER, UPPER, JL["qdot_max"], JL["qdot_max"]]),
     "flips the bound too"),
    (W_JL, np.concatenate([LOWER, UPPER, -JL["qdot_max"], JL["qdot_max"]]),
     "would forbid even qdot = 0"),
    (W_JL, np.concatenate([LOWER, UPPER, 2 * JL["qdot_max"], 2 * JL["qdot_max"]]),
     "carry the gain eta_jl"),
    (W_JL, np.concatenate([LOWER / 2, UPPER / 2, JL["qdot_max"], JL["qdot_max"]]),
     "lack the gain eta_jl"),
    (np.vstack([-I7, I7]), np.concatenate([LOWER, UPPER]), "the joint-position part, right"),
    (np.vstack([-I7, I7]), np.concatenate([np.maximum(LOWER, JL["qdot_max"]),
                                           np.maximum(UPPER, JL["qdot_max"])]),
     "the joint-position part only"),
    (-W_JL, W_JL_REF, "Every block of W has the opposite sign"),
    (W_JL, np.concatenate([LOWER - 2 * 0.05, UPPER + 2 * 0.05, JL["qdot_max"], JL["qdot_max"]]),
     "use the joint limits themselves"),
])
def test_joint_limits_diagnose(W, w, expected):
    rejects(jl(W, w), expected, W_JL_REF)


def test_joint_limits_give_a_wrong_position_block_its_own_message():
    # Issue 24: 14 rows that are not the position blocks are judged as such.
    rejects(jl(np.vstack([-I7, I7]), np.concatenate([-LOWER, UPPER])), "flips the bound too")
    rejects(jl(np.vstack([-I7, I7]), np.concatenate([-LOWER, UPPER])),
            "the joint-position part only")


def test_joint_limits_answer_fast_with_a_message_for_thousands_of_rows():
    # Issue 24: 3000 random rows kept the check busy for 51 s.
    rng = np.random.default_rng(3)
    rejects(jl(rng.random((3000, N)), rng.random(3000)), "entries")
    rejects(jl(rng.random((101, N)), rng.random(101)), "reads up to 100")


def test_every_check_refuses_complex_and_raising_input():
    class Raising:
        def __array__(self, *args, **kwargs):
            raise RuntimeError("no array for you")
    rejects(qp(H_REF + 1e-3j, F_REF), "complex")
    rejects(jl(W_JL + 0j, W_JL_REF), "complex")
    rejects(vfi(Raising(), W_VFI_REF), "numpy cannot read")
    rejects(padded(ROW_REF * (1 + 0j), BOUND_REF), "complex")
    rejects(third_wall(LEFT_WALL, lambda robot, q: (Raising(), np.zeros(21))),
            "numpy cannot read")
    rejects(third_wall(LEFT_WALL, lambda robot, q: (np.zeros((21, 3)), Raising())),
            "pad joint-frame Jacobians")


def test_joint_limits_point_to_the_first_wrong_entry():
    w = W_JL_REF.copy()
    w[24] += 0.25
    rejects(jl(W_JL, w), "w[24] is the first wrong velocity entry", W_JL_REF)


def test_joint_limits_bad_input():
    rejects(jl(W_JL, W_JL_REF[None, :]), "w has shape (1, 28)")
    rejects(jl([["a"]], W_JL_REF), "must be a numpy array of numbers")


# --- Exercise 3 --------------------------------------------------------------

def test_discrete_gain_accepts_the_reference():
    accepts(gain(ETA_MAX_REF, GAP_REF))
    accepts(gain(250, np.float32(GAP_REF)))                  # an int, a numpy float32
    accepts(gain(np.array(ETA_MAX_REF), np.float64(GAP_REF)))    # a 0-d array


@pytest.mark.parametrize("eta_max, next_gap, expected", [
    (TAU, GAP_REF, "you gave tau itself"),
    (2 / TAU, GAP_REF, "|1 - tau eta_jl| <= 1"),
    (ETA_MAX_REF, -GAP_REF, "next_gap has the wrong sign"),
    (ETA_MAX_REF, (1 - TAU * ETA_JL) ** 2 * GAP, "that is two steps"),
    (0.5 / TAU, GAP_REF, "safe but not the largest"),
    (1.5 / TAU, GAP_REF, "eta_max is too large"),
])
def test_discrete_gain_diagnoses(eta_max, next_gap, expected):
    rejects(gain(eta_max, next_gap), expected, ETA_MAX_REF, GAP_REF)


def test_discrete_gain_bad_input():
    rejects(gain("250", GAP_REF), "eta_max must be a number")
    rejects(gain(ETA_MAX_REF, np.array([1.0, 2.0])), "next_gap must be a number")


# --- Exercise 4 --------------------------------------------------------------

def test_vfi_rows_accept_the_reference():
    accepts(vfi(W_VFI, W_VFI_REF))


def test_vfi_rows_accept_the_other_order_and_positive_factors():
    # The order of two rows does not change the feasible set.
    accepts(vfi(W_VFI[::-1], W_VFI_REF[::-1]))
    accepts(vfi(W_VFI * [[2.0], [0.5]], (W_VFI_REF * [2.0, 0.5])[:, None]))
    accepts(vfi(W_VFI.tolist(), W_VFI_REF.tolist()))


def test_vfi_rows_name_the_answers_own_row():
    # The anchor's row comes first here and has the wrong sign: its row 0.
    rejects(vfi(np.vstack([-J_A, -J_O]), W_VFI_REF[::-1]),
            "Row 0 of W has the wrong sign: a keep-in zone", W_VFI, W_VFI_REF)


@pytest.mark.parametrize("W, w, expected", [
    (np.vstack([-J_O, -J_A]), W_VFI_REF, "Row 1 of W has the wrong sign: a keep-in zone"),
    (np.vstack([J_O, J_A]), W_VFI_REF, "Row 0 of W has the wrong sign: a keep-out zone"),
    (W_VFI, np.array([1.5 * (2.56 - 0.6), 1.5 * (2.5 - 3.61)]),
     "you used d_safe where D_safe = d_safe^2 is meant"),
    (W_VFI, np.array([W_VFI_REF[0], -W_VFI_REF[1]]), "w[1] has the wrong sign"),
    (W_VFI[::-1], W_VFI_REF, "w[1] is wrong: it is eta_d times D_tilde for a keep-out zone"),
    (W_VFI, W_VFI_REF / 1.5, "lacks the gain eta_d"),
])
def test_vfi_rows_diagnose(W, w, expected):
    rejects(vfi(W, w), expected, W_VFI, W_VFI_REF)


def test_vfi_rows_bad_input():
    rejects(vfi(W_VFI.T, W_VFI_REF), "W is transposed")
    rejects(vfi(W_VFI, [[1.0, 2.0, 3.0]]), "w has shape (1, 3)")


# --- Exercise 5 --------------------------------------------------------------

def test_jacobian_predictions_accept_the_reference():
    accepts(predictions(ZERO, EQUAL))
    accepts(predictions(["F", "A"], ({"E", "D", "C", "B"},)))
    accepts(predictions(("A", "F"), {frozenset("BCDE")}))       # a set of groups


def test_jacobian_predictions_depend_on_the_q_they_are_given():
    # Issue 15, item 5: the check reads the q it is given, never a global.
    # At q = 0 the arm is stretched along x, and B to E vanish too.
    accepts(ex.diagnose_jacobian_predictions(set("ABCDEF"), [], np.zeros(N)))
    rejects(ex.diagnose_jacobian_predictions(ZERO, EQUAL, np.zeros(N)),
            "zero Jacobians are missing from zero")


@pytest.mark.parametrize("zero, equal, expected", [
    ({"A"}, [{"B", "C", "D", "E"}], "One zero Jacobian is missing from zero"),
    ({"A", "F", "G"}, [{"B", "C", "D", "E"}], "One of the letters in zero has a Jacobian that is not zero"),
    ({"A", "F"}, [{"B", "C", "D", "E", "G"}], "One of your groups holds Jacobians that are not all equal"),
    ({"A", "F"}, [{"B", "D", "E"}], "a Jacobian left out of it equals those in it"),
    ({"A", "F"}, [{"C", "D", "E"}], "a Jacobian left out of it equals those in it"),
    ({"A", "F"}, [{"B", "C"}, {"D", "E"}], "Two of your groups are right as far as they go"),
    ({"A", "F"}, [], "Some Jacobians that you left out of every group are equal"),
    ({"A", "F", "C"}, [{"B", "D", "E"}], "One of the letters in zero has a Jacobian that is not zero"),
])
def test_jacobian_predictions_diagnose(zero, equal, expected):
    rejects(predictions(zero, equal), expected)


@pytest.mark.parametrize("zero, equal", [
    ({"A"}, []), ({"F"}, []), ({"A", "F"}, [{"B", "D", "E"}]), ({"A", "F"}, [{"C", "D", "E"}]),
    ({"A", "F", "B"}, [{"C", "D", "E"}]), ({"A", "F"}, [{"B", "C", "D", "E", "G"}])])
def test_jacobian_predictions_name_no_letter(zero, equal):
    # Issue 24: naming the first wrong letter (or blaming B when C or E is
    # left out) let a learner find the answer by flipping letters one at a
    # time; the feedback names none, and no hint states an item's answer.
    correct, message = predictions(zero, equal)
    assert not correct
    assert not any(f" {letter} " in f" {message} ".replace(",", " ").replace(".", " ")
                   for letter in "ABCDEFG" if letter != "A"), message
    assert "{" not in message


def test_jacobian_predictions_bad_input():
    rejects(predictions("AF", EQUAL), "yours is the string 'AF'")
    rejects(predictions({"A", "Z"}, EQUAL), "the items are the letters")
    rejects(predictions(ZERO, {"B", "C"}), "equal must be a list of sets")
    rejects(predictions(ZERO, [{"B"}]), "holds a single letter")


def test_jacobian_items_are_what_the_hints_say():
    values = {k: v.reshape(-1) for k, v in jacobians.jacobian_items(Q_SECTION_7).items()}
    assert np.abs(values["A"]).max() == 0 and np.abs(values["F"]).max() < 1e-12
    for letter in "CDE":
        assert np.allclose(values[letter], values["B"], atol=1e-9)
    assert np.abs(values["G"] - values["B"]).max() > 1


# --- Exercise 6 --------------------------------------------------------------

def test_plane_normals_accept_the_reference():
    accepts(ex.diagnose_plane_normals(WALL_A, WALL_B))


def test_plane_normals_accept_the_ways_the_statement_names():
    # Issue 15, item 3: a DQ cannot be divided by a float; the statement says
    # to multiply by 1/np.sqrt(2) or to normalize, and both give the plane.
    with pytest.raises(TypeError):
        (i_ + j_) / np.sqrt(2)
    accepts(ex.diagnose_plane_normals(WALL_A, normalize(-(i_ + j_)) - 2 * np.sqrt(2) * E_))
    accepts(ex.diagnose_plane_normals(-1 * i_ - 8.0 * E_, -np.sqrt(0.5) * (i_ + j_) - 2 ** 1.5 * E_))


@pytest.mark.parametrize("wall_a, wall_b, expected", [
    (i_ + 8 * E_, WALL_B, "wall_a is the right set of points, but its normal points away"),
    (-i_ + 8 * E_, WALL_B, "wall_a has the right normal line but lies on the other side"),
    (WALL_A, -(i_ + j_) - 4 * E_, "its normal has norm 1.41421, and DQ Robotics needs a unit normal"),
    (WALL_A, -(i_ + j_) * 0.7071 - 2.8284 * E_, "a DQ cannot be divided by a number"),
    (WALL_A, NORMAL_B - 4 * E_, "wall_b does not pass through the wall's points"),
    (WALL_A, -NORMAL_B + 2 * np.sqrt(2) * E_, "wall_b is the right set of points, but its normal"),
])
def test_plane_normals_diagnose(wall_a, wall_b, expected):
    rejects(ex.diagnose_plane_normals(wall_a, wall_b), expected, vec4(WALL_B.P()), 2 * np.sqrt(2))


def test_plane_normals_bad_input():
    rejects(ex.diagnose_plane_normals(np.array([0, -1, 0, 0]), WALL_B), "wall_a must be a DQ")


# --- Exercise 7 --------------------------------------------------------------

def test_padded_row_accepts_the_reference():
    accepts(padded(ROW_REF, BOUND_REF))
    accepts(padded(ROW_REF.reshape(-1), np.array([BOUND_REF])))
    accepts(padded(ROW_REF.tolist(), float(BOUND_REF)))


def test_padded_row_accepts_a_positive_factor_on_both_sides():
    correct, message = padded(3 * ROW_REF, 3 * BOUND_REF)
    assert correct and "times a positive factor" in message, message
    rejects(padded(-3 * ROW_REF, -3 * BOUND_REF), "W_row has the wrong sign", ROW_REF, BOUND_REF)
    rejects(padded(3 * ROW_REF, BOUND_REF), "w_entry is wrong", ROW_REF, BOUND_REF)


@pytest.mark.parametrize("W_row, w_entry, expected", [
    (-ROW_REF, BOUND_REF, "W_row has the wrong sign"),
    (frame_row(FRAME, pad_front=True)[0], BOUND_REF, "padded on the wrong side"),
    # Issue 24: the top wall's row is not "the wrong sign" (flipped as told,
    # its bound would still be the top wall's).
    (*frame_row(FRAME, wall=PI_TOP, d_safe=D_SAFE_7), "did you take the other wall?"),
    (*frame_row(FRAME), "w_entry leaves out the margin"),
    (ROW_REF, BOUND_REF + 2 * ETA_7 * D_SAFE_7, "w_entry adds the margin"),
    (frame_row(FRAME + 1)[0], BOUND_REF, "belongs to the next frame"),
    (frame_row(N - 1)[0], BOUND_REF, "the end effector's row"),
    (ROW_REF, -BOUND_REF, "w_entry has the wrong sign"),
    (ROW_REF, BOUND_REF / ETA_7, "w_entry lacks the gain eta_d"),
])
def test_padded_row_diagnoses(W_row, w_entry, expected):
    rejects(padded(W_row, w_entry), expected, ROW_REF, BOUND_REF)


def test_padded_row_bad_input():
    rejects(padded(ROW_REF[:, :3], BOUND_REF), "Pad it with zeros to n = 7 columns")
    rejects(padded(ROW_REF, "big"), "must be a numpy array of numbers")


# --- Exercise 8 --------------------------------------------------------------

def test_approach_gain_accepts_the_reference():
    accepts(approach(ETA_8))
    accepts(approach(ETA_8_DISCRETE))    # discrete time


def test_approach_gain_accepts_within_the_stated_tolerance():
    # Issue 15, item 2: the solution's own "about 2 per second", and 1.997.
    for eta_d in (2, 2.0, 1.997, ETA_8 * 1.0099, ETA_8 * 0.9901):
        accepts(approach(eta_d))
    for eta_d in (ETA_8 * 1.0101, ETA_8_DISCRETE * 0.9899):
        rejects(approach(eta_d), "outside both tolerances", ETA_8)


def test_approach_gain_names_both_accepted_values():
    # Issue 24: the check accepts 1 % around either value, so the feedback
    # names both, the numbers once the answer is right.
    correct, message = approach(ETA_8_DISCRETE)
    assert correct and f"{ETA_8:.4f}" in message and f"{ETA_8_DISCRETE:.4f}" in message, message
    correct, message = approach(1.5)
    assert not correct and "continuous-time" in message and "discrete-time" in message
    assert f"{ETA_8:.4f}" not in message and f"{ETA_8_DISCRETE:.4f}" not in message


def test_approach_gain_feedback_reports_the_continuous_fraction():
    # The fraction left with the learner's eta_d, e^(-eta_d T), not the
    # discrete-time one, which even the exact answer would miss (4.8 %).
    correct, message = approach(1 / T_APPROACH)
    assert not correct and "leaves 36.8% of the distance" in message, message
    assert (1 - 0.01 * ETA_8) ** 150 == pytest.approx(0.0485, abs=5e-5)


@pytest.mark.parametrize("eta_d, expected", [
    (1 / T_APPROACH, "1/T is the time constant"),
    (np.log(1 / LEFT), "you forgot to divide by the approach time"),
    (np.log10(1 / LEFT) / T_APPROACH, "that is log10"),
    (np.log(1 / (1 - LEFT)) / T_APPROACH, "the fraction covered where the fraction left is meant"),
    (-ETA_8, "eta_d must be positive"),
    (150.0, "tau eta_d > 1"),
])
def test_approach_gain_diagnoses(eta_d, expected):
    rejects(approach(eta_d), expected, ETA_8)


def test_approach_gain_bad_input():
    rejects(approach([2.0]), "eta_d must be a number")




# --- Exercise 9 --------------------------------------------------------------

def speed_cap(rows, cap):
    """constraint(robot, q): the given rows, plus |qdot_i| <= cap."""
    def constraint(robot, q):
        W, w = rows(robot, q)
        return np.vstack([W, I7, -I7]), np.concatenate([w, cap * np.ones(2 * N)])
    return constraint


def two_walls(robot, q):
    return wall_rows(q, WALLS)


def test_third_wall_accepts_a_wall_that_acts():
    correct, message = third_wall(LEFT_WALL, three_walls)
    assert correct, message
    # The wall matters: without it the arm crosses x = -0.5.
    assert min(frame_distances(q, LEFT_WALL).min() for q in two_wall_run()) < -0.1


def test_third_wall_accepts_what_the_controller_accepts():
    def shuffled_scaled_lists(robot, q):
        W, w = three_walls(robot, q)
        order = np.random.default_rng(5).permutation(len(w))
        factor = np.linspace(0.2, 5, len(w))
        return (W[order] * factor[:, None]).tolist(), (w[order] * factor).tolist()

    def column_in_a_list(robot, q):
        W, w = three_walls(robot, q)
        return [W, w[:, None]]

    for constraint in (shuffled_scaled_lists, column_in_a_list):
        accepts(third_wall(LEFT_WALL, constraint))


def test_third_wall_accepts_rows_that_change_nothing():
    # A repeated row, or a speed cap far beyond what the walls allow at each
    # tested configuration, leaves the feasible set as it is.
    def repeated(robot, q):
        W, w = three_walls(robot, q)
        return np.vstack([W, W[:3]]), np.concatenate([w, w[:3]])
    accepts(third_wall(LEFT_WALL, repeated))
    accepts(third_wall(LEFT_WALL, speed_cap(three_walls, 1e4)))


def test_third_wall_rejects_the_two_wrong_answers_of_the_issue():
    # Issue 15, item 1: the old walls plus |qdot| <= 0.5, and a robot nearly
    # frozen by |qdot| <= 1e-3: the former check said "Correct" to both.
    rejects(third_wall(LEFT_WALL, speed_cap(two_walls, 0.5)),
            "no row of your W is the row of joint frame 6 and your wall")
    rejects(third_wall(LEFT_WALL, speed_cap(three_walls, 1e-3)),
            "forbids joint velocities that the walls allow")


def test_third_wall_rejects_a_constraint_that_ignores_it():
    rejects(third_wall(LEFT_WALL, two_walls), "no row of your W is the row of joint frame 6")


def test_third_wall_names_a_flipped_row_and_a_wrong_bound():
    def flipped(robot, q):
        W, w = three_walls(robot, q)
        W[2::3] *= -1                  # the new wall's rows: every third
        return W, w

    def doubled_bound(robot, q):
        W, w = three_walls(robot, q)
        w[2::3] *= 2
        return W, w
    rejects(third_wall(LEFT_WALL, flipped), "and your wall (row 20) has the wrong sign")
    rejects(third_wall(LEFT_WALL, doubled_bound), "has the right W row but the wrong bound")


def test_third_wall_checks_several_configurations():
    frozen_rows = three_walls(None, two_wall_run()[0])

    def rows_of_q0(robot, q):          # right at q(0) only
        return frozen_rows
    rejects(third_wall(LEFT_WALL, rows_of_q0), "At two_wall_run[1],")


def test_third_wall_cannot_be_changed_by_the_learners_function():
    def meddling(robot, q):
        W, w = three_walls(robot, q)
        q[:] = 0                       # the check's q is not the learner's
        robot.set_reference_frame(1 + 0.5 * E_ * i_)
        return W, w
    accepts(third_wall(LEFT_WALL, meddling))


def test_third_wall_cannot_see_a_row_that_binds_only_between_two_samples():
    # Issue 36, item 5: the statement said that checking all 401
    # configurations finds "a row that acts only between two samples". The
    # cap -qdot_7 <= 100 rad/s is not a wall's row: between samples 29 and 30
    # the three walls allow -qdot_7 up to several hundred rad/s, so the cap
    # restricts qdot there; at every sample they allow less than 100, so no
    # sampled check can see it. The check passes it, and the statement now
    # says that it must.
    import nbformat
    from conftest import LESSON
    from robots.exercises import rows

    cap = -I7[6]
    run = two_wall_run()

    def most_allowed(q):
        return rows.largest_values(cap[None, :], *wall_rows(q, WALLS + (LEFT_WALL,)))[0]
    assert max(most_allowed(q) for q in run) < 100
    between = [most_allowed((1 - s) * run[29] + s * run[30]) for s in np.linspace(0, 1, 11)]
    assert max(between) > 100 and np.argmax(between) not in (0, 10)

    def capped(robot, q):
        W, w = three_walls(robot, q)
        return np.vstack([W, cap]), np.append(w, 100.0)
    accepts(third_wall(LEFT_WALL, capped))
    statement = {cell.get("id"): cell.source for cell in nbformat.read(LESSON, 4).cells}["ex9-statement"]
    statement = " ".join(statement.split())
    assert "only between two samples is not" in statement, statement
    assert "is found too" not in statement


def test_third_wall_rejects_a_flipped_normal():
    flipped = -i_ + 0.5 * E_
    rejects(third_wall(flipped, three_walls), "on the wrong side of your wall")


def test_third_wall_rejects_a_wall_behind_the_base():
    behind = i_ - 0.5 * E_ + E_         # x = 0.5: every joint frame starts at x > 0.5, the base not
    rejects(third_wall(behind, lambda robot, q: wall_rows(q, WALLS + (behind,))),
            "the robot's base is on the wrong side")


def test_third_wall_rejects_a_wall_that_never_acts():
    far = i_ - 3 * E_                 # x = -3: the arm never gets there
    rejects(third_wall(far, lambda robot, q: wall_rows(q, WALLS + (far,))),
            "does not change the motion")


def test_third_wall_rejects_unpadded_rows_and_crashing_code():
    def unpadded(robot, q):
        W, w = three_walls(robot, q)
        return W[:, :3], w
    rejects(third_wall(LEFT_WALL, unpadded), "pad joint-frame Jacobians")

    def crashing(robot, q):
        raise ValueError("oops")
    rejects(third_wall(LEFT_WALL, crashing), "raised ValueError at q(0): oops")
    rejects(third_wall(LEFT_WALL, "f"), "constraint must be a function")


def test_third_wall_bad_returns():
    rejects(third_wall(LEFT_WALL, lambda robot, q: (1, 2, 3)), "it returned a tuple of 3")
    rejects(third_wall(LEFT_WALL, lambda robot, q: np.zeros((21, N))), "it returned a ndarray")
    rejects(third_wall(LEFT_WALL, lambda robot, q: None), "Exercise 9 is not answered yet")
    rejects(third_wall(LEFT_WALL, lambda robot, q: (np.zeros((21, N)), np.zeros((1, 21)))),
            "its w at q(0) has shape (1, 21)")
    rejects(third_wall(j_ + k_, three_walls), "third_wall is not a plane")
    rejects(ex.diagnose_third_wall(LEFT_WALL, three_walls, WALLS, ETA_D, np.zeros(N)),
            "two_wall_run must be the configurations of the two-wall run")


# --- Exercise 10 -------------------------------------------------------------

def test_shaft_keep_out_accepts_the_reference_and_positive_factors():
    # The shaft's line starts on the allowed side, so the row's bound is positive.
    assert np.sqrt(SHAFT_D) > NERVE_SAFE and SHAFT_BOUND_REF > 0
    accepts(keep_out(SHAFT_ROW_REF, SHAFT_BOUND_REF))
    accepts(keep_out((3 * SHAFT_ROW_REF)[None, :].tolist(), np.array([3 * SHAFT_BOUND_REF])))


@pytest.mark.parametrize("W_row, w_entry, expected", [
    (-SHAFT_ROW_REF, -SHAFT_BOUND_REF, "the sign of a safe zone"),
    (SHAFT_ROW_REF, ETA_10 * (SHAFT_D - NERVE_SAFE), "you used d_safe where D_safe"),
    (SHAFT_ROW_REF, ETA_10 * (np.sqrt(SHAFT_D) - NERVE_SAFE), "uses the distance itself"),
    (SHAFT_ROW_REF, -SHAFT_BOUND_REF, "w_entry has the wrong sign"),
    (shaft_line_row(direction=k_)[0], SHAFT_BOUND_REF, "the line along z of the tip frame"),
    (SHAFT_ROW_REF[:5], SHAFT_BOUND_REF, "must hold n = 7 entries"),
    (SHAFT_ROW_REF + 1j, SHAFT_BOUND_REF, "complex"),
])
def test_shaft_keep_out_diagnoses(W_row, w_entry, expected):
    rejects(keep_out(W_row, w_entry), expected, SHAFT_ROW_REF, SHAFT_BOUND_REF)


# --- Right answers at a learner's precision ---------------------------------
# Issue 36, item 3: exercises 7 and 10 compared the row at 1e-6 but the bound
# at 1e-9, after dividing out a factor estimated from the row, so a row of
# central differences (h = 1e-4), a float32 row or one typed to 7 digits
# made a right bound "wrong". Every check is run here on the right answer as
# a learner's numerics give it: each must pass. (Exercise 5 takes letters:
# no precision to lose.)

def _fd_row_7():
    return -central_differences(frame_distance, WALL_Q0)


def _fd_row_10():
    return -central_differences(shaft_squared_distance, SPHERE_Q0)


def _jr():
    return seven_digits(J)


def _third_wall_by_differences(robot, q):
    return wall_rows_by_differences(q, WALLS + (LEFT_WALL,))


def _third_wall_in_float32(robot, q):
    W, w = three_walls(robot, q)
    return in_float32(W), in_float32(w)


def _third_wall_in_seven_digits(robot, q):
    W, w = three_walls(robot, q)
    return seven_digits(W), seven_digits(w)


LEARNER_ANSWERS = {
    "ex1, 7 digits": lambda: qp(seven_digits(H_REF), seven_digits(F_REF)),
    "ex1, float32": lambda: qp(in_float32(H_REF), in_float32(F_REF)),
    "ex1, from J and x_tilde typed to 7 digits": lambda: qp(
        _jr().T @ _jr() + LAM**2 * np.eye(N), ETA * _jr().T @ seven_digits(X_TILDE)),
    "ex2, 7 digits": lambda: jl(W_JL, seven_digits(W_JL_REF)),
    "ex2, float32": lambda: jl(W_JL, in_float32(W_JL_REF)),
    "ex2, the tighter rows in float32": lambda: jl(W_JL_MIN, in_float32(W_JL_MIN_REF)),
    "ex3, 7 digits": lambda: gain(seven_digits(ETA_MAX_REF), seven_digits(GAP_REF)),
    "ex3, float32": lambda: gain(np.float32(ETA_MAX_REF), np.float32(GAP_REF)),
    "ex4, 7 digits": lambda: vfi(W_VFI, seven_digits(W_VFI_REF)),
    "ex4, float32": lambda: vfi(in_float32(W_VFI), in_float32(W_VFI_REF)),
    "ex6, d_pi typed to 7 digits": lambda: ex.diagnose_plane_normals(
        WALL_A, NORMAL_B - 2.828427 * E_),
    "ex6, d_pi in float32": lambda: ex.diagnose_plane_normals(
        WALL_A, NORMAL_B - float(np.float32(2 * np.sqrt(2))) * E_),
    "ex7, central differences": lambda: padded(_fd_row_7(), BOUND_REF),
    "ex7, central differences, a factor 3": lambda: padded(3 * _fd_row_7(), 3 * BOUND_REF),
    "ex7, float32": lambda: padded(in_float32(ROW_REF), in_float32(BOUND_REF)),
    "ex7, 7 digits": lambda: padded(seven_digits(ROW_REF), seven_digits(BOUND_REF)),
    "ex8, 7 digits": lambda: approach(seven_digits(ETA_8)),
    "ex8, float32": lambda: approach(np.float32(ETA_8_DISCRETE)),
    "ex9, rows by central differences": lambda: third_wall(LEFT_WALL, _third_wall_by_differences),
    "ex9, float32": lambda: third_wall(LEFT_WALL, _third_wall_in_float32),
    "ex9, 7 digits": lambda: third_wall(LEFT_WALL, _third_wall_in_seven_digits),
    "ex10, central differences": lambda: keep_out(_fd_row_10(), SHAFT_BOUND_REF),
    "ex10, central differences, a factor 0.5": lambda: keep_out(0.5 * _fd_row_10(),
                                                                 0.5 * SHAFT_BOUND_REF),
    "ex10, float32": lambda: keep_out(in_float32(SHAFT_ROW_REF), in_float32(SHAFT_BOUND_REF)),
    "ex10, 7 digits": lambda: keep_out(seven_digits(SHAFT_ROW_REF), seven_digits(SHAFT_BOUND_REF)),
}


def test_every_check_has_right_answers_at_a_learners_precision():
    numbers = {int(name.split(",")[0][2:]) for name in LEARNER_ANSWERS}
    assert numbers == {e.number for e in ex.exercises(ex.LESSON)} - {5}


def test_the_learners_numerics_are_not_exact():
    # Each form is off the reference in its last digits, or it tests nothing.
    for form, reference in ((_fd_row_7(), ROW_REF), (_fd_row_10(), SHAFT_ROW_REF),
                            (in_float32(ROW_REF), ROW_REF),
                            (seven_digits(SHAFT_ROW_REF), SHAFT_ROW_REF)):
        error = np.abs(np.ravel(form) - np.ravel(reference)).max()
        assert 1e-10 < error < 1e-6, error


@pytest.mark.parametrize("name", sorted(LEARNER_ANSWERS))
def test_a_right_answer_at_a_learners_precision_passes(name):
    accepts(LEARNER_ANSWERS[name]())


# Mistakes made with a learner's numerics still get the message meant for them.
@pytest.mark.parametrize("diagnosis, expected", [
    (lambda: padded(_fd_row_7(), BOUND_REF + ETA_7 * D_SAFE_7), "w_entry leaves out the margin"),
    (lambda: padded(-_fd_row_7(), BOUND_REF), "W_row has the wrong sign"),
    (lambda: padded(in_float32(ROW_REF), in_float32(BOUND_REF / ETA_7)), "lacks the gain eta_d"),
    (lambda: padded(seven_digits(ROW_REF), -seven_digits(BOUND_REF)), "w_entry has the wrong sign"),
    (lambda: keep_out(_fd_row_10(), ETA_10 * (SHAFT_D - NERVE_SAFE)), "you used d_safe where D_safe"),
    (lambda: keep_out(-_fd_row_10(), -SHAFT_BOUND_REF), "the sign of a safe zone"),
    (lambda: keep_out(in_float32(SHAFT_ROW_REF), ETA_10 * (np.sqrt(SHAFT_D) - NERVE_SAFE)),
     "uses the distance itself"),
    (lambda: jl(np.delete(W_JL, 0, 0), seven_digits(np.delete(W_JL_REF, 0))),
     "A row that is loose at this q still counts"),
    (lambda: qp(seven_digits(J.T @ J + LAM * np.eye(N)), seven_digits(F_REF)),
     "You passed lambda where lambda^2 is meant"),
    (lambda: ex.diagnose_plane_normals(WALL_A, -NORMAL_B + 2.828427 * E_),
     "wall_b is the right set of points, but its normal"),
    (lambda: third_wall(LEFT_WALL, lambda robot, q: wall_rows_by_differences(q, WALLS)),
     "no row of your W is the row of joint frame 6 and your wall"),
])
def test_a_mistake_at_a_learners_precision_is_named(diagnosis, expected):
    rejects(diagnosis(), expected, ROW_REF, BOUND_REF, SHAFT_ROW_REF, SHAFT_BOUND_REF)



# --- Other sizes --------------------------------------------------------------
# Exercises 1, 2 and 4 take their sizes from the data (the task's m, the
# robot's n): each check is run at sizes other than the lesson's, where its
# counts ("28 rows", "(14 rows)") must follow the data.

@pytest.mark.parametrize("m, n", [(2, 3), (6, 4), (3, 9)])
def test_qp_objective_at_other_sizes(m, n):
    rng = np.random.default_rng(m * n)
    J_other, error = rng.normal(size=(m, n)), rng.normal(size=m)
    eta, lam = 3.0, 0.4
    H, f = J_other.T @ J_other + lam**2 * np.eye(n), eta * J_other.T @ error
    accepts(ex.diagnose_qp_objective(H, f, J_other, error, eta, lam))
    rejects(ex.diagnose_qp_objective(J_other.T @ J_other + lam * np.eye(n), f, J_other, error,
                                     eta, lam), "You passed lambda where lambda^2 is meant", H, f)
    rejects(ex.diagnose_qp_objective(H, -f, J_other, error, eta, lam), "f has the wrong sign", H, f)
    rejects(ex.diagnose_qp_objective(H, np.append(f, 0.0), J_other, error, eta, lam), f"({n},)")


def joint_limit_data(n):
    """Exercise 2's data for an arm of n joints, with loose rows of both kinds."""
    rng = np.random.default_rng(n)
    q = rng.uniform(-0.2, 0.2, n)
    data = dict(q=q, q_minus=q - rng.uniform(0.3, 1.5, n), q_plus=q + rng.uniform(0.3, 1.5, n),
                eta_jl=2.0, qdot_max=rng.uniform(0.5, 2.5, n), margin=0.05)
    W, w = ex.limits.joint_limit_rows(q, data["q_minus"] + 0.05, data["q_plus"] - 0.05, 2.0,
                                      data["qdot_max"])
    return data, W, w


@pytest.mark.parametrize("n", [2, 3, 10])
def test_joint_limits_at_other_sizes(n):
    data, W, w = joint_limit_data(n)
    W_min, w_min = ex.limits.tighter_rows(W, w)
    correct, message = ex.diagnose_joint_limits(W, w, **data)
    assert correct and f"four blocks ({4 * n} rows)" in message, message
    correct, message = ex.diagnose_joint_limits(W_min, w_min, **data)
    assert correct and f"joint by joint ({2 * n} rows)" in message, message
    # A loose row left out beside another loose row of its kind (position or
    # velocity) that stays: what pruning at this q looks like.
    loose = [i for i in range(4 * n) if w[i] > w_min[(i // n) % 2 * n + i % n]]
    kinds = [[i for i in loose if i // (2 * n) == kind] for kind in (0, 1)]
    dropped = next(rows for rows in kinds if len(rows) > 1)[0]
    rejects(ex.diagnose_joint_limits(np.delete(W, dropped, 0), np.delete(w, dropped), **data),
            "A row that is loose at this q still counts", w)
    rejects(ex.diagnose_joint_limits(W[:2 * n], w[:2 * n], **data),
            f"W has {2 * n} rows: the joint-position part, right", w)


@pytest.mark.parametrize("n", [3, 12])
def test_vfi_rows_at_other_sizes(n):
    rng = np.random.default_rng(n)
    J_o, J_a = rng.normal(size=(1, n)), rng.normal(size=(1, n))
    data = dict(D_obstacle=2.0, J_obstacle=J_o, d_obstacle=0.5, D_anchor=1.0, J_anchor=J_a,
                d_anchor=1.5, eta_d=2.0)
    W, w = np.vstack([-J_o, J_a]), np.array([2.0 * (2.0 - 0.25), 2.0 * (2.25 - 1.0)])
    accepts(ex.diagnose_vfi_rows(W, w, **data))
    accepts(ex.diagnose_vfi_rows(W[::-1], w[::-1], **data))
    rejects(ex.diagnose_vfi_rows(np.vstack([-J_o, -J_a]), w, **data),
            "Row 1 of W has the wrong sign: a keep-in zone", W, w)
    rejects(ex.diagnose_vfi_rows(W.T, w, **data), f"2 x {n}")
