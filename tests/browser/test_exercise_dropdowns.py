"""The lesson's exercises in the built book, in Chromium: every solution is
a sphinx-exercise dropdown, hidden when the page loads and shown when the
reader clicks it. Run ``make book`` first; ``make test`` does both."""
import os

import pytest
from book_pages import CHROMIUM, CHROMIUM_ARGS, served
from conftest import HTML, LESSON as LESSON_NOTEBOOK, ROOT

from robots import exercises

LESSON = LESSON_NOTEBOOK.relative_to(ROOT).with_suffix(".html").as_posix()
EXERCISES = len(exercises.exercises(exercises.LESSON))     # from the checks' registry


@pytest.fixture(scope="module")
def lesson_page():
    if not (HTML / LESSON).is_file():
        pytest.fail(f"{HTML / LESSON} is missing: build the book first with `make book`.")
    if not os.access(CHROMIUM, os.X_OK):
        pytest.fail(f"No Chromium at {CHROMIUM}: install Debian's chromium.")
    from playwright.sync_api import sync_playwright
    with served(HTML) as base, sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1366, "height": 768})
        page.goto(f"{base}/{LESSON}")
        page.wait_for_load_state("networkidle")
        yield page
        browser.close()


def test_every_exercise_is_numbered_and_has_a_dropdown_solution(lesson_page):
    titles = lesson_page.locator("div.exercise p.admonition-title").all_inner_texts()
    assert [t.split(" (")[0] for t in titles] == [f"Exercise {k}" for k in range(1, EXERCISES + 1)]
    assert lesson_page.locator("div.solution.dropdown").count() == EXERCISES


def test_solutions_are_hidden_until_clicked(lesson_page):
    for index in range(EXERCISES):
        solution = lesson_page.locator("div.solution.dropdown").nth(index)
        code = solution.locator("pre").first
        assert not code.is_visible(), f"solution {index + 1} is shown before it is asked for"
        solution.locator("button.toggle-button").click()
        code.wait_for(state="visible", timeout=60_000)   # a hang guard, not a time
