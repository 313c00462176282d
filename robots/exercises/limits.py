"""Exercises 2 and 3 of the lesson: joint limits as linear inequalities,
and the discrete-time condition tau eta <= 1 (section 5)."""
import numpy as np

from robots.exercises import rows
from robots.exercises.feedback import (CORRECT, NOT_YET, BadInput, answered, array, close,
                                       first_difference, number, verdict)
from robots.exercises.registry import LESSON, exercise


def joint_limit_rows(q, q_minus, q_plus, eta_jl, qdot_max):
    """The 4n rows of exercise 2 in the statement's order: position lower,
    position upper, velocity lower, velocity upper."""
    identity = np.eye(len(q))
    W = np.vstack([-identity, identity, -identity, identity])
    w = np.concatenate([-eta_jl * (q_minus - q), eta_jl * (q_plus - q), qdot_max, qdot_max])
    return W, w


def tighter_rows(W_ref, w_ref):
    """The 2n rows [-I; I] with, joint by joint, the tighter of the position
    and the velocity bound: the same feasible set as the 4n rows."""
    n = W_ref.shape[1]
    return W_ref[:2 * n], np.concatenate([np.minimum(w_ref[:n], w_ref[2 * n:3 * n]),
                                          np.minimum(w_ref[n:2 * n], w_ref[3 * n:])])


BLOCKS = ("position, lower", "position, upper", "velocity, lower", "velocity, upper")


def _block_names(n, in_order):
    """How a message names the four blocks: by their rows when the answer
    has the statement's order, else by what they bound."""
    if in_order:
        return [f"rows {b * n}-{(b + 1) * n - 1} ({BLOCKS[b]})" for b in range(4)]
    return [f"the rows of the {BLOCKS[b].split(', ')[1]} {BLOCKS[b].split(', ')[0]} limits"
            for b in range(4)]


def _tighter_form(W, w, W_min, w_min, W_ref, w_ref):
    """How the answer stands to the form that takes the tighter bound, joint
    by joint: (accepted, whole, partial). It is accepted when it holds every
    one of the 2n tighter rows, and beside them only rows of the four blocks:
    of each kind (the position rows, the velocity rows), all of them or none
    of those that are not tighter rows themselves (the kind's two blocks,
    read as a formula, or none). whole lists those kinds ("position",
    "velocity"); partial the kinds of which some rows are there and others,
    loose here, are not: (kind, its missing rows).
    Rows are compared up to a positive factor; repeats change nothing."""
    n = W.shape[1]
    Wn, wn = rows.normalized(W, w)
    Wt, wt = rows.normalized(W_min, w_min)
    Wr, wr = rows.normalized(W_ref, w_ref)
    in_tighter = rows.equal_rows(Wn, wn, Wt, wt)        # (tighter row, answer row)
    in_blocks = rows.equal_rows(Wn, wn, Wr, wr)         # (block row, answer row)
    known = in_tighter.any(axis=0) | in_blocks.any(axis=0)   # a tighter or a block row
    if not in_tighter.any(axis=1).all() or not known.all():
        return False, [], []
    # A block row that is also a tighter row is there in every such answer;
    # what tells a whole block from a partial one is its looser rows.
    looser = ~rows.equal_rows(Wr, wr, Wt, wt).any(axis=0)
    present = in_blocks.any(axis=1)
    whole, partial = [], []
    for kind, blocks in (("position", (0, 1)), ("velocity", (2, 3))):
        rows_of = np.arange(blocks[0] * n, (blocks[1] + 1) * n)
        loose = rows_of[looser[rows_of]]
        there = loose[present[loose]]
        if loose.size and there.size == loose.size:
            whole.append(kind)
        elif there.size:
            partial.append((kind, [int(r) for r in loose if not present[r]]))
    return not partial, whole, partial


