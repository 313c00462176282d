"""What every committed notebook must be, so that nbval's comparison means
something and the repository stays light.

Notebooks are found by glob under notebooks/, never listed by hand.
"""
import json
import re

import nbformat
import pytest
import yaml
from book_pages import toc_pages

from conftest import LESSON, NOTEBOOKS, ROOT
IGNORE_OUTPUT = "nbval-ignore-output"
# A committed notebook holds text outputs only (the next test checks each
# output's kind); its size is a second guard: one replay's HTML output alone
# is over 600 kB. 300 kB is well above the text-only notebooks (the lesson,
# with its sweeps, is 206 kB).
MAX_NOTEBOOK_BYTES = 300_000
IMPORT_LINE = re.compile(r"^\s*(import\s|from\s+\S+\s+import\s)", re.M)


def notebook_ids():
    return [str(p.relative_to(ROOT)) for p in NOTEBOOKS]


def code_cells(path):
    return [c for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]


def test_there_are_notebooks():
    assert NOTEBOOKS, "no notebook found under notebooks/"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=notebook_ids())
def test_notebook_is_in_the_table_of_contents(path):
    name = str(path.relative_to(ROOT).with_suffix(""))
    assert name in toc_pages(), f"{name} is not in _toc.yml: add it, or the book leaves it out"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=notebook_ids())
def test_committed_outputs_are_text_only(path):
    assert path.stat().st_size < MAX_NOTEBOOK_BYTES, (
        f"{path.name} is {path.stat().st_size} bytes: strip it with `make outputs NB={path}`")
    for index, cell in enumerate(code_cells(path)):
        for output in cell.get("outputs", []):
            where = f"{path.name}, code cell {index}"
            assert output["output_type"] != "error", f"{where} has an error output"
            if output["output_type"] == "stream":
                assert output["name"] == "stdout", f"{where} writes to stderr (a warning?)"
            kinds = set(output.get("data", {}))
            assert kinds <= {"text/plain"}, (
                f"{where} carries {sorted(kinds - {'text/plain'})}: run `make outputs NB={path}`")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=notebook_ids())
def test_outputs_come_from_one_run_in_order(path):
    counts = [cell.get("execution_count") for cell in code_cells(path)]
    assert counts == list(range(1, len(counts) + 1)), (
        f"{path.name} was not executed top to bottom in a fresh kernel "
        f"(execution counts {counts}): run `make outputs NB={path}`")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=notebook_ids())
def test_only_replay_cells_ignore_their_output(path):
    for index, cell in enumerate(code_cells(path)):
        replays = "replay_robot(" in cell.source
        ignored = IGNORE_OUTPUT in cell.metadata.get("tags", [])
        assert replays == ignored, (
            f"{path.name}, code cell {index}: a replay cell (and only one) "
            f"is tagged {IGNORE_OUTPUT}; its HTML output is not committed")


def install_cell_url():
    url = yaml.safe_load((ROOT / "_config.yml").read_text())["repository"]["url"]
    return f"git+{url}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=notebook_ids())
def test_install_cell_then_one_import_cell(path):
    cells = code_cells(path)
    install, imports, rest = cells[0].source, cells[1].source, cells[2:]
    assert "%pip install" in install and "find_spec" in install, (
        f"{path.name}: the first code cell must install what a hosted service lacks")
    assert install_cell_url() in install, (
        f"{path.name}: the install cell must fetch the robots package from "
        f"repository.url in _config.yml ({install_cell_url()})")
    assert not cells[0].get("outputs"), "in the prepared environment the install cell does nothing"
    assert IMPORT_LINE.search(imports), f"{path.name}: the second code cell holds the imports"
    for index, cell in enumerate(rest, start=2):
        assert not IMPORT_LINE.search(cell.source), (
            f"{path.name}, code cell {index} imports: keep every import in the imports cell")


def package_install(path):
    """The install cell up to its %pip line: what every notebook shares (the
    homework solutions' cell goes on to fetch the files beside it)."""
    lines = code_cells(path)[0].source.splitlines()
    end = next(i for i, line in enumerate(lines) if "%pip install" in line)
    return "\n".join(lines[:end + 1])


def test_every_notebook_has_the_same_install_cell():
    installs = {package_install(path) for path in NOTEBOOKS}
    assert len(installs) == 1, "the notebooks' install cells differ"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=notebook_ids())
def test_kernel_is_the_course_python(path):
    metadata = json.loads(path.read_text())["metadata"]
    assert metadata["kernelspec"]["name"] == "python3"


# A figure cell of a few lines teaches how to plot; a longer one is mostly
# styling and hides the lesson's thread, so the book folds it behind a toggle.
HIDE_INPUT = "hide-input"
LONGEST_VISIBLE_FIGURE_CELL = 8   # source lines


@pytest.mark.parametrize("path", NOTEBOOKS, ids=notebook_ids())
def test_long_figure_cells_hide_their_input(path):
    for index, cell in enumerate(code_cells(path)):
        lines = len(cell.source.splitlines())
        if "plt.show()" in cell.source and lines > LONGEST_VISIBLE_FIGURE_CELL:
            assert HIDE_INPUT in cell.metadata.get("tags", []), (
                f"{path.name}, code cell {index} ({cell.get('id')}) draws a figure in "
                f"{lines} lines: tag it {HIDE_INPUT} so that the book folds it away")


LESSON_CELL_ID = re.compile(r"s(?P<section>\d+)-(?P<number>\d{2})|ex\d+-(statement|answer|check|solution)|summary|references")


def test_the_lessons_cell_ids_read_in_order():
    """The lesson's cells are named by section, ``s5-07`` for the seventh
    cell of section 5, in the order they stand (exercises keep their
    ``exN-part`` names, which the exercise tests pair; the summary and the
    references cell close it): a cell id says where the cell is."""
    ids = [cell.get("id") for cell in nbformat.read(LESSON, as_version=4).cells]
    bad = [cell_id for cell_id in ids if not LESSON_CELL_ID.fullmatch(cell_id)]
    assert not bad, f"cell ids not of the form s<section>-<NN>: {bad}"
    numbered = [(int(m["section"]), int(m["number"])) for m in map(LESSON_CELL_ID.fullmatch, ids)
                if m["section"] is not None]
    assert numbered == sorted(numbered), "the lesson's cell ids are out of order"
    sections = {}
    for section, number in numbered:
        sections.setdefault(section, []).append(number)
    assert all(numbers == list(range(1, len(numbers) + 1)) for numbers in sections.values()), \
        "a section's cells are not numbered 01, 02, ... without gaps"
    assert ids[-2:] == ["summary", "references"]
