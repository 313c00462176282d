"""When two sets of constraint rows are the same VFI, and, when they are not,
which natural mistake tells them apart.

Rows ``W qdot <= w`` describe the same set of velocities when they differ
only in order and by a positive factor per row (a row scaled to unit length
is the same row); a row ``0 qdot <= w`` with ``w >= 0`` allows everything
and is left out. Everything else is a difference, and this module names it:
a row missing, a row that is none of the VFI rows, or (the useful part) a
row that is one of the VFI's rows with a natural mistake in it: ``W`` or
``w`` with its sign flipped, eta_d missing or squared, a margin on d_safe,
the VFI on the distance instead of its square... The mistakes that need
the grader's kinematics (a row for the flange instead of the tip, for the
homework's own cube instead of the planes given) come in as ``hypotheses``,
rows the caller computed for that mistake.

Plain numpy and the numbers of ``homework_tolerances``; nothing here knows
how a VFI row is computed (the rows compared are the caller's), so the
students' self-check carries this module as it is.
"""
import numpy as np


class Rows:
    """Rows (W, w), checked: W is (rows, 6), w one entry per row, all finite."""

    def __init__(self, W, w):
        self.W, self.w = W, w

    @classmethod
    def read(cls, W, w, columns=6):
        """``Rows`` from what a submission gave, or a ValueError saying what
        is wrong with it."""
        try:
            W = np.asarray(W, dtype=float)
            w = np.asarray(w, dtype=float).ravel()
        except (TypeError, ValueError, OverflowError, RecursionError):
            raise ValueError("W or w is not an array of numbers") from None
        if W.size == 0 and w.size == 0:
            return cls(np.zeros((0, columns)), np.zeros(0))
        if W.ndim == 1:
            W = W[None, :]
        if W.ndim != 2 or W.shape[1] != columns or len(w) != len(W):
            raise ValueError(f"W has shape {W.shape} and w {len(w)} entries: W must be "
                             f"(rows, {columns}) and w hold one entry per row")
        bad = ~np.isfinite(np.column_stack([W, w]))
        if bad.any():
            raise ValueError(f"W or w holds NaN or infinite values ({int(bad.sum())} "
                             f"of {bad.size})")
        return cls(W, w)

    def __len__(self):
        return len(self.W)

    def unit(self):
        """Each row (W_i, w_i) scaled to unit length."""
        rows = np.column_stack([self.W, self.w])
        return rows / np.linalg.norm(rows, axis=1, keepdims=True)


def _matches(theirs, row, tolerance):
    """Indices of the unit rows ``theirs`` within ``tolerance`` of ``row``."""
    if not len(theirs):
        return np.zeros(0, dtype=int)
    return np.flatnonzero(np.abs(theirs - row).max(axis=1) <= tolerance)


def _unit(W, w):
    row = np.r_[np.ravel(W), w]
    norm = np.linalg.norm(row)
    return row / norm if norm > 0 else row


def _bound_mistakes(kind, W, w, eta, radius):
    """The natural mistakes of one VFI row's bound, as rows: (words, W, w)."""
    found = [
        ("W has its sign flipped (W = +J_d where the VFI has -J_d, or the other way "
         "round: the row then pushes the distance the wrong way)", -W, w),
        ("w has its sign flipped (the bound must be +eta_d times the distance to the "
         "border, positive on the allowed side)", W, -w),
        ("its sign is flipped (W and w both): it asks the distance to shrink where it "
         "must not", -W, -w),
        ("w misses the VFI gain: it is the distance itself, not eta_d times it", W, w / eta),
        ("w has the VFI gain squared (eta_d^2 times the distance, not eta_d)", W, eta * w),
    ]
    if kind == "sphere":
        D = radius ** 2 - w / eta              # the squared distance at this q
        d = np.sqrt(max(D, 0.0))
        if d > 0:
            found.append(("the VFI is on the distance d, not its square D: "
                          "J_d qdot <= eta_d (d_safe - d) (the homework asks for "
                          "J_D qdot <= eta_d (D_safe - D), D = d^2)",
                          W / (2 * d), eta * (radius - d)))
        found += [
            ("D_safe is missing: w = -eta_d D, where the safe zone is "
             "eta_d (D_safe - D) with D_safe = radius^2", W, -eta * D),
            ("D_safe is the radius, not its square: w = eta_d (radius - D) where it must "
             "be eta_d (radius^2 - D)", W, eta * (radius - D)),
        ]
    return found


