"""Where WebGL is missing, and on paper, each replay shows its strip of
keyframes (book/_ext/keyframes.py, book/_static/dq8-keyframes.css).

A Chromium started with its 3D APIs disabled has no WebGL at all: every
replay of every page with replays must then say so, show its strip, and load
its image. On a normal page printed (print media emulated), the strips show
and the players' views and controls are hidden. Waits are on conditions."""
import pytest

from book_pages import CHROMIUM, CHROMIUM_ARGS, LAPTOP, PAGES, Tab
from conftest import HTML

REPLAY_PAGES = [file for file in PAGES if (HTML / f"{file}.html").is_file()
                and 'class="dq8-replay"' in (HTML / f"{file}.html").read_text(errors="replace")] \
    if (HTML / "index.html").is_file() else PAGES


@pytest.fixture(scope="module")
def browser_without_webgl(browser):
    """A second Chromium with its 3D APIs off, from the same Playwright as
    the ``browser`` fixture (one Playwright per thread)."""
    chromium = browser.browser_type.launch(
        executable_path=CHROMIUM, headless=True,
        args=CHROMIUM_ARGS + ["--disable-3d-apis", "--disable-webgl"])
    try:
        yield chromium
    finally:
        chromium.close()


STRIPS = """() => [...document.querySelectorAll('div.dq8-replay')].map((replay) => {
  const figure = replay.querySelector('figure.dq8-keyframes');
  const img = figure && figure.querySelector('img');
  return {noWebGL: replay.classList.contains('dq8-no-webgl'),
          shown: Boolean(figure) && getComputedStyle(figure).display !== 'none',
          view: [...replay.querySelectorAll('.dq8-replay-view')]
                  .some((v) => getComputedStyle(v).display !== 'none'),
          loaded: Boolean(img) && img.complete && img.naturalWidth > 0,
          caption: figure ? figure.textContent : ''};
})"""


def test_pages_with_replays_are_found():
    assert len(REPLAY_PAGES) >= 3, REPLAY_PAGES


@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_without_webgl_every_replay_shows_its_keyframes(browser_without_webgl, site, file):
    tab = Tab(browser_without_webgl, site, file, LAPTOP)
    try:
        page = tab.page
        assert page.evaluate("() => !document.createElement('canvas').getContext('webgl2')"
                             " && !document.createElement('canvas').getContext('webgl')"), \
            "this Chromium still has WebGL: the test would show nothing"
        page.wait_for_function("() => [...document.querySelectorAll('div.dq8-replay')]"
                               ".every((r) => r.classList.contains('dq8-no-webgl'))")
        # Lazy images load as they come near the view: scroll each into view.
        count = page.evaluate("() => document.querySelectorAll('div.dq8-replay').length")
        for index in range(count):
            page.evaluate("(i) => document.querySelectorAll('figure.dq8-keyframes')[i]"
                          ".scrollIntoView()", index)
            page.wait_for_function(
                "(i) => { const img = document.querySelectorAll('figure.dq8-keyframes img')[i];"
                " return img && img.complete && img.naturalWidth > 0; }", arg=index)
        strips = page.evaluate(STRIPS)
        assert strips and all(s["noWebGL"] and s["shown"] and s["loaded"] for s in strips), strips
        assert all("Keyframes of the replay at t = 0.00 s" in s["caption"] for s in strips)
        assert not tab.page_errors, tab.page_errors
        text = page.evaluate("() => document.querySelector('.dq8-replay-error').textContent")
        assert "WebGL is not available" in text and "keyframes" in text
    finally:
        tab.close()


@pytest.mark.parametrize("file", REPLAY_PAGES[:1])
def test_printed_every_replay_is_its_strip(browser, site, file):
    tab = Tab(browser, site, file, LAPTOP)
    try:
        screen = tab.page.evaluate(STRIPS)
        assert screen and not any(s["shown"] for s in screen), \
            "on screen, with WebGL, the strips must stay hidden"
        tab.page.emulate_media(media="print")
        printed = tab.page.evaluate(STRIPS)
        assert all(s["shown"] and not s["view"] for s in printed), printed
    finally:
        tab.close()
