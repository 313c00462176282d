"""What every exercise check shares: reading the learner's answer, and the
wording and wrapping of the feedback.

A check raises :class:`NotAnswered` while an answer is still a placeholder
(``...`` or ``None``) and :class:`BadInput` when an answer cannot be read
(wrong type, wrong shape, nan); the registry turns both into a message, so a
check never ends in a traceback. :func:`verdict` makes the final message,
which starts with :data:`CORRECT` or :data:`NOT_YET`.
"""
import numbers
import textwrap

import numpy as np
from dqrobotics import DQ

# Feedback lines are wrapped to this width, to fit a notebook's output area.
WIDTH = 78
# Entries closer than this to the reference count as equal.
TOLERANCE = 1e-8
CORRECT = "Correct."
NOT_YET = "Not yet."
# What a placeholder answer gets, after "Exercise N is not answered yet: ".
REPLACE_THE_DOTS = ("replace every `...` in the cell above with your answer, run it, "
                    "then run this check again.")


class NotAnswered(Exception):
    """The learner has not replaced the placeholder yet. The message, if
    any, says what is still missing (default: REPLACE_THE_DOTS)."""


class BadInput(Exception):
    """The answer has the wrong type or shape; the message says what to do."""


def wrap(message):
    """The message as the notebook prints it: lines of at most WIDTH."""
    return textwrap.fill(message, WIDTH, break_long_words=False, break_on_hyphens=False)


def answered(*values):
    """Raise NotAnswered when any answer is still a placeholder."""
    for value in values:
        if value is None or value is Ellipsis:
            raise NotAnswered()


# More entries than this in one answer is not an answer to any exercise of the
# lesson (its largest, exercise 9's W, has 21 x 7); a larger one gets a
# message before any work is done on it.
MAX_ENTRIES = 2_000


def array(value, name, shape=None, hint="", max_entries=MAX_ENTRIES):
    """A finite real float array from value, or BadInput saying what was
    wrong: a DQ, something numpy cannot read (or whose conversion raises),
    complex numbers, more than max_entries entries, the wrong shape, nan."""
    if isinstance(value, DQ):
        raise BadInput(f"{name} is a DQ; this answer is a numpy array "
                       f"(use vec4(...) or vec8(...) to turn a DQ into one).")
    try:
        raw = np.asarray(value)
    except Exception:                   # whatever numpy cannot read, or __array__ raising
        raise BadInput(f"{name} must be a numpy array of numbers; yours is a "
                       f"{type(value).__name__} that numpy cannot read as numbers.") from None
    if raw.size > max_entries:
        raise BadInput(f"{name} has {raw.size} entries; this exercise's answer has far fewer "
                       f"(at most {max_entries} are read). Check its shape.")
    if np.iscomplexobj(raw):
        raise BadInput(f"{name} holds complex numbers; the answer is real. An imaginary part "
                       f"usually comes from a square root of a negative number: check the "
                       f"signs.")
    try:
        result = np.asarray(raw, dtype=float)
    except Exception:                   # strings, objects, ragged lists
        raise BadInput(f"{name} must be a numpy array of numbers; yours is a "
                       f"{type(value).__name__} that numpy cannot read as numbers.") from None
    if shape is not None and result.shape != tuple(shape):
        raise BadInput(f"{name} must have shape {tuple(shape)}; yours has shape "
                       f"{result.shape}. {hint}".rstrip())
    if not np.all(np.isfinite(result)):
        raise BadInput(f"{name} contains nan or inf: check for a division by zero.")
    return result


def one_row(W_row, w_entry, n, hint=""):
    """One constraint row and its bound, as the checks read them: W_row of n
    entries (shape (n,) or (1, n)) and w_entry one number; or BadInput."""
    W_row = array(W_row, "W_row")
    if W_row.shape not in ((n,), (1, n)):
        raise BadInput(f"W_row must hold n = {n} entries (shape ({n},) or (1, {n})); yours "
                       f"has shape {W_row.shape}{hint}.")
    w_entry = array(w_entry, "w_entry")
    if w_entry.size != 1:
        raise BadInput(f"w_entry is one number (the row's bound); yours has shape "
                       f"{w_entry.shape}.")
    return W_row.reshape(-1), float(w_entry.reshape(-1)[0])


def positive_factor(W_row, W_ref):
    """The positive factor c with W_row = c W_ref, to the checks' tolerance,
    or 1 when there is none: a positive factor on a row and its bound is the
    same constraint, and dividing it out lets a check judge the bound. When
    W_row is along -W_ref, only the factor's size (the sign is a mistake
    that the check names). Least squares, so a row off in its last digits
    (finite differences, float32, typed digits) gives a factor off in its
    last digits too, and the bound divided by it is judged as the row is,
    with close()."""
    norm = W_ref @ W_ref
    factor = (W_row @ W_ref) / norm if norm > 0 else 0.0
    return abs(factor) if factor != 0 and close(W_row / abs(factor), np.sign(factor) * W_ref) \
        else 1.0


def shape_of(value):
    """np.shape(value), or None when numpy cannot even look at it."""
    try:
        return np.shape(value)
    except Exception:                   # a hostile __array__ or __len__
        return None


def number(value, name):
    """A finite float from value (an int or a float of Python or numpy, or a
    0-d array), or BadInput."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, np.ndarray):
        raise BadInput(f"{name} must be a number (a float); yours is an array of shape "
                       f"{value.shape}: take the entry you mean, for example x[0].")
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, (numbers.Real, np.integer, np.floating)):
        raise BadInput(f"{name} must be a number (a float); yours is a {type(value).__name__}.")
    try:
        value = float(value)
    except Exception:                   # a number type that will not convert
        raise BadInput(f"{name} must be a number (a float); float() cannot read "
                       f"yours, a {type(value).__name__}.") from None
    if not np.isfinite(value):
        raise BadInput(f"{name} is nan or inf: check for a division by zero.")
    return value


def close(a, b):
    """Same shape, and equal entry by entry up to TOLERANCE."""
    return np.shape(a) == np.shape(b) and np.allclose(a, b, rtol=1e-6, atol=TOLERANCE)


def first_difference(answer, reference):
    """Index (a tuple) of the first entry that differs from the reference."""
    wrong = ~np.isclose(answer, reference, rtol=1e-6, atol=TOLERANCE)
    return tuple(int(i) for i in np.argwhere(wrong)[0])


def parallel(a, b):
    """a is a positive multiple of b (both non-zero)."""
    norms = np.linalg.norm(a) * np.linalg.norm(b)
    return norms > 0 and abs(np.dot(a, b) / norms - 1) < 1e-9


def index_text(index):
    """(2, 5) -> "[2, 5]", as numpy writes an index."""
    return "[" + ", ".join(str(i) for i in index) + "]"


def verdict(problems, success):
    """(correct, message): NOT_YET and the problems, or CORRECT and success."""
    if problems:
        return False, NOT_YET + " " + " ".join(problems)
    return True, CORRECT + " " + success
