"""The lesson's claims one step away from where they were shown (issue 36):
every number the prose quotes from a run, with the run's start perturbed by
about 1e-9 rad, and every claim about how a run ends, on runs three times as
long. The registries, and why each entry is there, are in claims_lesson.py;
everything is run with the notebook's own cells (tests/notebook_cells.py).
"""
import re

import nbformat
import numpy as np
import pytest

from claims_lesson import (ENDINGS, EXTENDED_TIME, NOT_ENDINGS, NOT_FROM_A_RUN, PERTURBATION,
                           QUOTES, RUN_PROSE, SEEDS, STARTS, extended, nominal, perturbed)
from conftest import LESSON
from test_prose_numbers import NUMBER, code_numbers, prose_numbers

PROSE = {cell.get("id"): " ".join(cell.source.split())
         for cell in nbformat.read(LESSON, as_version=4).cells if cell.cell_type == "markdown"}


@pytest.fixture(scope="module")
def lesson():
    return nominal().namespace


@pytest.fixture(scope="module")
def neighbours():
    """The lesson run once per seed, every start perturbed: [(namespace, offsets)]."""
    return [(run.namespace, offsets) for run, offsets in map(perturbed, SEEDS)]


@pytest.fixture(scope="module")
def longer():
    return extended().namespace


def quote_id(quote):
    return f"{quote.cell}:{quote.text}"


def in_prose(cell, text):
    """Whether the prose cell writes the number `text` (whole, not a part of another)."""
    return re.search(rf"(?<![\d.]){re.escape(text)}(?![\d])", PROSE[cell]) is not None


# --- the registry is the prose's ---------------------------------------------

@pytest.mark.parametrize("quote", QUOTES, ids=quote_id)
def test_every_quote_is_in_its_cell_and_is_what_the_run_gives(quote, lesson):
    assert in_prose(quote.cell, quote.text), f"cell {quote.cell} no longer says {quote.text}"
    assert quote.printed(quote.value(lesson)) == quote.text


def test_every_number_the_prose_takes_from_a_run_is_registered():
    # A decimal number of the prose that a cell prints, and that no code cell
    # sets as a parameter, comes from a run: it must be a quote here, so that
    # the perturbed test sees it. (Integers are registered by hand.)
    notebook = nbformat.read(LESSON, as_version=4)
    parameters, printed = set(), set()
    for cell in notebook.cells:
        if cell.cell_type == "code":
            parameters |= set(NUMBER.findall(cell.source))
            printed |= code_numbers(cell) - set(NUMBER.findall(cell.source))
    registered = {(quote.cell, quote.text.lstrip("-")) for quote in QUOTES} | set(NOT_FROM_A_RUN)
    unregistered = [(cell.get("id"), number) for cell in notebook.cells
                    if cell.cell_type == "markdown" and cell.get("id") != "s9-01"
                    for number in prose_numbers(cell.source)
                    if number in printed and number not in parameters
                    and (cell.get("id"), number) not in registered]
    assert not unregistered, f"quote these in claims_lesson.QUOTES: {unregistered}"


@pytest.mark.parametrize("ending", ENDINGS, ids=lambda e: f"{e.cell}:{e.words[:40]}")
def test_every_ending_claim_is_in_its_cell(ending):
    assert " ".join(ending.words.split()) in PROSE[ending.cell], (
        f"cell {ending.cell} no longer says: {ending.words}")


ENDING_WORD = re.compile(r"\b(stops?|stopped|settles?|settled|keeps?|kept|never|ends?|ended|"
                         r"rests?|stays?|reaches|reached)\b(?! effector| of\b)", re.I)


@pytest.mark.parametrize("cell", RUN_PROSE)
def test_every_word_about_how_a_run_ends_is_registered(cell):
    # In the cells that describe runs, every "stops", "never", "ends", ...
    # lies inside an ending claim of the registry, or is listed as not one.
    spans = [(PROSE[cell].find(" ".join(words.split())), len(" ".join(words.split())))
             for c, words in [(e.cell, e.words) for e in ENDINGS] + list(NOT_ENDINGS) if c == cell]
    assert all(start >= 0 for start, _ in spans), f"{cell}: a registered phrase is gone"
    loose = [PROSE[cell][max(0, m.start() - 40):m.end() + 20]
             for m in ENDING_WORD.finditer(PROSE[cell])
             if not any(start <= m.start() < start + length for start, length in spans)]
    assert not loose, f"{cell}: register these in claims_lesson (ENDINGS or NOT_ENDINGS): {loose}"


# --- perturbed: the start moved by about 1e-9 rad ------------------------------

