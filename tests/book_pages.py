"""The book's pages: which they are (as _toc.yml lists them), a local
server for the built site, and the browser tests' Chromium, server and
``Tab``. Shared by the browser tests and the benchmark."""
import contextlib
import functools
import http.server
import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path
import re
import threading
from urllib.parse import urlsplit

import yaml
from conftest import ROOT

# Debian's Chromium, never a browser download; without the background
# networking flags it tries to reach Google's hosts at every start.
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


def toc_pages(root=ROOT):
    """The pages of the book in order, as paths without suffix
    (``book/intro``, ``notebooks/...``): every ``file:`` and ``glob:`` entry."""
    toc = yaml.safe_load((root / "_toc.yml").read_text())
    pages = []

    def add(entry):
        if "file" in entry:
            pages.append(re.sub(r"\.(md|ipynb)$", "", entry["file"]))
        if "glob" in entry:
            for source in sorted(root.glob(entry["glob"])):
                if source.suffix in (".md", ".ipynb"):
                    pages.append(source.relative_to(root).with_suffix("").as_posix())
        for key in ("parts", "chapters", "sections", "subtrees", "entries"):
            for child in entry.get(key) or []:
                add(child)

    add({"file": toc["root"], **{k: v for k, v in toc.items() if k != "root"}})
    return pages


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):
        pass


class _QuietServer(http.server.ThreadingHTTPServer):
    daemon_threads = True

    def handle_error(self, request, client_address):
        pass  # a browser that drops a connection mid-file is not an error


@contextlib.contextmanager
def served(html_root):
    """Serve the folder html_root on 127.0.0.1 (a free port); yields its base
    URL, without a trailing slash."""
    handler = functools.partial(_QuietHandler, directory=str(html_root))
    server = _QuietServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


# ------------------------------------------------ browser tests: shared parts --
# The fixtures that use them (site, browser, tabs) are in tests/conftest.py.

INSTALL_CHROMIUM = "install Debian's chromium: apt-get install chromium"
LAPTOP = {"width": 1366, "height": 768}
PHONE = {"width": 390, "height": 844}
#: The laptop of the load figures (.ci/bench.py) and of the jumps' tests
#: (tests/browser/test_jumps.py): a taller view than LAPTOP's.
READING_LAPTOP = {"width": 1280, "height": 900}
# The reader's colour scheme (prefers-color-scheme), which the theme follows
# in its default "auto" mode.
SCHEMES = ["light", "dark"]
#: Every page of the book, in the order of _toc.yml.
PAGES = toc_pages()
#: A word the search must find on the pages that use it.
SEARCH_WORD = "quadratic"

# What may happen without failing a test, each with the reason it is harmless.
# Keys are regular expressions (re.search) on the URL or the message. The book
# is meant to work offline and cleanly, so all three are empty.
HARMLESS_EXTERNAL_REQUESTS = {}
HARMLESS_CONSOLE_ERRORS = {}
HARMLESS_PAGE_ERRORS = {}


def harmless(text, allowed):
    return any(re.search(pattern, text) for pattern in allowed)


#: The top-level sections, which dq8.css lets the browser skip out of view
#: (content-visibility) and dq8.js checks one at a time (DQ8Parts).
SECTIONS = ".bd-article > section > section"

#: Starts every replay of the page, as each starts when it comes near the
#: view (robots/viewer/replay.js), for what uses all of them at once.
START_EVERY_REPLAY = ("() => Promise.all([...document.querySelectorAll('div.dq8-replay')]"
                      ".map(div => window.DQ8Replay?.start?.(div))).then(() => true)")

#: True once dq8.js (DQ8Parts) has measured every section the browser
#: renders: none left to check, none rendered but still waiting.
PARTS_MEASURED = ("() => !window.DQ8Parts || (!DQ8Parts.running && DQ8Parts.pending.size === 0"
                  " && [...DQ8Parts.waiting].every(unit => !unit.firstElementChild"
                  "?.checkVisibility({contentVisibilityAuto: true})))")

