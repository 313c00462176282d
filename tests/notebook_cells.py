"""Run a notebook's code cells in this process, for the tests that read
what the cells computed (the lesson's physics, the exercises' solutions).

One mechanism for all of them: IPython's own shell runs the cells in order,
from the notebook's folder (as nbval and the book run them), and the tests
get its namespace and what each cell printed. Cells tagged
``nbval-ignore-output`` are skipped: those are the replays (their HTML output
is not committed), which define nothing a test reads and only cost time.
The run also counts the work the cells do (``Run.work``): the QP solves
(every call of ``DQ_QuadprogSolver.solve_quadratic_program``, from a
controller or from a cell) and the figures drawn. Counts do not depend on
the machine's load; tests/notebooks/test_execution_budget.py asserts them.
The budget itself, a time, is measured by ``make bench`` in a fresh kernel.
"""
import contextlib
import io
import os
from dataclasses import dataclass

import matplotlib
import matplotlib.pyplot as plt
import nbformat
from dqrobotics.solvers import DQ_QuadprogSolver

#: Cells with this tag are not run here (see the module docstring).
SKIP_TAG = "nbval-ignore-output"


@dataclass
class Run:
    namespace: dict   #: the notebook's variables after its last cell
    printed: dict     #: cell id -> what the cell printed (stdout)
    work: dict        #: {"qp_solves": n, "figures": n}, the whole run's counts


#: path -> its Run, for the runs without ``append``: each notebook's cells
#: run once per process, whatever the number of test files that read them.
_RUNS = {}


def run_cells(path, append=None):
    """Run the code cells of the notebook ``path``, in order, skipping the
    cells tagged SKIP_TAG. Without ``append`` the run is made once per
    process and shared: a test reads its namespace, never changes it.

    :param append: {cell id: code} added at the end of those cells first
        (for example an exercise's worked solution after its answer cell).
    :raises RuntimeError: naming the cell, when a cell fails.
    """
    if not append:
        if path not in _RUNS:
            _RUNS[path] = _run(path, {})
        return _RUNS[path]
    return _run(path, dict(append))


def _run(path, append):
    from IPython.core.interactiveshell import InteractiveShell

    notebook = nbformat.read(path, as_version=4)
    unknown = set(append) - {cell.get("id") for cell in notebook.cells}
    if unknown:
        raise KeyError(f"{path.name} has no cell with the id(s) {sorted(unknown)}")
    matplotlib.use("Agg")
    shell = InteractiveShell.instance()
    shell.reset(new_session=False)     # nothing left from a previous run
    printed = {}
    work = {"qp_solves": 0, "figures": 0}
    solve = DQ_QuadprogSolver.solve_quadratic_program

    def counted_solve(*arguments, **keywords):
        work["qp_solves"] += 1
        return solve(*arguments, **keywords)

    # On the class, so that a controller's solver (its C++ code calls the
    # Python method) is counted as well as a cell's own call.
    DQ_QuadprogSolver.solve_quadratic_program = counted_solve
    cwd = os.getcwd()
    os.chdir(path.parent)
    try:
        for index, cell in enumerate(notebook.cells):
            if cell.cell_type != "code" or SKIP_TAG in cell.metadata.get("tags", []):
                continue
            source = cell.source
            if cell.get("id") in append:
                source += "\n" + append[cell.get("id")]
            output = io.StringIO()
            with contextlib.redirect_stdout(output):
                result = shell.run_cell(source, silent=True)
            work["figures"] += len(plt.get_fignums())
            plt.close("all")
            printed[cell.get("id")] = output.getvalue()
            if not result.success:
                raise RuntimeError(
                    f"{path.name}, code cell {index} (id {cell.get('id')}) failed: "
                    f"{result.error_in_exec or result.error_before_exec!r}")
    finally:
        os.chdir(cwd)
        DQ_QuadprogSolver.solve_quadratic_program = solve
    return Run(dict(shell.user_ns), printed, work)