def _bound_words(kind, w_found, w_own, eta, radius):
    """Why a row whose W is right has another bound, in the homework's terms:
    a margin on d_safe (what the bound implies), or just the numbers."""
    shift = (w_own - w_found) / eta       # d_safe - d of the row, against the VFI's
    if kind == "plane":
        return (f"W is right but w is not eta_d d: it is eta_d (d - {1e3 * shift:.4g} mm), "
                f"as if the face were {1e3 * shift:.4g} mm "
                f"{'inside' if shift > 0 else 'outside'} the cube (a margin on d_safe; "
                f"the homework's rows have d_safe = 0 on the faces given)")
    safe = radius ** 2 - shift            # the D_safe the row implies
    implied = (f"a safe radius of {1e3 * np.sqrt(safe):.4g} mm" if safe > 0
               else f"D_safe = {safe:.3g} m^2")
    return (f"W is right but w is not eta_d (D_safe - D) with D_safe = radius^2: it implies "
            f"{implied} where the call gave {1e3 * radius:.4g} mm (a margin on d_safe, "
            f"or the wrong radius; the homework's row has d_safe = the radius given)")


def compare(found, own, labels, *, kind, eta, radius=None, tolerance, hypotheses=None):
    """Why the rows ``found`` are not the VFI rows ``own``, or None.

    :param found: the submission's :class:`Rows`.
    :param own: the grader's :class:`Rows`, one per label.
    :param labels: what each of ``own`` is ("face x min", "the entry sphere").
    :param kind: "plane" or "sphere" (which natural mistakes to look for).
    :param eta: the VFI gain of the call; ``radius`` the sphere's.
    :param tolerance: per entry of a row scaled to unit length.
    :param hypotheses: ``hypotheses()`` -> one list per own row of (words,
        W, w): rows of mistakes that need the caller's kinematics; called
        only when a row differs.
    """
    keep = ~((np.abs(found.W).max(axis=1) == 0) & (found.w >= 0)) if len(found) else []
    found = Rows(found.W[keep], found.w[keep]) if len(found) else found
    if not len(found):
        return "no constraint rows at all (W is empty, or only rows 0 qdot <= w): the VFI is missing"
    if (np.abs(found.W).max(axis=1) == 0).any():
        return "a row 0 qdot <= w with w < 0: no velocity satisfies it"
    theirs, ours = found.unit(), own.unit()
    unmatched = [i for i, row in enumerate(ours) if not len(_matches(theirs, row, tolerance))]
    explained = {k for k in range(len(theirs))
                 if np.abs(ours - theirs[k]).max(axis=1).min() <= tolerance}
    if not unmatched and len(explained) == len(theirs):
        return None
    extra_hypotheses = hypotheses() if hypotheses is not None and unmatched else None
    problems = []
    for i in unmatched:
        label, W, w = labels[i], own.W[i], own.w[i]
        named = None
        candidates = _bound_mistakes(kind, W, w, eta, radius)
        if extra_hypotheses is not None:
            candidates += list(extra_hypotheses[i])
        for words, W_h, w_h in candidates:
            hits = [k for k in _matches(theirs, _unit(W_h, w_h), tolerance)
                    if k not in explained]
            if hits:
                named = f"the row of {label}: {words}"
                explained.update(hits)
                break
        if named is None:
            # W right (up to a positive factor), the bound not: say what it implies.
            direction = W / np.linalg.norm(W)
            norms = np.linalg.norm(found.W, axis=1)
            same = [k for k in range(len(theirs)) if k not in explained
                    and np.abs(found.W[k] / norms[k] - direction).max() <= tolerance]
            if same:
                k = same[0]
                scaled = found.w[k] * np.linalg.norm(W) / norms[k]
                named = f"the row of {label}: " + _bound_words(kind, scaled, w, eta, radius)
                explained.add(k)
        if named is None:
            repeats = [labels[j] for j in range(len(ours)) if j not in unmatched
                       and len(_matches(theirs, ours[j], tolerance)) > 1]
            named = f"the row of {label} is missing" + (
                f" (your rows give {', '.join(repeats)} more than once)" if repeats else "")
        problems.append(named)
    extra = [k for k in range(len(theirs)) if k not in explained]
    if extra:
        gap = min(np.abs(ours - theirs[k]).max(axis=1).min() for k in extra)
        problems.append(f"your row(s) {', '.join(str(k + 1) for k in extra)} are none of "
                        f"the VFI rows (each row scaled to unit length differs from the "
                        f"nearest by {gap:.2g}, allowed {tolerance:g})")
    return "; ".join(problems)
