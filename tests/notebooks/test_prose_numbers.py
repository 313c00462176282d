"""Every number the prose of a notebook states is one its cells compute.

For each notebook under notebooks/ (found by glob), every number with a
decimal point in a markdown cell, in the text or inside $...$ math, must
appear as the same token in one of the notebook's code-cell sources (a
parameter the code sets, such as ``0.01``) or in one of its committed text
outputs (a result the code prints, such as ``1.5251``). So a prose number
typed by hand, or left behind when a result changed, fails here, and the
fix is to write it exactly as the cell prints it.

Tokens are compared whole: ``0.02`` in the prose is not matched by
``0.0236`` in an output. Left out, because they are labels rather than
quantities: section numbers (``8.1`` in a heading or after "section"), and
numbers inside a DOI or a URL. Numbers quoted from elsewhere are listed in
QUOTED below, each with its source.
"""
import re

import nbformat
import pytest

from conftest import NOTEBOOKS, ROOT

# A number with a decimal point: digits, a point, digits; not part of a
# longer dotted token (a version "3.11.2" is not read as "3.11"). A point
# that ends a sentence is not part of the number.
NUMBER = re.compile(r"(?<![\w.])\d+\.\d+(?!\.?\d)")
# Labels, not quantities: removed before numbers are read.
LABELS = [
    re.compile(r"^#+\s+\d+(?:\.\d+)+", re.M),                 # "### 8.1 Two walls"
    re.compile(r"\b[Ss]ections?\s+\d+(?:\.\d+)+"),            # "section 8.1"
    re.compile(r"\bdoi:\s*\S+|\b10\.\d{4,}/\S+", re.I),      # DOIs
    re.compile(r"https?://\S+|<[a-z]+://[^>]*>"),             # URLs
]

# Numbers the prose quotes from a source other than the notebook's own cells:
# {notebook (relative to notebooks/): {cell id: (source, numbers)}}.
HOMEWORK = ("the homework of the original lesson (the DQ Robotics course for MATLAB, "
            "lesson 8): the Denso VS050's DH table and the targets")
QUOTED = {
    "dq8_optimization_based_robot_control.ipynb": {
        "s9-01": (HOMEWORK + "; and the numbers the homework is graded with, from "
                  "notebooks/solutions/homework_tolerances.py (tests/homework/"
                  "test_statement.py checks that this cell quotes that module)",
                  {"0.345", "0.255", "0.07", "0.08", "0.60", "0.20", "0.15",
                   "0.03", "0.48", "0.41", "0.40",
                   "0.3", "0.5", "1.2", "0.49", "0.01", "0.05"}),
    },
    "solutions/dq8_homework_solutions.ipynb": {
        "488936f0": (HOMEWORK, {"0.345", "0.25", "0.255", "0.07"}),
    },
}


def prose_numbers(text):
    for label in LABELS:
        text = label.sub(" ", text)
    return NUMBER.findall(text)


def code_numbers(cell):
    """Numbers in a code cell's source and in its text outputs."""
    texts = [cell.source]
    for output in cell.get("outputs", []):
        if output.get("output_type") == "stream":
            texts.append(output.get("text", ""))
        texts.append(output.get("data", {}).get("text/plain", ""))
    return {number for text in texts for number in NUMBER.findall(text)}


def notebook_id(path):
    return str(path.relative_to(ROOT / "notebooks"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=notebook_id)
def test_every_prose_number_is_computed_or_quoted(path):
    notebook = nbformat.read(path, as_version=4)
    computed = set()
    for cell in notebook.cells:
        if cell.cell_type == "code":
            computed |= code_numbers(cell)
    quoted = QUOTED.get(notebook_id(path), {})
    unbacked = []
    for cell in notebook.cells:
        if cell.cell_type != "markdown":
            continue
        _, quoted_here = quoted.get(cell.get("id"), ("", set()))
        for number in prose_numbers(cell.source):
            if number not in computed and number not in quoted_here:
                unbacked.append(f"cell {cell.get('id', '?')}: {number}")
    assert not unbacked, (
        f"{notebook_id(path)}: these prose numbers appear in no code cell or "
        f"printed output, and are not listed in QUOTED with a source. Write "
        f"each exactly as a cell prints it (re-run `make outputs`), or quote "
        f"it with its source:\n  " + "\n  ".join(unbacked))


def test_quoted_numbers_are_still_quoted():
    # A stale entry would let a hand-typed number through: every listed number
    # must still appear in its cell's prose.
    for name, cells in QUOTED.items():
        notebook = nbformat.read(ROOT / "notebooks" / name, as_version=4)
        prose = {cell.get("id"): set(prose_numbers(cell.source))
                 for cell in notebook.cells if cell.cell_type == "markdown"}
        for cell_id, (_, numbers) in cells.items():
            assert cell_id in prose, f"{name}: QUOTED lists cell {cell_id}, which is gone"
            stale = numbers - prose[cell_id]
            assert not stale, f"{name}, cell {cell_id}: QUOTED lists {sorted(stale)}, no longer in it"


def test_the_number_reader_reads_what_the_prose_writes():
    # The test above is only as good as its reader: check it on prose forms.
    assert prose_numbers(r"stops $1.5251$ m away. At 0.01 s, $\pi/8 \approx 0.3927$.") == [
        "1.5251", "0.01", "0.3927"]
    assert prose_numbers("ends at 0.3856.") == ["0.3856"]
    assert prose_numbers("### 8.1 Two walls\nas in section 8.2, doi:10.1109/TRO.2019.2920078") == []
    assert prose_numbers("matplotlib 3.11.2 and Python 3.11") == ["3.11"]
    assert "0.02" not in code_numbers(nbformat.v4.new_code_cell("print(0.0236)"))
