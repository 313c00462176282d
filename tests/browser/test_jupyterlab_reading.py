"""The lesson and the homework solutions read in JupyterLab as in the book.

The reader copies are written the way ``make lab`` writes them (the same
command, ``book/_ext/reader_copies.py DEST``), and JupyterLab is started on
that folder as ``make lab`` starts it, on 127.0.0.1, with every request that
would leave the machine aborted. For each notebook:

- every markdown cell is rendered (the test scrolls to each, since JupyterLab
  draws cells lazily) and none shows raw MyST;
- the math is typeset by MathJax, with no TeX left as text and no error;
- the page is idle once loaded (DOM mutations in 5 s below a small bound:
  the re-render loop of jupyterlab-myst makes thousands) and the notebook is
  not marked as modified;
- Run All completes with no error.

In the lesson, an exercise is a titled box whose solution is folded and
opens on a click, and a warning says so in its title, with an icon and the
word, unlike an exercise; JupyterLab follows the browser's colour scheme
(the adaptive theme of the settings ``make setup`` ships), light or dark.
One admonition, one warning and one exercise are saved as screenshots in
both themes (``_build/screenshots/``). Jupyter Notebook 7 is checked too:
the same copies, rendered, with no raw MyST.
"""
import re
import subprocess
import sys
from pathlib import Path

import pytest
from book_pages import JupyterServer
from conftest import LESSON, NOTEBOOKS_DIR, ROOT, SCREENSHOTS, SOLUTIONS_NOTEBOOK

CONVERTER = ROOT / "book" / "_ext" / "reader_copies.py"
VENV = Path(sys.executable).parent
READER_NOTEBOOKS = [path.relative_to(NOTEBOOKS_DIR).as_posix() for path in (LESSON, SOLUTIONS_NOTEBOOK)]
# What MyST looks like when plain Markdown shows it as text.
RAW_MYST = [":::", "{cite", "{exercise", "{admonition", "{solution", "{math}`", "{doc}`",
            ":class:", ":label:"]
# DOM mutations in 5 s of the idle page, once every cell has been drawn.
# Measured here: 0 to 16 (the file browser's running mark); while
# jupyterlab-myst re-renders the lesson, 1,200 to 25,000 (book/running.md).
IDLE_MUTATIONS = 200
RUN_ALL_TIMEOUT_MS = 300_000
MIN_CONTRAST = 4.5      # WCAG AA, for body text

# The contrast ratio of an element's text with the background it is drawn on
# (the nearest ancestor that paints one).
_TEXT_CONTRAST = """(element) => {
  const luminance = colour => { const [r, g, b] = colour.match(/[\\d.]+/g).slice(0, 3).map(Number)
      .map(v => { v /= 255; return v <= 0.03928 ? v / 12.92 : Math.pow((v + 0.055) / 1.055, 2.4); });
    return 0.2126 * r + 0.7152 * g + 0.0722 * b; };
  const text = element.querySelector('p:last-child') || element;
  let painted = element;
  while (painted && /rgba\\(0, 0, 0, 0\\)|transparent/.test(getComputedStyle(painted).backgroundColor))
    painted = painted.parentElement;
  const a = luminance(getComputedStyle(text).color), b = luminance(getComputedStyle(painted).backgroundColor);
  return (Math.max(a, b) + 0.05) / (Math.min(a, b) + 0.05);
}"""


