"""Linear constraints W qdot <= w as the checks compare them.

Two constraints are the same answer when they have the same rows up to the
order of the rows and a positive factor on each row (a row a x <= b and
c a x <= c b, c > 0, are the same half-space), and when every further row
changes nothing: it holds wherever the other rows hold. So the comparison
is row by row, and a row that matches no reference row is tested against
the feasible set of the reference rows (:func:`restricts`).

The controller's ``set_inequality_constraint(W, w)`` accepts W as an array
or a nested list, of ints or floats, and w as a 1-D array or a column: so
does :func:`read`.
"""
from dataclasses import dataclass, field

import numpy as np

from robots.exercises.feedback import TOLERANCE, BadInput, array, close

# Rows, normalized to unit W rows, whose bounds differ by less than this
# (relative to 1 + |bound|) are the same row.
ROW_TOLERANCE = 1e-6
# An extra row cuts the feasible set when some feasible point violates it by
# more than this (rows normalized, in the units of w): far above the linear
# program's round-off (about 1e-12 here), far below any mistake worth a
# message.
CUT_TOLERANCE = 1e-7
# More rows than this is not a constraint of any exercise of the lesson (the
# largest has 28); each unexpected row costs a linear program, so a larger W
# gets a message before any is solved.
MAX_ROWS = 100


def read(W, w, n, W_name="W", w_name="w"):
    """(W, w) as float arrays of shapes (p, n) and (p,), from anything the
    controller accepts; BadInput naming the shape otherwise."""
    W = array(W, W_name)
    if W.ndim != 2:
        raise BadInput(f"{W_name} must be a matrix, one row per inequality and n = {n} "
                       f"columns; yours has shape {W.shape}.")
    if W.shape[1] != n:
        raise BadInput(f"{W_name} has shape {W.shape}: each row must have n = {n} entries, "
                       f"one per joint.")
    if W.shape[0] > MAX_ROWS:
        raise BadInput(f"{W_name} has {W.shape[0]} rows; a constraint of this exercise has "
                       f"a few dozen at most, and the check reads up to {MAX_ROWS}.")
    w = array(w, w_name)
    if w.shape == (W.shape[0], 1):
        w = w[:, 0]
    if w.shape != (W.shape[0],):
        raise BadInput(f"{w_name} has shape {w.shape}; it must hold one bound per row of "
                       f"{W_name}: shape ({W.shape[0]},) or the column ({W.shape[0]}, 1).")
    return W, w


def normalized(W, w):
    """Each row scaled by a positive factor to a unit W row (a zero W row:
    to a bound of -1, 0 or +1). Same half-spaces, comparable numbers."""
    norms = np.linalg.norm(W, axis=1)
    scale = np.where(norms > 0, norms, np.maximum(np.abs(w), 1e-300))
    return W / scale[:, None], w / scale


def same_row(a, b, a_ref, b_ref):
    """(a, b) is a positive multiple of (a_ref, b_ref); both normalized."""
    return close(a, a_ref) and abs(b - b_ref) <= ROW_TOLERANCE * (1 + abs(b_ref))


def equal_rows(W, w, W_ref, w_ref):
    """The boolean matrix (reference row j, answer row i): same_row for
    every pair at once (inputs normalized). One comparison in numpy instead
    of one call per pair: exercise 9 compares 21 rows and more at each of
    401 configurations."""
    W, w, W_ref, w_ref = (np.asarray(x, float) for x in (W, w, W_ref, w_ref))
    same_W = np.all(np.abs(W[None, :, :] - W_ref[:, None, :])
                    <= TOLERANCE + 1e-6 * np.abs(W_ref[:, None, :]), axis=2)
    same_w = np.abs(w[None, :] - w_ref[:, None]) <= ROW_TOLERANCE * (1 + np.abs(w_ref[:, None]))
    return same_W & same_w


def match(W, w, W_ref, w_ref):
    """For each reference row, the index of a row of (W, w) equal to it up
    to a positive factor (the first such row), or None. Inputs are
    normalized; one answer row may match several equal reference rows (a
    repeated row changes nothing)."""
    equal = equal_rows(W, w, W_ref, w_ref)
    return [int(np.argmax(row)) if row.any() else None for row in equal]


