"""The one registry of exercise checks, for every chapter of the course.

A check is written once, as ``diagnose_x(...) -> (correct, message)``, and
decorated with the chapter and the exercise's number::

    @exercise(LESSON, 1)
    def diagnose_qp_objective(H, f, J, x_tilde, eta, damping_factor):
        ...

The decorator guards it (a placeholder answer or unreadable input becomes a
message, never a traceback), makes the printing ``check_x`` from it, and
records both under (chapter, number). The package's ``__init__`` exports
every recorded ``check_x`` and ``diagnose_x``, and the tests take the list
of exercises of each notebook from :func:`exercises`, so no list of numbers
is kept by hand anywhere.
"""
import functools
from dataclasses import dataclass
from typing import Callable

from robots.exercises.feedback import REPLACE_THE_DOTS, BadInput, NotAnswered, wrap


@dataclass(frozen=True)
class Chapter:
    """A notebook with exercises.

    :param notebook: its path relative to ``notebooks/``.
    :param cell_prefix: the prefix of its exercise cell ids: exercise N of a
        chapter with prefix ``"ex"`` has the cells ``exN-statement``,
        ``exN-answer``, ``exN-check`` and ``exN-solution``.
    """
    notebook: str
    cell_prefix: str


#: The lesson, notebooks/dq8_optimization_based_robot_control.ipynb.
LESSON = Chapter("dq8_optimization_based_robot_control.ipynb", "ex")

#: The four cells of every exercise, in this order in its notebook.
PARTS = ("statement", "answer", "check", "solution")


@dataclass(frozen=True)
class Exercise:
    chapter: Chapter
    number: int
    diagnose: Callable   #: (...) -> (correct, message)
    check: Callable      #: (...) -> None; prints the message

    def cell_id(self, part):
        """The id of one of the exercise's cells: part is one of PARTS."""
        if part not in PARTS:
            raise ValueError(f"part must be one of {PARTS}, not {part!r}")
        return f"{self.chapter.cell_prefix}{self.number}-{part}"


_EXERCISES = {}     # (notebook, number) -> Exercise


def exercise(chapter, number):
    """Decorator: register ``diagnose_x`` as exercise ``number`` of
    ``chapter`` and return it guarded (see the module docstring)."""
    def register(diagnose):
        if not diagnose.__name__.startswith("diagnose_"):
            raise ValueError(f"{diagnose.__name__}: a check's name starts with diagnose_")
        key = (chapter.notebook, number)
        if key in _EXERCISES:
            raise ValueError(f"exercise {number} of {chapter.notebook} is registered twice "
                             f"({_EXERCISES[key].diagnose.__name__} and {diagnose.__name__})")
        guarded = _guarded(diagnose, number)
        _EXERCISES[key] = Exercise(chapter, number, guarded, _printing(guarded))
        return guarded
    return register


def exercises(chapter=None):
    """The registered exercises, of one chapter or of all, in order."""
    found = [e for e in _EXERCISES.values() if chapter is None or e.chapter == chapter]
    return sorted(found, key=lambda e: (e.chapter.notebook, e.number))


def chapters():
    """Every chapter with at least one registered exercise."""
    return sorted({e.chapter for e in _EXERCISES.values()}, key=lambda c: c.notebook)


def _guarded(diagnose, number):
    """diagnose, with NotAnswered and BadInput turned into (False, message),
    and, last, any other exception: an answer built to break the check (an
    object whose methods raise, say) gets a message, never a traceback. The
    checks read every answer through feedback.array and .number, so this
    is a net under them, not the way they judge."""
    @functools.wraps(diagnose)
    def guarded(*args, **kwargs):
        try:
            return diagnose(*args, **kwargs)
        except NotAnswered as missing:
            what = str(missing) or REPLACE_THE_DOTS
            return False, f"Exercise {number} is not answered yet: {what}"
        except BadInput as problem:
            return False, str(problem)
        except Exception as error:      # noqa: BLE001 - see the docstring
            text = str(error)
            text = text if len(text) <= 200 else text[:200] + "..."
            return False, (f"Not yet. The check of exercise {number} could not read your "
                           f"answer ({type(error).__name__}: {text}). Give it the types "
                           "the exercise asks for: numpy arrays or lists of real numbers, "
                           "sets of letters, DQ planes.")
    return guarded


def _printing(diagnose):
    """check_x(...): print diagnose_x(...)'s message, wrapped; return None."""
    @functools.wraps(diagnose)      # the same signature, for help()
    def check(*args, **kwargs):
        _, message = diagnose(*args, **kwargs)
        print(wrap(message))
    check.__name__ = check.__qualname__ = diagnose.__name__.replace("diagnose_", "check_", 1)
    check.__doc__ = (diagnose.__doc__ or "") + "\n\nPrints the feedback; returns None."
    return check
