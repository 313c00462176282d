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
    flipped = ("W = +J_d where the VFI has -J_d" if kind == "plane"
               else "W = -J_D where the VFI has +J_D")
    found = [
        (f"W has its sign flipped ({flipped}: the row then bounds the distance's rate the "
         f"wrong way)", -W, w),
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


def _bound_words(kind, bounds, eta, radius):
    """Why rows whose W is right have other bounds, in the homework's terms.

    :param bounds: [(label, w found, scaled to the VFI row's |W|, w of the VFI)].
    Every row's w a constant times the VFI's: another VFI gain; shifted by a
    constant: a margin on d_safe (or, for the sphere, another radius).
    """
    found = np.array([w for _, w, _ in bounds])
    own = np.array([w for _, _, w in bounds])
    labels = ", ".join(label for label, _, _ in bounds)
    shifts = (own - found) / eta          # d_safe - d of each row, against the VFI's
    if kind == "plane":
        with np.errstate(divide="ignore", invalid="ignore"):
            ratios = found / own
        if len(bounds) > 1 and np.all(np.isfinite(ratios)) and np.ptp(ratios) <= 1e-6 * abs(
                ratios[0]) and ratios[0] > 0:
            return (f"the rows of {labels}: W is right but every w is {ratios[0]:.4g} times "
                    f"eta_d d: the VFI gain in your rows is {ratios[0] * eta:.4g} where the "
                    f"call gave {eta:.4g} (use the vfi_gain argument)")
        if np.ptp(shifts) <= 1e-9:
            side = "inside" if shifts[0] > 0 else "outside"
            return (f"the rows of {labels}: W is right but w is eta_d (d - "
                    f"{1e3 * shifts[0]:.4g} mm), as if each face were "
                    f"{1e3 * abs(shifts[0]):.4g} mm {side} the cube: a margin on d_safe "
                    f"(the homework's rows have d_safe = 0 on the planes given)")
        return "; ".join(
            f"the row of {label}: W is right but w / eta_d is {1e3 * w / eta:.4g} mm where the "
            f"VFI's is the distance d = {1e3 * w_own / eta:.4g} mm" for label, w, w_own in bounds)
    safe = radius ** 2 - shifts[0]            # the D_safe the row implies
    implied = (f"a safe radius of {1e3 * np.sqrt(safe):.4g} mm" if safe > 0
               else f"D_safe = {safe:.3g} m^2")
    return (f"the row of {labels}: W is right but w is not eta_d (D_safe - D) with D_safe = "
            f"radius^2: it implies {implied} where the call gave {1e3 * radius:.4g} mm (a "
            f"margin on d_safe, or the wrong radius or VFI gain; the homework's row has d_safe "
            f"= the radius given)")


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
    # gaps[i, k]: how far (entry by entry) the VFI's row i is from row k of theirs.
    gaps = np.abs(ours[:, None, :] - theirs[None, :, :]).max(axis=2)
    unmatched = [i for i in range(len(ours)) if not gaps[i].min() <= tolerance]
    explained = {int(k) for k in np.flatnonzero(gaps.min(axis=0) <= tolerance)}
    if not unmatched and len(explained) == len(theirs):
        return None
    extra_hypotheses = hypotheses() if hypotheses is not None and unmatched else None
    named, bounds = {}, []
    for i in unmatched:          # a natural mistake, first: it names the row best
        candidates = _bound_mistakes(kind, own.W[i], own.w[i], eta, radius)
        if extra_hypotheses is not None:
            candidates += list(extra_hypotheses[i])
        for words, W_h, w_h in candidates:
            hits = [k for k in _matches(theirs, _unit(W_h, w_h), tolerance)
                    if k not in explained]
            if hits:
                named[i] = words
                explained.update(hits)
                break
    norms = np.linalg.norm(found.W, axis=1)
    for i in unmatched:          # then W right up to a positive factor, the bound not
        if i in named:
            continue
        direction = own.W[i] / np.linalg.norm(own.W[i])
        same = [k for k in range(len(theirs)) if k not in explained
                and np.abs(found.W[k] / norms[k] - direction).max() <= tolerance]
        if same:
            bounds.append((labels[i], found.w[same[0]] * np.linalg.norm(own.W[i])
                           / norms[same[0]], own.w[i]))
            explained.add(same[0])
            named[i] = None
    problems = []
    for words in dict.fromkeys(text for text in named.values() if text):
        rows_named = [labels[i] for i, text in named.items() if text == words]
        which = ("every row" if len(rows_named) == len(labels) > 1 else
                 f"the row{'s' if len(rows_named) > 1 else ''} of {', '.join(rows_named)}")
        problems.append(f"{which}: {words}")
    missing = [i for i in unmatched if i not in named]
    if missing:                  # the rest is missing
        repeats = [labels[j] for j in range(len(ours)) if j not in unmatched
                   and (gaps[j] <= tolerance).sum() > 1]
        which = ("every row of the VFI is missing" if len(missing) == len(labels) > 1 else
                 f"the row{'s' if len(missing) > 1 else ''} of "
                 f"{', '.join(labels[i] for i in missing)} "
                 f"{'are' if len(missing) > 1 else 'is'} missing")
        problems.append(which + (f" (your rows give {', '.join(repeats)} more than once)"
                                 if repeats else ""))
    if bounds:
        problems.append(_bound_words(kind, bounds, eta, radius))
    extra = [k for k in range(len(theirs)) if k not in explained]
    if extra:
        gap = gaps[:, extra].min()
        problems.append(f"your row(s) {', '.join(str(k + 1) for k in extra)} are none of "
                        f"the VFI rows (each row scaled to unit length differs from the "
                        f"nearest by {gap:.2g}, allowed {tolerance:g})")
    return "; ".join(problems)