@pytest.fixture(scope="module")
def reader_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("lab")
    result = subprocess.run([sys.executable, CONVERTER, folder], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    for relative in READER_NOTEBOOKS:
        assert (folder / relative).is_file(), f"make lab's command wrote no {relative}"
    return folder


@pytest.fixture(scope="module")
def lab(reader_folder, tmp_path_factory):
    with JupyterServer("lab", reader_folder, tmp_path_factory.mktemp("lab-state")) as server:
        yield server


class Page:
    """One notebook opened in a fresh browser context; records what leaves 127.0.0.1."""

    def __init__(self, browser, server, url):
        self.external, self.errors = [], []
        self.context = browser.new_context(viewport={"width": 1280, "height": 900})
        self.context.set_default_timeout(60_000)
        self.context.route("**/*", self._route)
        self.base = server.base
        self.page = self.context.new_page()
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.goto(f"{server.base}{url}?token={server.token}&reset", timeout=120_000)
        self.page.wait_for_function(
            "() => window.jupyterapp && jupyterapp.shell.currentWidget"
            " && jupyterapp.shell.currentWidget.content && jupyterapp.shell.currentWidget.content.widgets"
            " && jupyterapp.shell.currentWidget.context.isReady", timeout=120_000)

    def _route(self, route):
        if route.request.url.startswith(self.base + "/"):
            route.continue_()
        else:
            self.external.append(route.request.url)
            route.abort()

    def evaluate(self, script, arg=None):
        return self.page.evaluate(script, arg)

    def close(self):
        self.context.close()


_WAIT_KERNEL_IDLE = """() => { const w = jupyterapp.shell.currentWidget;
  const k = w.sessionContext && w.sessionContext.session && w.sessionContext.session.kernel;
  return k && k.status === 'idle'; }"""

_IDLE_MUTATIONS = """() => new Promise(done => { let count = 0;
  const observer = new MutationObserver(records => { count += records.length; });
  observer.observe(document.body, {subtree: true, childList: true, attributes: true, characterData: true});
  setTimeout(() => { observer.disconnect(); done(count); }, 5000); })"""

# Scrolls to every markdown cell and returns what each shows once rendered.
_RENDER_EVERY_MARKDOWN_CELL = """async () => {
  const notebook = jupyterapp.shell.currentWidget.content;
  const shown = [];
  for (let i = 0; i < notebook.widgets.length; i++) {
    const cell = notebook.widgets[i];
    if (cell.model.type !== 'markdown') continue;
    await notebook.scrollToItem(i, 'start');
    // Up to 60 s a cell (1200 x 50 ms): a hang guard, not a time to render in.
    for (let t = 0; t < 1200 && !(cell.rendered && cell.node.querySelector('.jp-RenderedMarkdown')
                                 && cell.node.querySelector('.jp-RenderedMarkdown').childElementCount); t++)
      await new Promise(r => setTimeout(r, 50));
    const rendered = cell.node.querySelector('.jp-RenderedMarkdown');
    // MathJax typesets asynchronously: wait until no $ delimiter is left.
    for (let t = 0; t < 1200 && rendered && /\\$[^$]+\\$/.test(rendered.innerText); t++)
      await new Promise(r => setTimeout(r, 50));
    const copy = rendered ? rendered.cloneNode(true) : null;
    if (copy) copy.querySelectorAll('mjx-container').forEach(m => m.replaceWith('[math]'));
    shown.push({id: cell.model.id, rendered: !!(cell.rendered && rendered),
                text: copy ? copy.textContent : '', math: rendered ? rendered.querySelectorAll('mjx-container').length : 0,
                mathErrors: rendered ? rendered.querySelectorAll('mjx-merror').length : 0});
  }
  return shown;
}"""


def _open(browser, server, relative, app="lab"):
    url = f"/lab/tree/{relative}" if app == "lab" else f"/notebooks/{relative}"
    page = Page(browser, server, url)
    page.page.wait_for_function(_WAIT_KERNEL_IDLE, timeout=120_000)
    page.page.wait_for_timeout(2000)    # what the page does once, after the kernel is ready
    return page


def _check_reads_as_in_the_book(cells, source):
    problems = []
    for cell in cells:
        where = f"{source} cell {cell['id']}"
        if not cell["rendered"] or not cell["text"].strip():
            problems.append(f"{where} was not rendered")
        for raw in RAW_MYST:
            if raw in cell["text"]:
                problems.append(f"{where} shows raw MyST {raw!r}: ...{cell['text'][cell['text'].find(raw) - 40:][:120]!r}")
        for tex in ("\\boldsymbol", "\\frac", "\\begin", "$"):
            if tex in cell["text"]:
                problems.append(f"{where} shows TeX that was not typeset ({tex!r})")
        if cell["mathErrors"]:
            problems.append(f"{where}: {cell['mathErrors']} MathJax errors")
    return problems


@pytest.mark.parametrize("relative", READER_NOTEBOOKS)
def test_notebook_reads_as_in_the_book_and_runs(browser, lab, relative):
    page = _open(browser, lab, relative)
    try:
        cells = page.evaluate(_RENDER_EVERY_MARKDOWN_CELL)
        assert cells, f"{relative} has no markdown cell"
        problems = _check_reads_as_in_the_book(cells, relative)
        assert not problems, "\n".join(problems)
        assert sum(cell["math"] for cell in cells) > 20, f"{relative}: hardly any typeset math"
        # Loaded: every cell drawn once. Back at the top, the page must rest.
        page.evaluate("() => jupyterapp.shell.currentWidget.content.scrollToItem(0, 'start')")
        page.page.wait_for_timeout(1000)
        mutations = page.evaluate(_IDLE_MUTATIONS)
        assert mutations < IDLE_MUTATIONS, f"{relative}: {mutations} DOM mutations in 5 s of an idle page"
        assert page.evaluate("() => jupyterapp.shell.currentWidget.context.model.dirty") is False, \
            f"{relative} is marked as modified right after opening"
        # No news prompt, no update check: the settings make setup ships
        # (the Makefile's LAB_SETTINGS); both would fetch from the internet.
        toasts = page.evaluate("() => [...document.querySelectorAll('.Toastify__toast')]"
                               ".map(toast => toast.innerText)")
        assert not toasts, f"{relative}: JupyterLab shows the notifications {toasts}"

        page.evaluate("() => jupyterapp.commands.execute('notebook:run-all-cells')")
        page.page.wait_for_function(
            """() => { const w = jupyterapp.shell.currentWidget;
                 const k = w.sessionContext.session.kernel;
                 const code = w.content.widgets.filter(c => c.model.type === 'code');
                 return k.status === 'idle' && code.every(c => c.model.executionCount !== null); }""",
            timeout=RUN_ALL_TIMEOUT_MS, polling=1000)
        errors = page.evaluate(
            """() => jupyterapp.shell.currentWidget.content.widgets
                 .filter(c => c.model.type === 'code')
                 .flatMap(c => { const o = c.model.outputs; const found = [];
                   for (let i = 0; i < o.length; i++) { const out = o.get(i).toJSON();
                     if (out.output_type === 'error') found.push(c.model.id + ': ' + out.ename + ': ' + out.evalue); }
                   return found; })""")
        assert not errors, f"Run All of {relative} raised: {errors}"
        assert not page.external, f"{relative} asked the network for {page.external}"
        assert not page.errors, f"console errors with {relative}: {page.errors}"
    finally:
        page.close()


def _scheme(page, scheme):
    """The browser's colour scheme changes; JupyterLab's theme follows it."""
    page.page.emulate_media(color_scheme=scheme)
    light = "true" if scheme == "light" else "false"
    page.page.wait_for_function(f"() => document.body.dataset.jpThemeLight === '{light}'", timeout=60_000)
    page.page.wait_for_timeout(500)    # the theme's style sheet applied: for the screenshots


def _box(page, title_start):
    """The rendered box whose bold title starts with the text title_start."""
    return page.page.locator(".jp-RenderedMarkdown blockquote").filter(
        has=page.page.locator("strong", has_text=re.compile("^" + re.escape(title_start))))


def test_exercise_is_a_titled_box_with_its_solution_folded(browser, lab):
    page = _open(browser, lab, READER_NOTEBOOKS[0])
    try:
        page.evaluate(_RENDER_EVERY_MARKDOWN_CELL)
        exercise = _box(page, "Exercise 1 (")
        assert exercise.count() == 1, "no box titled 'Exercise 1 (...)'"
        exercise.scroll_into_view_if_needed()
        assert exercise.is_visible()
        solution = page.page.locator(".jp-RenderedMarkdown details").filter(
            has=page.page.locator("summary", has_text=re.compile(r"^Solution to Exercise 1 \(")))
        assert solution.count() == 1, "no fold titled 'Solution to Exercise 1 ...'"
        code = solution.locator("pre").first
        assert solution.get_attribute("open") is None and not code.is_visible(), \
            "the solution is shown before it is asked for"
        admonition = _box(page, "ℹ Note: Where this lesson comes from")
        assert admonition.count() == 1, "the note 'Where this lesson comes from' is not a titled box"
        # Not colour alone: a warning's title has the icon and the word, an exercise's has neither.
        warning = _box(page, "⚠ Warning")
        assert warning.count() >= 2, "the lesson's warnings are not titled '⚠ Warning'"
        titles = page.page.locator(".jp-RenderedMarkdown blockquote > p:first-child > strong").all_inner_texts()
        exercises = [t for t in titles if t.startswith("Exercise ")]
        assert exercises and not any(t.startswith(("⚠", "ℹ")) for t in exercises)
        assert page.evaluate("() => document.body.dataset.jpThemeLight") == "true", \
            "JupyterLab is not light in a browser that prefers light"

        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        contrasts = {}
        for suffix in ("light", "dark"):
            _scheme(page, suffix)
            warning.first.scroll_into_view_if_needed()
            warning.first.screenshot(path=str(SCREENSHOTS / f"jupyterlab-warning-{suffix}.png"))
            admonition.scroll_into_view_if_needed()
            admonition.screenshot(path=str(SCREENSHOTS / f"jupyterlab-admonition-{suffix}.png"))
            exercise.scroll_into_view_if_needed()
            cell = page.page.locator(".jp-MarkdownCell").filter(has=exercise)
            cell.screenshot(path=str(SCREENSHOTS / f"jupyterlab-exercise-{suffix}.png"))
            page.page.locator(".jp-MarkdownCell").filter(has=solution).screenshot(
                path=str(SCREENSHOTS / f"jupyterlab-solution-folded-{suffix}.png"))
            contrasts[suffix] = {"exercise": exercise.evaluate(_TEXT_CONTRAST),
                                 "admonition": admonition.evaluate(_TEXT_CONTRAST),
                                 "warning": warning.first.evaluate(_TEXT_CONTRAST)}
        low = {theme: c for theme, c in contrasts.items() if min(c.values()) < MIN_CONTRAST}
        assert not low, f"boxes whose text contrast is below {MIN_CONTRAST} (WCAG AA): {low}"

        solution.locator("summary").click()
        code.wait_for(state="visible", timeout=60_000)   # a hang guard, not a time
        assert page.evaluate("() => jupyterapp.shell.currentWidget.context.model.dirty") is False, \
            "opening a solution marked the notebook as modified"
    finally:
        page.close()


def test_notebook_7_shows_the_reader_copies_without_raw_myst(browser, reader_folder, tmp_path):
    with JupyterServer("notebook", reader_folder, tmp_path) as server:
        for relative in READER_NOTEBOOKS:
            page = _open(browser, server, relative, app="notebook")
            try:
                assert page.evaluate("() => jupyterapp.shell.currentWidget.context.model.dirty") is False
                cells = page.evaluate(_RENDER_EVERY_MARKDOWN_CELL)
                problems = _check_reads_as_in_the_book(cells, f"Notebook 7: {relative}")
                assert not problems, "\n".join(problems)
                if relative == READER_NOTEBOOKS[0]:
                    assert _box(page, "Exercise 1 (").count() == 1
                    folds = page.page.locator(".jp-RenderedMarkdown details")
                    assert folds.count() >= 1 and all(
                        folds.nth(k).get_attribute("open") is None for k in range(folds.count()))
                assert not page.external, f"Notebook 7 asked the network for {page.external}"
            finally:
                page.close()