def restricts(a, b, W, w):
    """Whether the row a x <= b changes the feasible set of W x <= w: True
    when some x with W x <= w has a x > b (by more than CUT_TOLERANCE).
    :raises ValueError: when W x <= w holds for no x at all."""
    return bool(restricting_rows(np.atleast_2d(a), np.atleast_1d(b), W, w)[0])


def restricting_rows(A, b, W, w):
    """For each row A[i] x <= b[i], whether it changes the feasible set of
    W x <= w: some x with W x <= w has A[i] x > b[i] (by more than
    CUT_TOLERANCE). The slab bound proves most rows harmless without a
    linear program; the others are decided by the linear programs
    max A[i] x subject to W x <= w, all of them solved at once (see
    largest_values), which SciPy's HiGHS solves exactly, unbounded maxima
    included. (SciPy is imported only when a linear program is needed.)
    :raises ValueError: when W x <= w holds for no x at all (found only
        when a linear program is solved).
    """
    A, b = np.asarray(A, float).reshape(len(b), -1), np.asarray(b, float)
    limit = b + CUT_TOLERANCE * (1 + np.abs(b))
    found = np.zeros(len(b), dtype=bool)
    unproven = np.flatnonzero(slab_bounds(A, W, w) > limit)
    if unproven.size:
        found[unproven] = largest_values(A[unproven], W, w) > limit[unproven]
    return found


def largest_values(A, W, w):
    """max A[i] x subject to W x <= w, for every row of A (inf when
    unbounded), as one linear program: the variables x_1 ... x_k, one copy
    of x per row, each under its own copy of the rows. The copies share
    nothing, so an optimum of the sum of A[i] x_i is an optimum of each;
    one call of HiGHS instead of k. If one of them is unbounded the sum is
    too, and each is then solved alone (as when HiGHS cannot decide the
    large program).
    :raises ValueError: when W x <= w holds for no x at all."""
    from scipy.optimize import linprog
    from scipy.sparse import block_diag

    k, n = A.shape
    W, w = np.asarray(W, float), np.asarray(w, float)
    result = linprog(-A.reshape(-1), A_ub=block_diag([W] * k, format="csr"),
                     b_ub=np.tile(w, k), bounds=(None, None), method="highs")
    if result.status == 0:
        return np.sum(A * result.x.reshape(k, n), axis=1)
    if result.status == 2:
        raise ValueError("the rows W x <= w hold for no x")
    if k > 1:                        # some copy unbounded, or HiGHS unsure: each alone
        return np.concatenate([largest_values(A[i:i + 1], W, w) for i in range(k)])
    if result.status == 3:           # unbounded: A x grows without end
        return np.array([np.inf])
    raise RuntimeError(f"the linear program failed: {result.message}")


def slab_bound(a, W, w):
    """slab_bounds for the one row a."""
    return float(slab_bounds(np.atleast_2d(a), W, w)[0])


def slab_bounds(A, W, w):
    """For each row A[i], an upper bound of A[i] x over W x <= w, found
    without a linear program, or inf. Rows come in opposite pairs (a joint's
    lower and upper limit, a frame between two parallel walls): each pair
    bounds one direction c x from both sides, a slab. When n such directions
    are independent, the slabs hold a parallelepiped that contains the
    feasible set, and the largest A[i] x over it is a sum over its
    directions. It is exact for a box (exercise 2) and proves most rows
    harmless in a few microseconds; where it is not enough (nearly parallel
    directions), restricting_rows solves the linear programs. The slabs are
    found once for all the rows of A."""
    A = np.asarray(A, float)
    Wn, wn = normalized(W, w)
    n = Wn.shape[1]
    opposite = np.abs(Wn @ Wn.T + 1) < 1e-9          # row i = -row j
    directions, lower, upper = [], [], []
    for i, j in zip(*np.nonzero(np.triu(opposite))):
        candidate = directions + [Wn[i]]
        if np.linalg.matrix_rank(np.array(candidate), tol=1e-6) == len(candidate):
            directions.append(Wn[i])
            upper.append(wn[i])                       # Wn[i] x <= wn[i]
            lower.append(-wn[j])                      # -Wn[i] x <= wn[j]
        if len(directions) == n:
            break
    if len(directions) < n:
        return np.full(len(A), np.inf)
    C = np.array(directions)
    with np.errstate(all="ignore"):
        c = np.linalg.solve(C.T, A.T).T               # A[i] x = c[i] . (C x)
        bounds = np.sum(np.maximum(c * np.array(lower), c * np.array(upper)), axis=1)
    # Too ill-conditioned to trust: no bound.
    return np.where(np.isfinite(bounds) & (np.abs(c).max(axis=1) <= 1e8), bounds, np.inf)


