"""Self-checks for the exercises of the DQ8 course.

Each ``check_*`` function compares a learner's answer with a reference that
it computes itself from the exercise's data, and prints one feedback
message: what is right, or which entry is wrong and a hint about the usual
mistake behind it. It never prints the reference answer. An exercise that
is not answered yet (its answer is still ``...`` or ``None``) gets a short
note and no error, so that a notebook still runs from top to bottom.

In a notebook::

    from robots import exercises
    exercises.check_qp_objective(H, f, J, x_tilde, eta, damping_factor)

Every check returns ``None``: the printed message is the feedback. The
functions ``diagnose_*`` behind them return ``(correct, message)``, which is
what the tests use.

The package: :mod:`~robots.exercises.feedback` reads answers and words the
messages, :mod:`~robots.exercises.rows` compares constraints W qdot <= w as
the controller sees them (rows in any order, positive factors, and extra
rows only if they change nothing), :mod:`~robots.exercises.registry`
records every check under its chapter and number, and one module per topic
holds the checks:
:mod:`~robots.exercises.qp` (exercise 1 of the lesson),
:mod:`~robots.exercises.limits` (2, 3), :mod:`~robots.exercises.vfi` (4, 8, 10),
:mod:`~robots.exercises.jacobians` (5) and :mod:`~robots.exercises.walls`
(6, 7, 9); the chapter "Going further" has its own,
:mod:`~robots.exercises.going_further` (its exercises 11 to 15).

How a new chapter registers its checks
--------------------------------------
1. Write them in a module of this package, for example
   ``robots/exercises/going_further.py``, and define the chapter there: its
   notebook (relative to ``notebooks/``) and the prefix of its exercise cell
   ids::

       from robots.exercises.feedback import answered, array, verdict
       from robots.exercises.registry import Chapter, exercise

       GOING_FURTHER = Chapter("dq8_going_further.ipynb", "gf")

       @exercise(GOING_FURTHER, 1)
       def diagnose_segment_jacobian(J, robot, q):
           \"\"\"What the exercise asks, in one sentence.\"\"\"
           answered(J)                 # "Exercise 1 is not answered yet: ..."
           J = array(J, "J")           # BadInput with a clear message
           ...
           return verdict(problems, "what is right, without the answer")

   The decorator makes ``check_segment_jacobian`` from it; the name must
   start with ``diagnose_``, and each (chapter, number) is registered once.
2. Add the module to the import of topic modules below, so that
   importing ``robots.exercises`` registers its checks.
3. In the notebook, exercise N has four consecutive cells with the ids
   ``gfN-statement`` (a ``:::{exercise}`` with a ``:label:``),
   ``gfN-answer`` (the ``...`` to replace), ``gfN-check``
   (``exercises.check_...(...)``) and ``gfN-solution`` (``::::{solution}
   LABEL`` with ``:class: dropdown``, hidden in JupyterLab). The tests of
   ``tests/notebooks/test_exercise_cells.py`` take each notebook's exercises
   from the registry and check these cells, that the committed notebook
   leaves every exercise unanswered, and that every written solution passes
   its check; an exercise cell that no registered check matches fails there.
"""
from robots.exercises.feedback import CORRECT, NOT_YET, WIDTH
from robots.exercises.registry import LESSON, Chapter, chapters, exercise, exercises

# The topic modules: importing one registers its checks.
from robots.exercises import going_further, jacobians, limits, qp, vfi, walls  # noqa: E402,F401

# check_x and diagnose_x of every registered exercise, as attributes of the package.
for _entry in exercises():
    globals()[_entry.check.__name__] = _entry.check
    globals()[_entry.diagnose.__name__] = _entry.diagnose

__all__ = sorted(e.check.__name__ for e in exercises()) + sorted(
    e.diagnose.__name__ for e in exercises()) + [
    "CORRECT", "NOT_YET", "WIDTH", "LESSON", "Chapter", "chapters", "exercise", "exercises"]