#: Until the browser renders the element (its top-level section no longer
#: skipped), scrolls that section into view, a frame at a time: the
#: sections above it may take their real heights meanwhile and move it.
_TO_ITS_SECTION = """async (el) => {
  const section = el.closest('%s');
  const frame = () => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  for (let i = 0; section && i < 50 && !el.checkVisibility({contentVisibilityAuto: true}); i++) {
    section.scrollIntoView();
    await frame();
  }
}""" % SECTIONS
#: After two frames: the element is rendered and in the view.
_IN_VIEW = """async (el) => {
  await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  const box = el.getBoundingClientRect();
  return el.checkVisibility({contentVisibilityAuto: true}) && box.bottom > 0 && box.top < innerHeight;
}"""


def reach(locator):
    """Scroll ``locator`` into view as a reader comes to it: through its
    top-level section, which the browser renders as it comes into view, and
    then to the element, until it is rendered in the view. (A script's
    scroll straight to an element in a section the browser skips lands
    where the element would be, but the section may stay skipped at its
    placeholder height: another section is painted there, and a click lands
    on that. Seen under load: a fold's button clicked, the fold still
    closed.)"""
    for _ in range(10):
        locator.evaluate(_TO_ITS_SECTION)
        locator.scroll_into_view_if_needed()
        if locator.evaluate(_IN_VIEW):
            return
    raise AssertionError(f"{locator} could not be brought into view and rendered")


#: How long a page may take to load, typeset or draw before the test calls
#: it a hang [ms]. A guard, not a time anything must take (issue 27): on a
#: loaded 2-core machine the lesson took over 20 s to load.
HANG_MS = 120_000


class Tab:
    """One page opened in its own browser context, with everything it did.

    Every request is recorded; those that would leave 127.0.0.1 are recorded
    and aborted (so nothing waits on a network that is not there).
    """

    def __init__(self, browser, site, file, viewport, scheme="light"):
        self.file = file
        self.scheme = scheme        # the reader's prefers-color-scheme
        self.origin = site
        self.requests = []          # every URL the page asked for
        self.external = []          # those that leave 127.0.0.1
        self.failed = []            # local resources that did not answer 200
        self.console_errors = []
        self.page_errors = []
        self.context = browser.new_context(viewport=viewport, service_workers="block",
                                           color_scheme=scheme)
        self.context.set_default_timeout(HANG_MS)
        self.context.on("request", self._on_request)
        self.context.route("**/*", self._route)
        self.page = self.context.new_page()
        self.page.on("console", self._on_console)
        self.page.on("pageerror", lambda error: self.page_errors.append(str(error)))
        self.page.on("websocket", lambda ws: self._on_request_url(ws.url))
        self.page.on("response", self._on_response)
        self.url = f"{site}/{file}.html"
        self.response = self.page.goto(self.url, wait_until="load")
        self.ready_problems = self._settle()

    def _local(self, url):
        return url.startswith(self.origin + "/") or url == self.origin

    def _on_request_url(self, url):
        self.requests.append(url)
        if not self._local(url) and urlsplit(url).scheme not in ("data", "blob", "about"):
            self.external.append(url)

    def _on_request(self, request):
        self._on_request_url(request.url)

    def _route(self, route):
        if self._local(route.request.url):
            route.continue_()
        else:
            route.abort("blockedbyclient")

    def _on_response(self, response):
        if self._local(response.url) and response.status >= 400:
            self.failed.append(f"{response.status} {response.url}")

    def _on_console(self, message):
        if message.type == "error":
            where = message.location or {}
            self.console_errors.append(
                f"{message.text} (at {where.get('url', '?')}:{where.get('lineNumber', '?')})")

    def _settle(self):
        """Wait for what a reader waits for: MathJax, then the replays' first frames."""
        problems = []
        if self.page.evaluate("!!document.querySelector('script[src*=\"mathjax\" i]')"):
            try:
                self.page.wait_for_function(
                    "() => window.MathJax && MathJax.startup && MathJax.startup.promise",
                    timeout=HANG_MS)
                self.page.evaluate("() => MathJax.startup.promise.then(() => true)")
                # The math is typeset near the view (book/_ext/lazy_math.js):
                # the tests read all of the page's math, so all of it is typeset.
                self.page.evaluate("() => window.DQ8Math ? DQ8Math.typesetAll().then(() => true) : true")
            except Exception as error:  # noqa: BLE001
                problems.append(f"MathJax did not start: {error}")
        # A replay starts when it comes near the view (robots/viewer/replay.js);
        # the tests use every replay of the page, so all are started.
        self.page.evaluate(START_EVERY_REPLAY)
        # Each replay either draws, or (a browser without WebGL) shows its
        # keyframes instead: waiting for a frame that cannot come would only
        # wait out the hang guard.
        try:
            self.page.wait_for_function(
                "() => [...document.querySelectorAll('div.dq8-replay')].every("
                "div => (div.dq8Player && div.dq8Player.rendered > 0)"
                " || div.classList.contains('dq8-no-webgl'))", timeout=HANG_MS)
        except Exception as error:  # noqa: BLE001
            problems.append(f"a 3D replay never drew its first frame: {error}")
        if self.page.evaluate("() => !!document.createElement('canvas').getContext('webgl2')"
                              " && !!document.querySelector('div.dq8-replay.dq8-no-webgl')"):
            problems.append("a 3D replay said WebGL is missing in a browser that has it")
        return problems

    @contextlib.contextmanager
    def every_section_rendered(self):
        """Every top-level section rendered, as the reader sees each one once
        it is in view. dq8.css lets the browser skip the sections out of view
        (content-visibility): what reads the whole page at once (a full-page
        picture, an accessibility audit) would find them empty."""
        style = self.page.add_style_tag(
            content=f"{SECTIONS} {{ content-visibility: visible !important; }}")
        self.page.evaluate("() => new Promise(resolve => requestAnimationFrame("
                           "() => requestAnimationFrame(resolve)))")
        # ... and measured, as dq8.js does once a section is rendered (its
        # keyboard stops, its tables); a guard: HANG_MS. The style is this
        # test's, so the page is told, as a resize tells it: a section
        # rendered before keeps its remembered size (dq8.css, `auto`), and
        # forced visible nothing the page watches changes (neither its size
        # nor, the style no longer `auto`, its content-visibility state).
        self.page.evaluate("() => window.DQ8Parts?.checkAll()")
        self.page.wait_for_function(PARTS_MEASURED)
        try:
            yield
        finally:
            style.evaluate("(node) => node.remove()")

    def new_errors_since(self, mark):
        console, page = mark
        return (self.console_errors[console:], self.page_errors[page:])

    def mark(self):
        return (len(self.console_errors), len(self.page_errors))

    def close(self):
        self.context.close()


