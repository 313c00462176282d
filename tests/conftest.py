"""What every test shares: where things are, the ``browser`` marker, and
the browser tests' fixtures.

The repository's paths are defined here and nowhere else; test modules
import them (``from conftest import ROOT, LESSON``: pytest puts ``tests/`` on
the path, see ``pythonpath`` in pyproject.toml).

Every test under ``tests/browser/`` needs Debian's Chromium and gets the
``browser`` marker, so ``pytest -m "not browser"`` runs everything else on a
machine without it; every test under ``tests/pdf/`` reads the built PDF
(``make pdf``) and gets the ``pdf`` marker.

No test may depend on how fast the machine is (issue 27): hypothesis has no
deadline here, and ``-n 2 --dist loadfile`` puts the tests that share a
notebook's run on one worker (SHARED_RUNS), so that it runs once.
"""
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# No property-based test may fail on how long it takes (issue 27): without
# this, hypothesis fails an example slower than 200 ms, and a slow input
# generation, which a loaded machine makes of any. Tests that name their own
# settings (tests/verdicts.py's PROFILE) say the same.
settings.register_profile("course", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("course")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS_DIR = ROOT / "notebooks"
#: The lesson and the homework solutions notebook.
LESSON = NOTEBOOKS_DIR / "dq8_optimization_based_robot_control.ipynb"
#: The second chapter, "Going further".
GOING_FURTHER = NOTEBOOKS_DIR / "dq8_going_further.ipynb"
SOLUTIONS = NOTEBOOKS_DIR / "solutions"
SOLUTIONS_NOTEBOOK = SOLUTIONS / "dq8_homework_solutions.ipynb"
#: Every committed notebook, found by glob (never listed by hand).
NOTEBOOKS = sorted(p for p in NOTEBOOKS_DIR.rglob("*.ipynb")
                   if ".ipynb_checkpoints" not in p.parts)
#: The built book, and where the browser tests save their screenshots.
HTML = ROOT / "_build" / "html"
SCREENSHOTS = ROOT / "_build" / "screenshots"

BROWSER_TESTS = Path(__file__).resolve().parent / "browser"
PDF_TESTS = Path(__file__).resolve().parent / "pdf"


#: Tests that read a notebook's run in this process (notebook_cells.run_cells
#: keeps one run of each notebook per process), by the test file whose run
#: they share: `-n 2 --dist loadfile` then gives them that file's worker, and
#: the notebook runs once instead of once per file.
SHARED_RUNS = {
    "tests/notebooks/test_execution_budget.py::": {
        "[dq8_optimization_based_robot_control]": "tests/lesson/test_lesson_physics.py",
        "[dq8_going_further]": "tests/going_further/test_going_further_physics.py",
    },
}


def shared_run_scope(nodeid):
    """The test file whose worker the test ``nodeid`` should run on, or None."""
    for prefix, by_id in SHARED_RUNS.items():
        if nodeid.startswith(prefix):
            return next((scope for suffix, scope in by_id.items() if nodeid.endswith(suffix)), None)
    return None


def pytest_xdist_make_scheduler(config, log):
    """--dist loadfile, with the tests of SHARED_RUNS on their run's worker."""
    if config.getvalue("dist") != "loadfile":
        return None
    from xdist.scheduler import LoadFileScheduling

    class SharedRunScheduling(LoadFileScheduling):
        def _split_scope(self, nodeid):
            return shared_run_scope(nodeid) or super()._split_scope(nodeid)

    return SharedRunScheduling(config, log)


def pytest_collection_modifyitems(items):
    for item in items:
        if BROWSER_TESTS in Path(item.path).resolve().parents:
            item.add_marker(pytest.mark.browser)
        if PDF_TESTS in Path(item.path).resolve().parents:
            item.add_marker(pytest.mark.pdf)


# ------------------------------------------------------ browser fixtures --

@pytest.fixture(scope="module")
def site():
    """``_build/html`` served on 127.0.0.1 (a free port); yields its base URL."""
    from book_pages import served

    if not (HTML / "index.html").is_file():
        pytest.fail(f"{HTML / 'index.html'} is missing: build the book first with "
                    f"`make book` (or run `make test`, which builds it).")
    with served(HTML) as base:
        yield base


@pytest.fixture(scope="module")
def browser():
    """Debian's Chromium, headless. Missing or broken, it is a failure."""
    from book_pages import CHROMIUM, CHROMIUM_ARGS, INSTALL_CHROMIUM

    if not os.access(CHROMIUM, os.X_OK):
        pytest.fail(f"No Chromium at {CHROMIUM}: {INSTALL_CHROMIUM}")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as error:
        pytest.fail(f"Playwright for Python is missing ({error}); run `make setup`.")
    with sync_playwright() as playwright:
        try:
            chromium = playwright.chromium.launch(
                executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        except Exception as error:  # noqa: BLE001 - any launch failure
            pytest.fail(f"Chromium at {CHROMIUM} did not start ({error}); "
                        f"{INSTALL_CHROMIUM}")
        try:
            yield chromium
        finally:
            chromium.close()


@pytest.fixture(scope="module")
def tabs(browser, site):
    """Opens each page once per viewport and colour scheme and keeps it open
    for every test."""
    from book_pages import LAPTOP, Tab

    opened = {}

    def open_tab(file, viewport=LAPTOP, scheme="light"):
        key = (file, viewport["width"], scheme)
        if key not in opened:
            opened[key] = Tab(browser, site, file, viewport, scheme)
        return opened[key]

    yield open_tab
    for tab in opened.values():
        tab.close()