def _limit_name(row, n):
    """Row `row` of the statement's four blocks, in words."""
    kind, side = BLOCKS[row // n].split(", ")
    return f"the {side} {kind} limit of joint {row % n + 1}"


@exercise(LESSON, 2)
def diagnose_joint_limits(W, w, q, q_minus, q_plus, eta_jl, qdot_max, margin=0.0):
    """W qdot <= w keeping q_minus + margin <= q <= q_plus - margin (through
    the gain eta_jl) and |qdot_i| <= qdot_max_i. The statement asks for the
    four blocks of n rows (position lower, position upper, velocity lower,
    velocity upper); the check accepts those rows in any order, with a
    positive factor on a row, repeated, and beside rows that they imply; or
    the 2n rows that keep the tighter bound of each joint, alone or beside
    all the position rows or all the velocity rows (also a formula right at
    every q). Rows of the blocks left
    out because they are loose at this q are not accepted: at another q
    they bind."""
    answered(W, w)
    q = array(q, "q")
    n = len(q)
    q_minus, q_plus = array(q_minus, "q_minus", (n,)), array(q_plus, "q_plus", (n,))
    qdot_max = array(qdot_max, "qdot_max", (n,))
    eta_jl, margin = number(eta_jl, "eta_jl"), number(margin, "margin")
    W_ref, w_ref = joint_limit_rows(q, q_minus + margin, q_plus - margin, eta_jl, qdot_max)

    if array(W, "W").shape == (n, 4 * n):
        raise BadInput("W is transposed: it has one row per constraint and one column "
                       f"per joint, {4 * n} x {n}.")
    W, w = rows.read(W, w, n)
    comparison = rows.compare(W, w, W_ref, w_ref)
    if comparison.same:
        return True, (CORRECT + f" Your rows hold the four blocks ({4 * n} rows), and nothing "
                      "that changes their feasible set: every joint stays within its position "
                      "limits, margin included, and its velocity limits.")
    W_min, w_min = tighter_rows(W_ref, w_ref)
    accepted, whole, partial = _tighter_form(W, w, W_min, w_min, W_ref, w_ref)
    if accepted:
        beside = "" if not whole else ", beside all the " + " and all the ".join(
            f"{kind} rows" for kind in whole)
        return True, (CORRECT + f" Your rows take the tighter of the two bounds joint by "
                      f"joint ({2 * n} rows){beside}: a formula with the same feasible set "
                      f"as the four blocks the exercise asks for ({4 * n} rows) at every q, "
                      "which needs no minimum.")
    if partial:
        block, missing = partial[0]
        names = ", ".join(_limit_name(row, n) for row in missing)
        return False, (NOT_YET + f" Your rows allow what the four blocks allow at this q, but "
                       f"rows of the four blocks are missing: {names}. A row that is loose at "
                       "this q still counts: the rows are formulas, rebuilt at every q, and "
                       "at another q a missing row is the tighter bound. Give every row of "
                       f"the four blocks ({4 * n} rows), or the {2 * n} rows of the tighter "
                       "bounds, alone or beside all the position rows or all the velocity "
                       "rows.")
    if not comparison.missing:          # every row, and more
        return False, (NOT_YET + " Your W and w hold every row of the four blocks, but "
                       f"row {comparison.restricting[0]} forbids velocities that the joint "
                       "limits allow: remove it.")
    if W.shape[0] == 2 * n and rows.align(W, w, W_ref[:2 * n], w_ref[:2 * n]) is not None:
        # Rows of the position kind only: judge them as the position blocks.
        stacked_ok, stacked = diagnose_joint_limits(
            np.vstack([W, W_ref[2 * n:]]), np.concatenate([w, w_ref[2 * n:]]),
            q, q_minus, q_plus, eta_jl, qdot_max, margin)
        if stacked_ok:
            return False, (NOT_YET + f" W has {2 * n} rows: the joint-position part, "
                           f"right. Stack the {2 * n} joint-velocity rows below it, "
                           f"{4 * n} rows in all.")
        return False, (NOT_YET + f" W has {2 * n} rows, the joint-position part only (the "
                       f"{2 * n} joint-velocity rows are missing), and they are not right "
                       "either: " + stacked[len(NOT_YET) + 1:])
    if W.shape[0] != 4 * n:
        return False, (NOT_YET + f" W has {W.shape[0]} rows; the exercise has {4 * n}, one "
                       f"per inequality: {n} for each of the four blocks (position lower "
                       "and upper, velocity lower and upper).")

    aligned = None if close(W, -W_ref) else rows.align(W, w, W_ref, w_ref)
    if aligned is None:                 # W is wrong: judge the rows as given
        order = list(range(4 * n))
    else:                               # W is right: judge the bounds, row by row
        W, w, order = aligned
    names = _block_names(n, order == list(range(4 * n)))
    problems = []
    if not close(W, W_ref):
        flipped = [b for b in range(4) if close(W[b * n:(b + 1) * n], -W_ref[b * n:(b + 1) * n])]
        if flipped == [0, 1, 2, 3]:
            problems.append("Every block of W has the opposite sign: either the blocks are "
                            "in the wrong order (lower limit first, then upper, for "
                            "positions and again for velocities) or the signs are swapped.")
        elif flipped:
            problems.append(f"W has the wrong sign in {names[flipped[0]]}: a lower bound "
                            "a <= qdot becomes -qdot <= -a, so its block is -I; an upper "
                            "bound qdot <= b keeps +I.")
        else:
            row = first_difference(W, W_ref)[0]
            problems.append(f"W[{row}] is the first wrong row: each block is -I or +I, "
                            "up to a positive factor.")
    if not close(w, w_ref) and not problems:
        lower, upper = slice(0, n), slice(n, 2 * n)
        vlower, vupper = slice(2 * n, 3 * n), slice(3 * n, 4 * n)
        q_minus, q_plus = q_minus + margin, q_plus - margin     # the limits to keep
        if margin != 0 and (close(w[lower], -eta_jl * (q_minus - margin - q))
                            or close(w[upper], eta_jl * (q_plus + margin - q))):
            problems.append("The position rows of w use the joint limits themselves: the "
                            "exercise keeps each joint a margin inside them, between "
                            "q_minus + margin and q_plus - margin.")
        elif margin != 0 and (close(w[lower], -eta_jl * (q_minus - q) + margin)
                              or close(w[upper], eta_jl * (q_plus - q) + margin)):
            problems.append("The margin is added to the velocity bound, not to the limit: "
                            "shift the limits by the margin first, then multiply the gaps "
                            "by eta_jl.")
        elif close(w[lower], eta_jl * (q_minus - q)):
            problems.append(f"w has the wrong sign in {names[0]}: multiplying "
                            "eta_jl (q_minus - q) <= qdot by -1 flips the bound too.")
        elif close(w[lower], -eta_jl * (q_plus - q)) and close(w[upper], eta_jl * (q_minus - q)):
            problems.append("w uses q_plus in the lower block and q_minus in the upper one: "
                            "swap them.")
        elif eta_jl != 1 and (close(w[lower], -(q_minus - q)) or close(w[upper], q_plus - q)):
            problems.append("The position rows of w lack the gain eta_jl.")
        elif close(w[lower], w_ref[lower]) and not close(w[upper], w_ref[upper]):
            problems.append(f"w is wrong in {names[1]}: the largest velocity towards the "
                            "upper limit is eta_jl times the gap that is left to it.")
        elif not close(w[:2 * n], w_ref[:2 * n]):
            index = first_difference(w[:2 * n], w_ref[:2 * n])[0]
            problems.append(f"w[{order[index]}] is the first wrong position entry: the "
                            "bounds depend on the gap between q and its limit.")
        elif close(w[vlower], -qdot_max):
            problems.append(f"w has the wrong sign in {names[2]}: -qdot <= -qdot_max would "
                            "forbid even qdot = 0. The lower bound -qdot_max <= qdot "
                            "becomes -qdot <= qdot_max.")
        elif eta_jl != 1 and (close(w[vlower], eta_jl * qdot_max)
                              or close(w[vupper], eta_jl * qdot_max)):
            problems.append("The velocity rows of w carry the gain eta_jl: a velocity limit "
                            "bounds qdot itself, with no gain.")
        elif close(w[vlower], qdot_max - q) or close(w[vupper], qdot_max - q) \
                or close(w[vupper], qdot_max + q):
            problems.append("The velocity rows of w depend on q: a velocity limit is the "
                            "same at every configuration.")
        else:
            index = 2 * n + first_difference(w[2 * n:], w_ref[2 * n:])[0]
            problems.append(f"w[{order[index]}] is the first wrong velocity entry: each row "
                            "bounds one joint's velocity by its limit.")
    if not problems:        # the rows match within the diagnosis' tolerance only
        problems.append("Your rows are nearly those of the four blocks, but not within the "
                        "check's tolerance: compute them from the given values, unrounded.")
    return verdict(problems, "")


@exercise(LESSON, 3)
def diagnose_discrete_gain(eta_max, next_gap, tau, eta_jl, gap):
    """eta_max: the largest eta_jl that keeps a joint within its limit with
    the sampling time tau. next_gap: the gap to the limit one step later,
    for a joint at `gap` from its limit moving towards it at the largest
    speed allowed by the gain eta_jl."""
    answered(eta_max, next_gap)
    tau, eta_jl, gap = number(tau, "tau"), number(eta_jl, "eta_jl"), number(gap, "gap")
    eta_max = number(eta_max, "eta_max")
    next_gap = number(next_gap, "next_gap")
    eta_ref = 1 / tau
    gap_ref = (1 - tau * eta_jl) * gap

    problems = []
    if not close(eta_max, eta_ref):
        if close(eta_max, tau):
            problems.append("eta_max: you gave tau itself. The condition tau eta_jl <= 1 "
                            "is a bound on the gain: solve it for eta_jl.")
        elif close(eta_max, 2 / tau):
            problems.append("eta_max: that is where |1 - tau eta_jl| <= 1 ends, the bound "
                            "for the gap not to grow. The gap already turns negative, "
                            "the limit crossed, for 1 - tau eta_jl < 0.")
        elif eta_max <= 0:
            problems.append("eta_max must be positive: it is a gain.")
        elif eta_max > eta_ref:
            problems.append("eta_max is too large: with it, the factor 1 - tau eta_jl of "
                            "section 5 is negative and a joint pressing on its limit "
                            "crosses it in one step.")
        else:
            problems.append("eta_max is safe but not the largest: a somewhat larger gain "
                            "still keeps 1 - tau eta_jl >= 0.")
    if not close(next_gap, gap_ref):
        if close(next_gap, -gap_ref):
            problems.append("next_gap has the wrong sign. With tau eta_jl > 1 the factor "
                            "1 - tau eta_jl is negative: the joint overshoots its limit.")
        elif close(next_gap, (1 - tau * eta_jl) ** 2 * gap):
            problems.append("next_gap: that is two steps. One step multiplies the gap by "
                            "1 - tau eta_jl once.")
        elif close(next_gap, (1 - tau * eta_jl)):
            problems.append("next_gap: the factor 1 - tau eta_jl multiplies the gap; you "
                            "gave the factor alone.")
        elif close(next_gap, gap - tau * eta_jl):
            problems.append("next_gap: the step is tau u with u = eta_jl times the gap, "
                            "not eta_jl alone.")
        else:
            problems.append("next_gap: use gap_{k+1} = gap_k - tau u_k with the largest "
                            "allowed u_k (section 5).")
    return verdict(problems, "Gains up to eta_max keep the limit; the larger gain "
                   "makes the joint cross its limit in a single step.")