@dataclass
class Comparison:
    """How an answer's rows relate to the reference rows."""
    #: for each reference row, the answer row equal to it (None: missing).
    matched: list
    #: indices of answer rows that equal no reference row.
    extra: list = field(default_factory=list)
    #: the extra rows that cut off part of the reference's feasible set.
    restricting: list = field(default_factory=list)
    #: the missing reference rows that the answer's rows do not imply.
    loosening: list = field(default_factory=list)

    @property
    def missing(self):
        return [j for j, i in enumerate(self.matched) if i is None]

    @property
    def same(self):
        """The same rows up to order and positive factors, and nothing that
        changes the feasible set."""
        return not self.missing and not self.restricting


def same_rows(W, w, W_ref, w_ref):
    """Every reference row is a row of the answer and every answer row a
    reference row, each up to a positive factor (repeats allowed)."""
    Wn, wn = normalized(W, w)
    Wr, wr = normalized(W_ref, w_ref)
    return None not in match(Wn, wn, Wr, wr) and None not in match(Wr, wr, Wn, wn)


def compare(W, w, W_ref, w_ref):
    """Compare an answer (W, w) with the reference (both already read).

    :raises ValueError: when the reference's rows hold no point (qdot = 0
        is one wherever the robot is on the allowed side of every row)."""
    Wn, wn = normalized(W, w)
    Wr, wr = normalized(W_ref, w_ref)
    equal = equal_rows(Wn, wn, Wr, wr)              # (reference row, answer row)
    matched = [int(np.argmax(row)) if row.any() else None for row in equal]
    extra = np.flatnonzero(~equal.any(axis=0)).tolist()
    restricting = np.array(extra)[restricting_rows(Wn[extra], wn[extra], Wr, wr)].tolist() \
        if extra else []
    loosening = []
    if not restricting:          # else the feasible sets differ already
        missing = [j for j, i in enumerate(matched) if i is None]
        try:
            loosening = np.array(missing)[restricting_rows(Wr[missing], wr[missing], Wn, wn)] \
                .tolist() if missing else []
        except ValueError:       # the answer's rows hold no point at all
            loosening = missing
    return Comparison(matched, extra, restricting, loosening)


def align(W, w, W_ref, w_ref):
    """The answer's rows put in the reference's order and scaled back to the
    reference's row norms, when each of its W rows is a positive multiple of
    one reference W row, one to one: (W_aligned, w_aligned, order), with
    order[j] the answer row placed at position j; else None.

    This lets a check say which bound is wrong in the reference's terms,
    whatever order the learner chose. Among rows with the same direction,
    those whose bounds are right are paired first, the others in the order
    given.
    """
    if W.shape != W_ref.shape:
        return None
    Wn, wn = normalized(W, w)
    Wr, wr = normalized(W_ref, w_ref)
    order = [None] * len(Wr)
    free = list(range(len(Wn)))
    for exact in (True, False):
        for j in range(len(Wr)):
            if order[j] is not None:
                continue
            i = next((i for i in free if close(Wn[i], Wr[j])
                      and (not exact or same_row(Wn[i], wn[i], Wr[j], wr[j]))), None)
            if i is not None:
                order[j] = i
                free.remove(i)
    if None in order:
        return None
    scale = np.linalg.norm(W_ref, axis=1) / np.maximum(np.linalg.norm(W[order], axis=1), 1e-300)
    return W[order] * scale[:, None], w[order] * scale, order