def test_every_start_is_perturbed_and_every_run_starts_there(lesson, neighbours):
    runs = {"stretched_q0": ("damping_sweep_q", "joint_limit_q", "limit_sweep_q"),
            "wall_q0": ("wall_q", "wall_sweep_q", "free_wall_q", "flipped_q"),
            "sphere_q0": ("sphere_q", "free_sphere_q")}
    assert set(runs) == set(STARTS.values())
    for namespace, offsets in neighbours:
        for start, names in runs.items():
            moved = namespace[start] - lesson[start]
            np.testing.assert_allclose(moved, offsets[start], rtol=0, atol=1e-16)
            assert 0.1 * PERTURBATION < np.abs(moved).max() < 10 * PERTURBATION
            for name in names:
                q = namespace[name]
                firsts = [run[0] for run in q.values()] if isinstance(q, dict) else [q[0]]
                for first in firsts:
                    np.testing.assert_array_equal(first, namespace[start])


@pytest.mark.parametrize("quote", [q for q in QUOTES if not q.sensitive], ids=quote_id)
def test_a_quoted_number_holds_to_its_digits_when_the_start_moves(quote, lesson, neighbours):
    value = quote.value(lesson)
    moved = [abs(quote.value(namespace) - value) for namespace, _ in neighbours]
    assert max(moved) <= 0.1 * quote.unit, (
        f"cell {quote.cell}'s {quote.text} moves by up to {max(moved):.3g} when the run starts "
        f"{PERTURBATION:g} rad away, more than a tenth of its last digit: print fewer digits, "
        f"or say in the prose that round-off sets it and mark it sensitive in claims_lesson")


@pytest.mark.parametrize("quote", [q for q in QUOTES if q.sensitive], ids=quote_id)
def test_a_number_set_by_round_off_is_called_so_and_is(quote, lesson, neighbours):
    assert quote.sensitive in PROSE[quote.cell], f"cell {quote.cell} must say '{quote.sensitive}'"
    value = quote.value(lesson)
    moved = [abs(quote.value(namespace) - value) for namespace, _ in neighbours]
    assert max(moved) >= quote.unit, (
        f"cell {quote.cell}'s {quote.text} holds when the start moves: it is not set by round-off")


def test_what_the_flipped_runs_share_holds_from_every_start(neighbours):
    # s8-22: "Up to the jump the four runs agree to every digit printed", the
    # QP meets every row, and the jump turns a joint by more than a turn:
    # from every perturbed start too (each with its own four runs).
    for namespace, _ in neighbours:
        runs = namespace["flipped_runs"]
        jumps = {int(np.argmax(np.abs(np.diff(q, axis=0)).max(axis=1) / 0.01 > 100)) for q, _ in runs}
        assert jumps == {87}, jumps
        for q_run, worst_row in runs:
            assert worst_row < 1e-9
            assert np.abs(q_run[88] - q_run[87]).max() > 2 * np.pi
            assert np.abs(np.diff(q_run, axis=0)).max() / 0.01 > 1000


# --- extended: three times as long -------------------------------------------

def test_the_extended_runs_are_three_times_as_long(longer):
    assert EXTENDED_TIME == 3 * 4.0
    for name in ("joint_limit_q", "wall_q", "free_wall_q", "flipped_q", "sphere_q", "free_sphere_q"):
        assert longer[name].shape == (1201, 7), name
    for name in ("damping_sweep_q", "limit_sweep_q", "wall_sweep_q"):
        assert {q.shape for q in longer[name].values()} == {(1201, 7)}, name


def test_the_extended_runs_are_the_runs_of_the_lesson(lesson, longer):
    # The first 4 s of each longer run are the lesson's run, exactly.
    for name in ("joint_limit_q", "wall_q", "sphere_q", "free_sphere_q"):
        np.testing.assert_array_equal(longer[name][:401], lesson[name], err_msg=name)
    for name in ("damping_sweep_q", "limit_sweep_q", "wall_sweep_q"):
        for key, q in lesson[name].items():
            np.testing.assert_array_equal(longer[name][key][:401], q, err_msg=f"{name}[{key}]")
    # And the lesson's own 12 s continuation of lambda^2 = 10 is this run's end.
    np.testing.assert_allclose(longer["damping_sweep_distance"][10.0][-1], lesson["slow_distance"][-1],
                               atol=1e-9)


@pytest.mark.parametrize("ending", ENDINGS, ids=lambda e: f"{e.cell}:{e.words[:40]}")
def test_how_a_run_ends_holds_on_a_run_three_times_as_long(ending, longer):
    try:
        ending.holds(longer)
    except AssertionError as failure:
        raise AssertionError(f"cell {ending.cell} says \"{ending.words}\", which a "
                             f"{EXTENDED_TIME:g} s run contradicts: {failure}") from None
