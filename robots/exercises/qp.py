"""Exercise 1 of the lesson: the QP that DQ_ClassicQPController builds
(section 4)."""
import numpy as np

from robots.exercises.feedback import (BadInput, answered, array, close, first_difference,
                                       index_text, number, parallel, verdict)
from robots.exercises.registry import LESSON, exercise


@exercise(LESSON, 1)
def diagnose_qp_objective(H, f, J, x_tilde, eta, damping_factor):
    """H and f that DQ_ClassicQPController hands its solver for the task
    Jacobian J, the task error x_tilde, the gain eta and the damping factor
    lambda (set_damping receives lambda**2): H = J^T J + lambda^2 I and
    f = eta J^T x_tilde, the objective F/2 of section 4. Arrays or nested
    lists, ints or floats; f 1-D or an n x 1 column."""
    answered(H, f)
    J = array(J, "J")
    if J.ndim != 2:
        raise BadInput(f"J must be a matrix (m x n); yours has shape {J.shape}.")
    m, n = J.shape
    x_tilde = array(x_tilde, "x_tilde", (m,), "It is the task error, one entry per row of J.")
    eta, lam = number(eta, "eta"), number(damping_factor, "damping_factor")
    H_ref = J.T @ J + lam**2 * np.eye(n)
    f_ref = eta * J.T @ x_tilde

    H = array(H, "H")
    if H.shape == (m, m) and m != n:
        raise BadInput(f"H is {m} x {m}, the size of J J^T. The decision variable is "
                       f"qdot, with n = {n} entries, so H is n x n: it is built from J^T J.")
    H = array(H, "H", (n, n), "H multiplies qdot on both sides: one row and one column per joint.")
    f = array(f, "f")
    if f.shape == (m,) and m != n:
        raise BadInput(f"f has {m} entries, one per task coordinate. It multiplies qdot, "
                       f"so it has n = {n} entries: transpose J in J^T x_tilde.")
    if f.shape == (n, 1):              # a column is the same vector
        f = f[:, 0]
    if f.shape == (1, n):
        raise BadInput(f"f has shape (1, {n}), a row; give it as a 1-D array of {n} "
                       f"entries (for example J.T @ x_tilde) or as a ({n}, 1) column.")
    f = array(f, "f", (n,), f"One entry per joint: a 1-D array or a ({n}, 1) column.")

    problems = []
    if not close(H, H_ref):
        if close(H, 2 * H_ref):
            problems.append(
                "H is twice what the controller builds: 2(J^T J + ...) is the Hessian of F "
                "itself. The controller hands the solver F/2 (section 4, Checking it with DQ Robotics): the same "
                "minimizer, without the factor 2.")
        elif lam**2 != lam and close(H, J.T @ J + lam * np.eye(n)):
            problems.append(
                "You passed lambda where lambda^2 is meant: the damping term of the objective "
                "is lambda^2 ||qdot||^2, which is also why set_damping takes lambda**2.")
        elif close(H, J.T @ J):
            problems.append("H has no damping term: the objective's lambda^2 ||qdot||^2 "
                            "adds lambda^2 to every diagonal entry of H.")
        elif lam != 1 and close(H, J.T @ J + np.eye(n)):
            problems.append("H uses the lesson's damping (lambda = 1), not this exercise's.")
        elif not np.allclose(H, H.T):
            problems.append("H is not symmetric; a Hessian always is. Build it from J^T J.")
        else:
            index = first_difference(H, H_ref)
            problems.append(f"H{index_text(index)} is the first wrong entry: compare with "
                            f"the quadratic term of F/2 in section 4.")
    if not close(f, f_ref):
        if close(f, -f_ref):
            problems.append(
                "f has the wrong sign. DQ Robotics' task error is task variable minus "
                "reference, x_tilde = vec4(t - t_d), and the objective has +2 eta x_tilde^T J "
                "qdot, whose F/2 gives f.")
        elif close(f, 2 * f_ref):
            problems.append("f is twice what the controller builds: the linear term of F/2, "
                            "not of F (the same factor 2 as in H).")
        elif eta != 1 and close(f, J.T @ x_tilde):
            problems.append("f lacks the gain: the error term is ||J qdot + eta x_tilde||^2, "
                            "so eta multiplies J^T x_tilde.")
        elif eta != 10 and close(f, 10 * J.T @ x_tilde):
            problems.append("f uses the lesson's gain (eta = 10), not this exercise's.")
        elif parallel(f, f_ref):
            problems.append("f points the right way but is scaled wrongly: check the "
                            "factor in front of J^T x_tilde.")
        else:
            index = first_difference(f, f_ref)
            problems.append(f"f{index_text(index)} is the first wrong entry: f is the "
                            f"coefficient of qdot in the linear term of F/2.")
    return verdict(problems, "H and f are what DQ_ClassicQPController builds "
                   "(compute_objective_function_symmetric_matrix and "
                   "compute_objective_function_linear_component confirm it).")
