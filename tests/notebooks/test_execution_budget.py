"""The work the notebooks' execution budget pays for, counted (issues 11, 27).

The budget is 5 s of kernel CPU time in a fresh kernel, for the lesson and
for the chapter that follows it. It is a time, and a time depends on the
machine and on what else runs on it (on this shared 2-core machine the same
lesson took 4.6 to 7.8 s): `make bench` measures it and prints it against
the limit, `make bench-check` fails over it, and neither is a test.

What a test can assert is the work itself, which no load changes: how many
QP solves the notebook's cells make (the controllers' steps and the cells'
own solves: most of the CPU time) and how many figures they draw. Each
notebook has a ceiling for each count: the count with which `make bench`
last measured it within its budget, plus the share of the budget that run
left (the lesson: 4.3 s of 5 s on the quiet machine, so 15 %). A change
that adds more work than that fails here first; then `make bench-check` on
a quiet machine decides, and the ceiling is raised only if it passes.
"""
import pytest

from conftest import GOING_FURTHER, LESSON
from notebook_cells import run_cells

#: The counts of the run measured within the budget (2026-12-20:
#: the lesson 10404 QP solves and 5 figures, the chapter 5243 and 4), plus 15 %.
CEILINGS = {
    # Issue 36 added the flipped normal's three perturbed starts and the
    # lambda^2 = 10 run on to 12 s: 12404 solves. The kernel CPU time of a
    # fresh run (the bench's measure, three runs each, 2026-12-23, load
    # average about 5): main 2.00 to 2.03 s, this 2.09 to 2.27 s, within
    # the 5 s budget; so the ceiling is the new count plus 15 %.
    LESSON: {"qp_solves": 14_300, "figures": 6},
    # Issue 23's chapter (the layered pattern beside a wall that keeps moving,
    # the rho and L1 runs, settled 10 s runs, the look-ahead at tau = 0.08 s):
    # 7303 solves. `make bench` on 2026-12-20, quiet, one run after the other:
    # the chapter before it 5.42 s, this one 5.95 s (the lesson, unchanged in
    # its work, 6.79 s: this machine is slower than the one of the 5 s), so
    # the ceiling is the new count plus 15 %, and the budget is the bench's.
    # Issue 36: the rho runs settle (15 s each, 4500 solves for 600) and run
    # (d) shows the slack on the joint limits (400): 11603 solves, the slack
    # QP's blocks filled in place (np.block took half its time). Kernel CPU
    # (the bench's run_fresh), the chapter and the lesson in turn, three
    # each, on 2026-12-24 at a load average of 6.8: the chapter 2.24, 2.37,
    # 2.39 s, the lesson 2.17, 2.17, 2.19 s; main's chapter, at a load of 4.7
    # to 4.9, 1.67 to 1.76 s, the lesson then 2.03 to 2.07 s. The chapter went
    # from 0.88 to 1.06 times the lesson, which took 4.3 s on the machine of
    # the 5 s: about 4.6 s there. Not a quiet machine: `make bench-check` on
    # one decides.
    GOING_FURTHER: {"qp_solves": 13_350, "figures": 5},
}


@pytest.mark.parametrize("path", list(CEILINGS), ids=lambda path: path.stem)
def test_notebook_work_stays_within_what_its_budget_pays_for(path):
    work = run_cells(path).work
    # Both counters see the work (a broken counter would pass any ceiling).
    assert work["qp_solves"] > 0 and work["figures"] > 0, work
    over = {name: f"{work[name]} (ceiling {ceiling})"
            for name, ceiling in CEILINGS[path].items() if work[name] > ceiling}
    assert not over, (
        f"{path.name} does more work than its 5 s budget was measured with: {over}. "
        f"Run `make bench-check` on a quiet machine: if the notebook is still within "
        f"its budget, raise the ceiling in tests/notebooks/test_execution_budget.py "
        f"to the new count plus 15 %; if not, make the new cells cheaper")