# ------------------------------------------------ JupyterLab, as make lab --

def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class JupyterServer:
    """``jupyter lab`` (or ``jupyter notebook``) of this environment on
    ``folder``, on 127.0.0.1, as ``make lab`` starts it: the kernels and the
    settings the environment ships (JUPYTER_PATH), the state of a new user
    (``workdir``). Use it as a context manager; ``base`` and ``token`` say
    where it answers."""

    def __init__(self, app, folder, workdir):
        venv = Path(sys.executable).parent
        self.port, self.token = free_port(), "dq8-test"
        self.base = f"http://127.0.0.1:{self.port}"
        expose = "LabApp" if app == "lab" else "JupyterNotebookApp"
        self.process = subprocess.Popen(
            [str(venv / "jupyter"), app, "--no-browser", "--allow-root", "--ip=127.0.0.1",
             f"--port={self.port}", f"--IdentityProvider.token={self.token}",
             f"--{expose}.expose_app_in_browser=True", f"--ServerApp.root_dir={folder}",
             f"--LabApp.workspaces_dir={workdir / 'workspaces'}"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            env=dict(os.environ, JUPYTER_PATH=str(venv.parent / "share" / "jupyter"),
                     JUPYTERLAB_SETTINGS_DIR=str(workdir / "settings")))
        for _ in range(240):
            try:
                urllib.request.urlopen(f"{self.base}/api?token={self.token}", timeout=2)
                return
            except OSError:
                time.sleep(0.5)
        self.close()
        raise RuntimeError(f"jupyter {app} did not answer on {self.base} within 2 minutes")

    def close(self):
        self.process.terminate()
        self.process.wait(timeout=30)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
