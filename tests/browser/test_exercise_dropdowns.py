"""The lesson's exercises in the built book, in Chromium: every solution is
a sphinx-exercise dropdown, hidden when the page loads and shown when the
reader clicks it: on its button, or anywhere on its title bar, the title's
text included (book/_static/dq8-folds.js), with no page error and without
leaving the place. Run ``make book`` first; ``make test`` does both."""
import os

import pytest
from book_pages import CHROMIUM, CHROMIUM_ARGS, reach, served
from conftest import HTML, LESSON as LESSON_NOTEBOOK, ROOT, SCREENSHOTS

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
        # Guards against a hang only: the lesson takes 15 to 20 s to load on
        # a loaded 2-core machine (issue 26), more under heavier load.
        page.set_default_timeout(180_000)
        page.errors = []
        page.on("pageerror", lambda error: page.errors.append(str(error)))
        page.goto(f"{base}/{LESSON}")
        page.wait_for_load_state("networkidle")
        yield page
        browser.close()


def test_every_exercise_is_numbered_and_has_a_dropdown_solution(lesson_page):
    # Their text, not innerText: a section out of view is not rendered
    # (dq8.css: content-visibility), and innerText is the rendered text.
    titles = [" ".join(t.split()) for t in
              lesson_page.locator("div.exercise p.admonition-title").all_text_contents()]
    assert [t.split(" (")[0] for t in titles] == [f"Exercise {k}" for k in range(1, EXERCISES + 1)]
    assert lesson_page.locator("div.solution.dropdown").count() == EXERCISES


def test_solutions_are_hidden_until_clicked(lesson_page):
    for index in range(EXERCISES):
        solution = lesson_page.locator("div.solution.dropdown").nth(index)
        code = solution.locator("pre").first
        assert not code.is_visible(), f"solution {index + 1} is shown before it is asked for"
        reach(solution)
        solution.locator("button.toggle-button").click()
        code.wait_for(state="visible", timeout=60_000)   # a hang guard, not a time


# Where on a title bar a reader clicks: its text (the link back to the
# exercise, which fills most of the bar), its plain words, the bar's padding.
_TITLE_PARTS_JS = """(title) => {
  const box = title.getBoundingClientRect();
  const link = title.querySelector('a');
  const words = [...title.childNodes].find(n => n.nodeType === Node.TEXT_NODE && n.textContent.trim());
  const middle = (r) => ({x: r.left + r.width / 2, y: r.top + r.height / 2});
  const range = document.createRange();
  if (words) range.selectNodeContents(words);
  return {link: link ? middle(link.getBoundingClientRect()) : null,
          words: words ? middle(range.getBoundingClientRect()) : null,
          padding: {x: box.left + 4, y: box.top + box.height / 2}};
}"""


def test_a_solution_opens_from_anywhere_on_its_title_bar(lesson_page):
    page = lesson_page
    for index in range(EXERCISES):
        solution = page.locator("div.solution.dropdown").nth(index)
        title = solution.locator("p.admonition-title")
        code = solution.locator("pre").first
        reach(title)
        parts = title.evaluate(_TITLE_PARTS_JS)
        assert parts["link"], f"solution {index + 1}: its title has no link text to click"
        for part in ("link", "words", "padding"):
            if parts[part] is None:
                continue
            parts = title.evaluate(_TITLE_PARTS_JS)   # the page may have moved
            url, errors = page.url, len(page.errors)
            hidden = not code.is_visible()
            page.mouse.click(parts[part]["x"], parts[part]["y"])
            code.wait_for(state="visible" if hidden else "hidden", timeout=60_000)   # hang guard
            assert page.url == url, f"solution {index + 1}: a click on its title's {part} left for {page.url}"
            assert page.errors[errors:] == [], \
                f"solution {index + 1}: a click on its title's {part} raised {page.errors[errors:]}"
            if index == 0 and part == "link" and hidden:
                SCREENSHOTS.mkdir(parents=True, exist_ok=True)
                solution.screenshot(path=str(SCREENSHOTS / "solution-opened-from-its-title.png"))
        if code.is_visible():
            solution.locator("button.toggle-button").click()
            code.wait_for(state="hidden", timeout=60_000)   # a hang guard, not a time
