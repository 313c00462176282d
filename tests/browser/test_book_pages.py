"""The built book, read in Chromium as a reader reads it.

Every page of ``_toc.yml`` is served from ``_build/html`` on 127.0.0.1 and
opened in Debian's Chromium (through Playwright, never a downloaded browser).
For each page the tests check that it loads without JavaScript or console
errors and without asking anything of the network, in light and in dark mode,
that its math is typeset, that its images load and its internal links
resolve, that the launch, download and repository buttons point where
``_config.yml`` says, that it shows one search field and the search finds
pages, and that at phone width nothing runs off the screen; they save a
laptop and a phone screenshot, light and dark, into ``_build/screenshots``.
Issue 26's reading traps: citations read author-year as in the reader copies
and land on the page's own reference list; the starter zip downloads from
section 9 and from the solutions page, whose statement link lands on section
9; Binder opens the reader copy; search summaries are text, the magnifier
clear of the query, a result lands on its section with the words marked;
tables on a phone break lines between words only (wide ones become cards).
The 3D replays are played and turned in ``tests/browser/test_replay_player.py``; the
browser, the server and the ``Tab`` that records what a page did are shared,
in ``tests/book_pages.py``.

Run ``make book`` first; ``make test`` does both.
"""
import functools
import json
import re
import struct
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
import yaml
from book_pages import (HARMLESS_CONSOLE_ERRORS, HARMLESS_EXTERNAL_REQUESTS,
                        HARMLESS_PAGE_ERRORS, LAPTOP, PAGES, PHONE, SCHEMES, SEARCH_WORD,
                        SECTIONS, HANG_MS, PARTS_MEASURED, Tab, harmless as _harmless, reach)
from conftest import HTML, ROOT, SCREENSHOTS



# ---------------------------------------------------------------- the book --

def _config():
    return yaml.safe_load((ROOT / "_config.yml").read_text())


_STEMS = [Path(f).name for f in PAGES]
SHOT_NAMES = {f: (Path(f).name if _STEMS.count(Path(f).name) == 1 else f.replace("/", "-"))
              for f in PAGES}


def _is_notebook(file):
    return (ROOT / f"{file}.ipynb").is_file()


def _source_markdown(file):
    """The prose of a page's source, without its code blocks and inline code."""
    if _is_notebook(file):
        cells = json.loads((ROOT / f"{file}.ipynb").read_text())["cells"]
        text = "\n\n".join("".join(c["source"]) for c in cells
                           if c["cell_type"] == "markdown")
    else:
        text = (ROOT / f"{file}.md").read_text()
    # Fenced blocks go, except math directives.
    text = re.sub(r"^[ \t]*(`{3,}|~{3,})(?![ \t]*\{math\})[^\n]*\n.*?^[ \t]*\1[ \t]*$", "",
                  text, flags=re.S | re.M)
    return re.sub(r"`[^`\n]+`", "", text)


_MATH_IN_SOURCE = re.compile(
    r"\$\$|\$[^$\s](?:[^$\n]*[^$\s])?\$(?!\d)|\{math\}|\\begin\{|\\\(|\\\[")


def _source_has_math(file):
    return bool(_MATH_IN_SOURCE.search(_source_markdown(file)))


def _repository():
    """(url, org, repo, branch, path prefix) from ``repository:`` in _config.yml."""
    repository = _config().get("repository") or {}
    url = (repository.get("url") or "").rstrip("/")
    match = re.fullmatch(r"https://github\.com/([^/]+)/([^/]+?)(?:\.git)?", url)
    assert match, f"repository.url in _config.yml is not a GitHub repository: {url!r}"
    prefix = (repository.get("path_to_book") or "").strip("/")
    return url, match[1], match[2], repository.get("branch") or "main", prefix


@functools.lru_cache(maxsize=None)
def _ids_in(html_file):
    """Every id (and a@name) in a built HTML file."""
    class Collector(HTMLParser):
        def __init__(self):
            super().__init__()
            self.ids = set()

        def handle_starttag(self, tag, attrs):
            for name, value in attrs:
                if value and (name == "id" or (name == "name" and tag == "a")):
                    self.ids.add(value)

    collector = Collector()
    collector.feed(Path(html_file).read_text(errors="replace"))
    return frozenset(collector.ids)


def _png_size(path):
    with open(path, "rb") as png:
        head = png.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    return struct.unpack(">II", head[16:24])


def _where(file):
    return f"page {file} ({file}.html)"


# ------------------------------------------------------------------- pages --

def test_toc_lists_pages():
    assert PAGES, "_toc.yml lists no page"
    for file in PAGES:
        assert _is_notebook(file) or (ROOT / f"{file}.md").is_file(), \
            f"_toc.yml lists {file}, which is neither {file}.ipynb nor {file}.md"


_COLOURS_JS = r"""
() => {
  // Relative luminance (WCAG) of a computed rgb()/rgba() colour.
  const luminance = css => {
    const [r, g, b] = css.match(/[\d.]+/g).slice(0, 3).map(Number).map(c => {
      c /= 255;
      return c <= 0.03928 ? c / 12.92 : ((c + 0.055) / 1.055) ** 2.4;
    });
    return 0.2126 * r + 0.7152 * g + 0.0722 * b;
  };
  const article = document.querySelector('article.bd-article');
  return {
    theme: document.documentElement.dataset.theme,
    mode: document.documentElement.dataset.mode,
    background: luminance(getComputedStyle(document.body).backgroundColor),
    text: luminance(getComputedStyle(article).color),
  };
}
"""


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("file", PAGES)
def test_page_loads_without_errors(tabs, file, scheme):
    tab = tabs(file, scheme=scheme)
    assert tab.response is not None and tab.response.status == 200, \
        f"{_where(file)}: the server answered {tab.response and tab.response.status}"
    assert (HTML / f"{file}.html").is_file()
    heading = tab.page.locator("article.bd-article h1").first
    assert heading.count() == 1 and heading.inner_text().strip(), \
        f"{_where(file)}: no article with a title"
    problems = list(tab.ready_problems)
    problems += [f"JavaScript error: {e}" for e in tab.page_errors
                 if not _harmless(e, HARMLESS_PAGE_ERRORS)]
    problems += [f"console error: {e}" for e in tab.console_errors
                 if not _harmless(e, HARMLESS_CONSOLE_ERRORS)]
    problems += [f"missing from the site: {e}" for e in tab.failed]
    assert not problems, (f"{_where(file)} did not load cleanly in {scheme} mode:\n"
                          + "\n".join(problems))
    # The theme follows the reader's colour scheme: the page is drawn in it.
    colours = tab.page.evaluate(_COLOURS_JS)
    assert colours["mode"] == "auto" and colours["theme"] == scheme, (
        f"{_where(file)}: a reader who prefers {scheme} gets theme "
        f"{colours['theme']!r} in mode {colours['mode']!r} (html_context.default_mode "
        f"in _config.yml should be auto)")
    dark_page = colours["background"] < colours["text"]
    assert dark_page == (scheme == "dark"), (
        f"{_where(file)} in {scheme} mode draws text of luminance {colours['text']:.2f} "
        f"on a background of {colours['background']:.2f}")


def test_theme_switcher_cycles_light_dark_auto(browser, site):
    """The theme's switcher sets the mode a reader picks, and the next page keeps it."""
    tab = Tab(browser, site, PAGES[0], LAPTOP, "light")
    try:
        switch = tab.page.locator("button.theme-switch-button").first
        seen = []
        for _ in range(3):
            switch.click()
            seen.append(tab.page.evaluate(
                "() => [document.documentElement.dataset.mode, "
                "document.documentElement.dataset.theme]"))
        modes = [mode for mode, _ in seen]
        assert sorted(modes) == ["auto", "dark", "light"], \
            f"three clicks on the theme switcher gave the modes {modes}"
        for mode, theme in seen:
            assert theme == ("light" if mode == "auto" else mode), \
                f"in mode {mode} the page is drawn {theme} (the reader prefers light)"
        while tab.page.evaluate("document.documentElement.dataset.mode") != "dark":
            switch.click()
        tab.page.goto(f"{site}/{PAGES[-1]}.html", wait_until="load")
        theme = tab.page.evaluate("document.documentElement.dataset.theme")
        assert theme == "dark", f"dark mode picked on {PAGES[0]} gave {theme!r} on {PAGES[-1]}"
        errors = tab.console_errors + tab.page_errors
        assert not errors, "errors while switching modes:\n" + "\n".join(errors)
    finally:
        tab.close()


# Readers download every page: the performance targets of the course.
# (Each replay's own data has its limit, 150 kB, in tests/browser/test_replay_player.py.)
PAGE_LIMIT_BYTES = 4_000_000        # a page with all it loads, uncompressed

_LOADED_BYTES_JS = """() => [...performance.getEntriesByType('navigation'),
                            ...performance.getEntriesByType('resource')]
                           .reduce((sum, entry) => sum + entry.decodedBodySize, 0)"""


@pytest.mark.parametrize("file", PAGES)
def test_page_stays_light(tabs, file):
    tab = tabs(file)   # a fresh browser context: nothing comes from a cache
    loaded = tab.page.evaluate(_LOADED_BYTES_JS)
    assert 0 < loaded <= PAGE_LIMIT_BYTES, (
        f"{_where(file)} loads {loaded / 1e6:.2f} MB, over {PAGE_LIMIT_BYTES / 1e6:g} MB")


@pytest.mark.parametrize("file", PAGES)
def test_no_request_leaves_127_0_0_1(tabs, file):
    external = []
    for viewport in (LAPTOP, PHONE):
        tab = tabs(file, viewport)
        assert tab.url in tab.requests, "the request recorder saw nothing"
        external += [f"{url} (at {viewport['width']} px)" for url in tab.external
                     if not _harmless(url, HARMLESS_EXTERNAL_REQUESTS)]
    assert not external, (
        f"{_where(file)} asks the network for (the book must work offline; "
        f"blocked here):\n" + "\n".join(dict.fromkeys(external)))


_MATH_STATE_JS = r"""
() => {
  const mathElements = [...document.querySelectorAll('.math')];
  const untypeset = mathElements.filter(e => !e.querySelector('mjx-container'))
    .map(e => e.textContent.trim().slice(0, 100));
  const errors = [...document.querySelectorAll('mjx-merror, [data-mjx-error]')]
    .map(e => (e.getAttribute('data-mjx-error') || e.textContent).slice(0, 100));
  const undefinedMacros = [];
  if (window.MathJax && MathJax.startup && MathJax.startup.document) {
    for (const item of MathJax.startup.document.math) {
      if (!item.root || !item.root.walkTree) continue;
      item.root.walkTree(node => {
        if (node.isKind('merror')) errors.push('merror in: ' + String(item.math).slice(0, 100));
        if (node.isKind('mtext') && node.attributes.get('mathcolor') === 'red') {
          const text = node.childNodes.map(c => c.getText ? c.getText() : '').join('');
          if (text.startsWith('\\')) undefinedMacros.push(text + ' in: ' + String(item.math).slice(0, 100));
        }
      });
    }
  }
  // Raw TeX left in the text a reader sees (code is allowed to show TeX).
  const skip = 'pre, code, kbd, samp, script, style, textarea, mjx-container, .highlight, .cell_input';
  const rawTex = /\$\$|\\(?:begin|end)\{|\\[A-Za-z]{2,}|\\[()\[\]]/;
  const raw = [];
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let node = walker.nextNode(); node; node = walker.nextNode()) {
    const parent = node.parentElement;
    if (!parent || parent.closest(skip)) continue;
    const match = node.data.match(rawTex);
    if (match) {
      const at = Math.max(0, match.index - 40);
      raw.push(node.data.slice(at, match.index + 60).replace(/\s+/g, ' ').trim());
    }
  }
  return {
    mathElements: mathElements.length,
    containers: document.querySelectorAll('mjx-container').length,
    mathjax: !!(window.MathJax && MathJax.startup),
    untypeset, errors, undefinedMacros, raw,
  };
}
"""


@pytest.mark.parametrize("file", PAGES)
def test_math_is_typeset(tabs, file):
    state = tabs(file).page.evaluate(_MATH_STATE_JS)
    where = _where(file)
    if _source_has_math(file) or state["mathElements"]:
        assert state["mathjax"], f"{where} has math but MathJax did not run"
        assert state["containers"] > 0, f"{where} has math but none was typeset"
    problems = ([f"not typeset: {m}" for m in state["untypeset"]]
                + [f"MathJax error: {m}" for m in dict.fromkeys(state["errors"])]
                + [f"undefined macro (shown in red): {m}" for m in state["undefinedMacros"]]
                + [f"raw TeX in the text: {m}" for m in state["raw"]])
    assert not problems, f"{where}: math not rendered as it should be:\n" + "\n".join(problems)


_IMAGES_JS = r"""
async () => {
  const images = [...document.images];
  images.forEach(img => { img.loading = 'eager'; });
  await Promise.all(images.map(img => img.complete ? null : new Promise(done => {
    img.addEventListener('load', done, {once: true});
    img.addEventListener('error', done, {once: true});
    setTimeout(done, 60000);   // a hang guard, not a time an image must load in
  })));
  return images.map(img => ({
    src: (img.getAttribute('src') || '(no src)').slice(0, 120), id: img.id, alt: img.alt,
    ok: img.complete && img.naturalWidth > 0,
  }));
}
"""


@pytest.mark.parametrize("file", PAGES)
def test_images_load(tabs, file):
    images = tabs(file).page.evaluate(_IMAGES_JS)
    broken = [f"{i['src']} (id={i['id']!r}, alt={i['alt']!r})" for i in images if not i["ok"]]
    assert not broken, f"{_where(file)}: images that did not load:\n" + "\n".join(broken)
    built = (HTML / f"{file}.html").read_text(errors="replace").count("<img")
    assert len(images) >= built, f"{_where(file)}: {built} <img> in the HTML, {len(images)} in the page"


@pytest.mark.parametrize("file", PAGES)
def test_internal_links_resolve(tabs, file):
    tab = tabs(file)
    links = tab.page.evaluate(
        "() => [...document.querySelectorAll('a[href]')].map(a => "
        "({href: a.href, raw: a.getAttribute('href'), text: a.textContent.trim().slice(0, 60)}))")
    site = urlsplit(tab.origin)
    problems, checked = [], {}
    internal = 0
    for link in links:
        target = urlsplit(link["href"])
        if target.scheme not in ("http", "https") or target.netloc != site.netloc:
            continue
        if link["raw"] == "#":
            continue  # a theme control, not a link to a place
        internal += 1
        path = unquote(target.path).lstrip("/")
        on_disk = (HTML / path).resolve()
        if on_disk.is_dir():
            on_disk = on_disk / "index.html"
        label = f"{link['raw']!r} ({link['text']!r})"
        if HTML.resolve() not in on_disk.parents or not on_disk.is_file():
            problems.append(f"{label}: no {path or 'index.html'} in the site")
            continue
        if target.path not in checked:
            checked[target.path] = tab.context.request.get(
                f"{tab.origin}{target.path}").status
        if checked[target.path] != 200:
            problems.append(f"{label}: the server answered {checked[target.path]}")
        if target.fragment:
            fragment = unquote(target.fragment)
            if on_disk.suffix != ".html" or fragment not in _ids_in(on_disk):
                problems.append(f"{label}: no element with id {fragment!r} in "
                                f"{on_disk.relative_to(HTML.resolve())}")
    assert internal > 0, f"{_where(file)} has no link to the rest of the book"
    assert not problems, f"{_where(file)}: broken internal links:\n" + "\n".join(problems)


_BUTTONS_JS = r"""
() => {
  const links = sel => [...document.querySelectorAll(sel)].map(a => a.getAttribute('href'));
  const visible = sel => { const e = document.querySelector(sel); return !!e && e.checkVisibility(); };
  return {
    repository: links('a.btn-source-repository-button'),
    issues: links('a.btn-source-issues-button'),
    launch: links('.dropdown-launch-buttons a[href]'),
    launchVisible: visible('.dropdown-launch-buttons > button'),
    download: [...document.querySelectorAll('a.btn-download-source-button')].map(a => a.href),
    downloadVisible: visible('.dropdown-download-buttons > button'),
    sourceVisible: visible('.dropdown-source-buttons > button'),
  };
}
"""


@pytest.mark.parametrize("file", PAGES)
def test_launch_download_and_repository_buttons(tabs, file):
    tab = tabs(file)
    buttons = tab.page.evaluate(_BUTTONS_JS)
    url, org, repo, branch, prefix = _repository()
    problems = []
    if not buttons["sourceVisible"]:
        problems.append("no repository button in the header")
    if [h.rstrip("/") for h in buttons["repository"]] != [url]:
        problems.append(f"the repository button links to {buttons['repository']}, not {url} "
                        f"(repository.url in _config.yml)")
    if not buttons["issues"] or not all(h.startswith(f"{url}/issues/new") for h in buttons["issues"]):
        problems.append(f"the issue button links to {buttons['issues']}, not {url}/issues/new")
    suffix = ".ipynb" if _is_notebook(file) else ".md"
    expected = HTML / "_sources" / f"{file}{suffix}"
    offered = [HTML / unquote(u.path).lstrip("/") for u in map(urlsplit, buttons["download"])
               if u.netloc == urlsplit(tab.origin).netloc]
    if not buttons["downloadVisible"] or expected not in offered:
        problems.append(f"the download button offers {buttons['download']}, "
                        f"not _sources/{file}{suffix}")
    elif not expected.is_file():
        problems.append(f"the download button offers _sources/{file}{suffix}, which is missing")
    elif suffix == ".ipynb" and not json.loads(expected.read_text()).get("cells"):
        problems.append(f"the offered _sources/{file}{suffix} is not a notebook")
    if _is_notebook(file):
        # Colab opens the reader copy (plain Markdown, book/_ext/reader_copies.py),
        # which CI publishes on the reader-copies branch, at its path in notebooks/;
        # Binder opens it in lab/, where the repository's .binder/postBuild writes the
        # copies (tests/notebooks/test_reader_copies.py runs it).
        reader_copy = Path(file).relative_to("notebooks").with_suffix(".ipynb").as_posix()
        binder = (f"https://mybinder.org/v2/gh/{org}/{repo}/{branch}"
                  f"?urlpath=lab/tree/lab/{reader_copy}")
        colab = (f"https://colab.research.google.com/github/{org}/{repo}/blob/reader-copies/"
                 f"{reader_copy}")
        if not buttons["launchVisible"]:
            problems.append("no launch button in the header")
        for service, link in (("Binder", binder), ("Colab", colab)):
            if link not in buttons["launch"]:
                problems.append(f"no {service} launch link {link}; the launch links are "
                                f"{buttons['launch']}")
    assert not problems, f"{_where(file)}: header buttons wrong:\n" + "\n".join(problems)


# The search: one field on every page (the theme pair once showed a second
# one in an empty header band, sphinx-book-theme#986), and it finds pages.
_VISIBLE_SEARCH_FIELDS_JS = r"""
() => [...document.querySelectorAll(
    'input[type="search"], input[name="q"], form[role="search"], .search-button__button')]
  .filter(e => {
    const box = e.getBoundingClientRect();
    return e.checkVisibility({opacityProperty: true, visibilityProperty: true}) &&
           box.width > 0 && box.height > 0 && box.right > 0 && box.left < window.innerWidth;
  })
  .map(e => `${e.tagName.toLowerCase()}.${e.className.trim().split(/\s+/).join('.')} at ` +
            `(${Math.round(e.getBoundingClientRect().x)}, ${Math.round(e.getBoundingClientRect().y)})`)
"""


@pytest.mark.parametrize("viewport", [LAPTOP, PHONE], ids=["laptop", "phone"])
@pytest.mark.parametrize("file", PAGES)
def test_one_search_field(tabs, file, viewport):
    page = tabs(file, viewport).page
    fields = page.evaluate(_VISIBLE_SEARCH_FIELDS_JS)
    assert len(fields) == 1, (
        f"{_where(file)} at {viewport['width']} px shows {len(fields)} search fields, "
        f"not one:\n" + "\n".join(fields))
    band = page.evaluate("() => [...document.querySelectorAll('#pst-header')]"
                         ".map(e => e.getBoundingClientRect().height)")
    assert not any(band), (f"{_where(file)} at {viewport['width']} px has the theme's "
                           f"header band across the top ({band} px high)")


@pytest.mark.parametrize("viewport", [LAPTOP, PHONE], ids=["laptop", "phone"])
def test_search_finds_pages(browser, site, viewport):
    """A reader types a word into the search field and gets the pages that use it."""
    expected = {f"{file}.html" for file in PAGES
                if re.search(rf"\b{SEARCH_WORD}\b", _source_markdown(file), re.I)}
    assert expected, f"no page of the book says {SEARCH_WORD!r}: pick another SEARCH_WORD"
    tab = Tab(browser, site, PAGES[0], viewport)
    try:
        page = tab.page
        [field] = [f for f in page.locator(".search-button__button").all() if f.is_visible()]
        field.click()
        query = page.locator('#pst-search-dialog input[name="q"]')
        query.wait_for(state="visible")
        query.fill(SEARCH_WORD)
        query.press("Enter")
        page.wait_for_url(f"**/search.html?q={SEARCH_WORD}*")
        page.locator("#search-results p.search-summary").wait_for()
        page.wait_for_function(
            "() => /finished/i.test(document.querySelector('#search-results').innerText)")
        found = page.evaluate(
            "() => [...document.querySelectorAll('#search-results ul.search li a')]"
            ".map(a => new URL(a.href).pathname)")
        found = {unquote(path).lstrip("/") for path in found}
        assert expected <= found, (
            f"searching {SEARCH_WORD!r} at {viewport['width']} px found {sorted(found)}, "
            f"not the pages that say it: {sorted(expected - found)}")
        errors = tab.console_errors + tab.page_errors
        assert not errors, "errors while searching:\n" + "\n".join(errors)
    finally:
        tab.close()


#: Taller than any gap between a page's blocks: rows of one colour this tall
#: in a full-page picture are a part of the page left undrawn (a section the
#: browser skipped, a replay without its frame) [px].
BLANK_BAND_PX = 1500


def _longest_blank_band(path):
    """The tallest run of picture rows that are each of one colour [px]."""
    import numpy as np
    from PIL import Image

    Image.MAX_IMAGE_PIXELS = None    # our own picture: the lesson's is over 90 megapixels
    with Image.open(path) as image:
        rows = np.asarray(image.convert("L"), dtype=np.int16)
    plain = np.ptp(rows, axis=1) <= 2
    longest = run = 0
    for row_is_plain in plain:
        run = run + 1 if row_is_plain else 0
        longest = max(longest, run)
    return longest


_OVERFLOW_JS = r"""
() => {
  const width = window.innerWidth;
  const offenders = [];
  const selector = 'mjx-container[display="true"], div.math, pre, div.highlight, table, ' +
                   '.cell_output, img, .dq8-replay, article.bd-article';
  for (const el of document.querySelectorAll(selector)) {
    if (!el.checkVisibility()) continue;
    const box = el.getBoundingClientRect();
    if (box.width === 0) continue;
    let scroller = null, overflow = 'visible';
    for (let a = el; a && a !== document.body && a !== document.documentElement; a = a.parentElement) {
      const o = getComputedStyle(a).overflowX;
      if (o !== 'visible') { scroller = a; overflow = o; break; }
    }
    const shown = scroller ? scroller.getBoundingClientRect() : box;
    const name = el.tagName.toLowerCase() + (el.className && typeof el.className === 'string'
      ? '.' + el.className.trim().split(/\s+/).join('.') : '');
    const text = (el.textContent || el.getAttribute('src') || '').replace(/\s+/g, ' ').trim().slice(0, 60);
    if (shown.left < -1 || shown.right > width + 1) {
      offenders.push(`${name} spans ${Math.round(shown.left)}..${Math.round(shown.right)} px ` +
                     `of a ${width} px screen: ${text}`);
    } else if (scroller && (overflow === 'hidden' || overflow === 'clip') &&
               (box.right > shown.right + 1 || box.left < shown.left - 1)) {
      offenders.push(`${name} is cut off (overflow-x: ${overflow}, not scrollable): ${text}`);
    }
  }
  // Whatever else widens the page or is cut off: the innermost elements past
  // the right edge that no scrolling box holds. Looked for even when the page
  // is no wider than the screen: a top-level section clips what overflows it
  // (dq8.css: content-visibility contains its paint), so such an element
  // would be cut off without widening the page.
  {
    const wide = [...document.body.querySelectorAll('*')].filter(e => {
      if (e.getBoundingClientRect().right <= width + 1 || !e.checkVisibility()) return false;
      for (let a = e; a && a !== document.body; a = a.parentElement) {
        const style = getComputedStyle(a);
        if (style.position === 'fixed') return false;  // does not widen the page
        if (a !== e && style.overflowX !== 'visible') return false;
      }
      return true;
    });
    for (const e of wide.filter(e => !wide.some(o => o !== e && e.contains(o))).slice(0, 8)) {
      offenders.push(`${e.tagName.toLowerCase()}.${String(e.className).trim().split(/\s+/).join('.')} ` +
                     `reaches ${Math.round(e.getBoundingClientRect().right)} px: ` +
                     (e.textContent || '').replace(/\s+/g, ' ').trim().slice(0, 60));
    }
  }
  return {scrollWidth: document.documentElement.scrollWidth, width, offenders};
}
"""


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("file", PAGES)
def test_screenshots_and_phone_width(tabs, file, scheme):
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    name = SHOT_NAMES[file]
    for label, viewport in (("laptop", LAPTOP), ("phone", PHONE)):
        tab = tabs(file, viewport, scheme)
        shot = SCREENSHOTS / f"{name}-{label}-{scheme}.png"
        # A full-page shot of the lesson (65,000 px tall, every replay drawn at
        # once in software WebGL) took 8 s on a quiet machine and more than
        # the default 20 s under CI's load: a picture for people, not a budget.
        with tab.every_section_rendered():     # a full-page picture, as read in turn
            tab.page.screenshot(path=str(shot), full_page=True, timeout=120_000)
        width, height = _png_size(shot)
        assert height >= viewport["height"] * 0.9 and width >= viewport["width"], \
            f"{_where(file)}: the {label} screenshot in {scheme} mode is {width}x{height}"
        band = _longest_blank_band(shot)
        assert band < BLANK_BAND_PX, (
            f"{_where(file)}: the {label} screenshot in {scheme} mode has {band} px of rows "
            f"of one colour: part of the page was not drawn")
    phone = tabs(file, PHONE, scheme)
    state = phone.page.evaluate(_OVERFLOW_JS)
    assert state["scrollWidth"] <= state["width"] + 1, (
        f"{_where(file)} is {state['scrollWidth']} px wide on a {state['width']} px phone "
        f"screen: the reader must scroll the whole page sideways.\n" + "\n".join(state["offenders"]))
    assert not state["offenders"], (
        f"{_where(file)} at {PHONE['width']} px: blocks run off the screen:\n"
        + "\n".join(state["offenders"]))
    width, _ = _png_size(SCREENSHOTS / f"{name}-phone-{scheme}.png")
    assert width == PHONE["width"], f"{_where(file)}: the phone screenshot is {width} px wide"



# ------------------------------------------------------------- citations --

def _reader_copies():
    import importlib.util

    spec = importlib.util.spec_from_file_location("reader_copies", ROOT / "book" / "_ext" / "reader_copies.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_CITATIONS_JS = r"""
() => [...document.querySelectorAll('article.bd-article span.bibtex-citation')].map(span => ({
  text: span.textContent.replace(/\s+/g, ' ').trim(),
  links: [...span.querySelectorAll('a[href]')].map(a => a.href),
}))
"""


@pytest.mark.parametrize("file", [f for f in PAGES if _is_notebook(f)] + [PAGES[0]])
def test_citations_are_author_year_and_land_on_the_pages_own_reference_list(tabs, file):
    """Every citation reads (Author, year[, Eq. N]) as the reader copy writes
    it, and each of its links lands on an entry of this page's own list."""
    tab = tabs(file)
    citations = tab.page.evaluate(_CITATIONS_JS)
    prose = tab.page.evaluate(
        "() => { const a = document.querySelector('article.bd-article').cloneNode(true);"
        " a.querySelectorAll('pre, code, .cell_output, .highlight, .math, mjx-container, script')"
        ".forEach(e => e.remove()); return a.textContent; }")
    numbered = re.findall(r".{0,40}\[\d+(?:, Eqs?\.[^\]]*)?\].{0,20}", prose)
    assert not numbered, f"{_where(file)} still cites by number: {numbered}"
    if not citations:
        assert not _is_notebook(file) or "{cite" not in _source_markdown(file), \
            f"{_where(file)} cites in its source but shows no citation"
        return
    problems = []
    for citation in citations:
        if not re.fullmatch(r"\((?:[^()]+, \d{4}[^;()]*)(?:; [^()]+, \d{4}[^;()]*)*\)"
                            r"|[^()]+ \(\d{4}[^()]*\)", citation["text"]):
            problems.append(f"{citation['text']!r} is not author-year")
        for link in citation["links"]:
            target = urlsplit(link)
            if target.path != urlsplit(tab.url).path:
                problems.append(f"{citation['text']!r} leaves the page for {target.path}")
                continue
            entry = tab.page.locator(f"[id='{target.fragment}']")
            if entry.count() != 1 or not entry.evaluate("e => !!e.closest('div.citation, .citation-list')"):
                problems.append(f"{citation['text']!r} links to #{target.fragment}, no entry of a list here")
    assert not problems, f"{_where(file)}:\n" + "\n".join(problems)
    if _is_notebook(file):
        # The same words as in the reader copy, citation by citation.
        rc = _reader_copies()
        context = rc.Context(ROOT / f"{file}.ipynb", rc.load_bibliography(), rc.published_site())
        expected = [rc._citation(role, body.strip(), context) for role, body in
                    re.findall(r"\{(cite(?::[pt])?)\}`([^`]+)`", _source_markdown_with_roles(file))]
        assert [c["text"] for c in citations] == expected, \
            f"{_where(file)}: the book's citations differ from the reader copy's"


def _source_markdown_with_roles(file):
    cells = json.loads((ROOT / f"{file}.ipynb").read_text())["cells"]
    return "\n\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "markdown")


def test_a_citation_lands_on_the_lessons_own_reference_list(browser, site):
    lesson = next(f for f in PAGES if f.endswith("dq8_optimization_based_robot_control"))
    tab = Tab(browser, site, lesson, LAPTOP)
    try:
        link = tab.page.locator("article.bd-article span.bibtex-citation a").first
        reach(link)
        link.click()
        tab.page.wait_for_url(re.compile(r"#"))
        assert urlsplit(tab.page.url).path == urlsplit(tab.url).path, f"the citation left for {tab.page.url}"
        fragment = urlsplit(tab.page.url).fragment
        entry = tab.page.locator(f"[id='{fragment}']")
        tab.page.wait_for_function(
            "(id) => { const r = document.getElementById(id).getBoundingClientRect();"
            " return r.top >= 0 && r.top < innerHeight; }", arg=fragment)
        heading = entry.evaluate("e => e.closest('section').querySelector('h2, h1').textContent")
        assert "References" in heading, f"the citation landed under {heading!r}"
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        tab.page.screenshot(path=str(SCREENSHOTS / "citation-landing.png"))
        assert not tab.page_errors, tab.page_errors
    finally:
        tab.close()


# ------------------------------------------------------ the homework's links --

def _page(suffix):
    return next(f for f in PAGES if f.endswith(suffix))


@pytest.mark.parametrize("suffix", ["dq8_optimization_based_robot_control", "book/solutions"])
def test_the_starter_zip_downloads_from_section_9_and_the_solutions_page(browser, site, suffix):
    import zipfile

    file = _page(suffix)
    tab = Tab(browser, site, file, LAPTOP)
    try:
        link = tab.page.locator("article.bd-article a.download[href$='dq8_homework_starter.zip']")
        assert link.count() >= 1, f"{_where(file)} offers no starter zip"
        if suffix.startswith("dq8_"):
            section = link.first.evaluate("a => a.closest('section[id]').querySelector('h2').textContent")
            assert "Homework" in section, f"the lesson's starter link is under {section!r}, not section 9"
        reach(link.first)
        with tab.page.expect_download() as download:
            link.first.click()
        path = download.value.path()
        names = {Path(n).name for n in zipfile.ZipFile(path).namelist()}
        for needed in ("vs050_plane_constraints.py", "vs050_entry_sphere_constraint.py",
                       "homework_tolerances.py", "README.txt"):
            assert needed in names, f"the starter zip from {_where(file)} lacks {needed}"
        # The reader copy links to the same file of the published book.
        if suffix.startswith("dq8_"):
            rc = _reader_copies()
            copy = rc.reader_notebook(ROOT / f"{file}.ipynb", site=rc.published_site())
            built = urlsplit(link.first.evaluate("a => a.href")).path.lstrip("/")
            assert any(f"]({rc.published_site()}{built})" in c.source for c in copy.cells), \
                f"the reader copy does not link to {built}"
    finally:
        tab.close()


def test_the_statement_links_land_on_section_9(browser, site):
    tab = Tab(browser, site, _page("book/solutions"), LAPTOP)
    try:
        link = tab.page.get_by_role("link", name=re.compile("section 9", re.I))
        assert link.count() == 1, "the solutions page has no link to the statement, section 9"
        link.click()
        tab.page.wait_for_url(re.compile(r"dq8_optimization_based_robot_control\.html#"))
        fragment = urlsplit(tab.page.url).fragment
        heading = tab.page.evaluate(
            "(id) => { const e = document.getElementById(id);"
            " return (e.closest('section') || e).querySelector('h2').textContent; }", fragment)
        assert heading.startswith("9. Homework"), f"the statement link lands on {heading!r}"
    finally:
        tab.close()


# ------------------------------------------------------------- the search --

def _search(tab, word):
    page = tab.page
    [field] = [f for f in page.locator(".search-button__button").all() if f.is_visible()]
    field.click()
    query = page.locator('#pst-search-dialog input[name="q"]')
    query.wait_for(state="visible")
    query.fill(word)
    query.press("Enter")
    page.wait_for_url(f"**/search.html?q={word}*")
    page.wait_for_function(
        "() => /finished/i.test(document.querySelector('#search-results').innerText)")
    # Each result's summary is fetched after it is listed.
    page.wait_for_function(
        "() => [...document.querySelectorAll('#search-results ul.search li')]"
        ".every(li => li.querySelector('p.context'))")


_RAW_TEX = re.compile(r"\\[A-Za-z]{2,}|\\[()\[\]]|\$\$")


@pytest.mark.parametrize("viewport", [LAPTOP, PHONE], ids=["laptop", "phone"])
def test_search_results_read_as_text_and_the_icon_leaves_the_query_clear(browser, site, viewport):
    tab = Tab(browser, site, PAGES[0], viewport)
    try:
        _search(tab, SEARCH_WORD)
        results = tab.page.evaluate(
            "() => [...document.querySelectorAll('#search-results ul.search li')].map(li => ({"
            "  href: li.querySelector('a').href, summary: li.querySelector('p.context').textContent}))")
        assert results
        problems = []
        for result in results:
            summary = result["summary"]
            if _RAW_TEX.search(summary):
                problems.append(f"{result['href']}: TeX source in {summary[:160]!r}")
            if SEARCH_WORD not in summary.lower():
                problems.append(f"{result['href']}: the summary does not show the word: {summary[:160]!r}")
        assert not problems, "\n".join(problems)
        # The icon of the search field on the results page is left of the text.
        overlap = tab.page.evaluate("""() => [...document.querySelectorAll('form.bd-search')]
          .filter(form => form.checkVisibility()).map(form => {
            const icon = form.querySelector('i, svg').getBoundingClientRect();
            const input = form.querySelector('input');
            const padding = parseFloat(getComputedStyle(input).paddingLeft);
            return {icon: icon.right, text: input.getBoundingClientRect().left + padding};
          })""")
        assert overlap, "no search field on the results page"
        assert all(o["icon"] <= o["text"] for o in overlap), f"the magnifier covers the query: {overlap}"
        if viewport is LAPTOP:
            SCREENSHOTS.mkdir(parents=True, exist_ok=True)
            tab.page.screenshot(path=str(SCREENSHOTS / "search-results.png"))
    finally:
        tab.close()


def test_a_search_result_lands_on_its_section_with_the_word_highlighted(browser, site):
    tab = Tab(browser, site, PAGES[0], LAPTOP)
    try:
        word = "incision"       # said deep in the lesson, not in its opening
        _search(tab, word)
        lesson = tab.page.locator("#search-results ul.search li a[href*='dq8_optimization_based_robot_control']").first
        href = lesson.get_attribute("href")
        assert urlsplit(href).fragment, f"the lesson's result links to its top: {href}"
        # ?highlight=: the words are marked however often results are opened
        # (Sphinx's own record of them is used up by the first page opened).
        assert f"highlight={word}" in urlsplit(href).query, f"the result does not carry the words: {href}"
        tab.page.evaluate("() => localStorage.clear()")
        lesson.click()
        tab.page.wait_for_url(re.compile(r"dq8_optimization_based_robot_control\.html"))
        fragment = urlsplit(tab.page.url).fragment
        tab.page.wait_for_function(
            "(id) => { const s = document.getElementById(id);"
            " return s && s.querySelectorAll('span.highlighted').length > 0; }", arg=fragment)
        tab.page.wait_for_function(
            "(id) => { const r = document.getElementById(id).getBoundingClientRect();"
            " return r.top < innerHeight && r.bottom > 0; }", arg=fragment)
        reach(tab.page.locator(f"[id='{fragment}'] span.highlighted").first)
        SCREENSHOTS.mkdir(parents=True, exist_ok=True)
        tab.page.screenshot(path=str(SCREENSHOTS / "search-result-landing.png"))
        assert not tab.page_errors, tab.page_errors
    finally:
        tab.close()


# ------------------------------------------------------------ phone tables --

_TABLE_WORDS_JS = r"""
() => {
  const problems = [];
  for (const table of document.querySelectorAll('article.bd-article table')) {
    if (!table.checkVisibility()) continue;
    const column = (table.closest('.pst-scrollable-table-container') || table.parentElement).clientWidth;
    if (table.getBoundingClientRect().width > column + 1)
      problems.push(`a table is ${Math.round(table.getBoundingClientRect().width)} px wide in a ${column} px column`);
    const walker = document.createTreeWalker(table, NodeFilter.SHOW_TEXT);
    for (let node = walker.nextNode(); node; node = walker.nextNode()) {
      if (node.parentElement.closest('mjx-container')) continue;
      // A word: letters between spaces and hyphens (a line may break after
      // the hyphen of "point-to-plane", never inside "model").
      for (const word of node.data.matchAll(/[^\s\-\u2010-\u2014]+/g)) {
        const range = document.createRange();
        range.setStart(node, word.index);
        range.setEnd(node, word.index + word[0].length);
        const rects = [...range.getClientRects()].filter(r => r.width > 0);
        const lines = new Set(rects.map(r => Math.round(r.top)));
        // A word wider than its cell's line may break (nothing else fits it).
        const cell = node.parentElement.closest('td, th') || table;
        const width = rects.reduce((sum, r) => sum + r.width, 0);
        if (lines.size > 1 && width <= cell.clientWidth)
          problems.push(`"${word[0]}" is split over ${lines.size} lines`);
      }
    }
  }
  return {tables: document.querySelectorAll('article.bd-article table').length,
          stacked: document.querySelectorAll('table.dq8-stacked').length, problems};
}
"""


def test_every_section_rendered_holds_after_the_page_checked_again(browser, site):
    """What reads the whole page (every_section_rendered) can do so again
    after the page re-checked its sections (a font loaded, a resize) while
    those rendered before were skipped: once it waited out its guard
    (a CI run), as nothing the page watches changes when they are shown again."""
    tab = Tab(browser, site, "book/intro", PHONE)
    try:
        with tab.every_section_rendered():
            pass
        tab.page.evaluate("() => new Promise(resolve => requestAnimationFrame("
                          "() => requestAnimationFrame(resolve)))")
        tab.page.evaluate("() => DQ8Parts.checkAll()")          # as loadingdone does
        tab.page.wait_for_function("() => !DQ8Parts.running && DQ8Parts.pending.size === 0")
        assert tab.page.evaluate("() => DQ8Parts.waiting.size") > 0, (
            "no section of the page waits to be shown: the case is not set up")
        tab.page.set_default_timeout(15_000)
        with tab.every_section_rendered():
            assert tab.page.evaluate("() => DQ8Parts.waiting.size") == 0
    finally:
        tab.close()


@pytest.mark.parametrize("file", PAGES)
def test_phone_tables_wrap_between_words_and_fit(tabs, file):
    tab = tabs(file, PHONE)
    with tab.every_section_rendered():      # each table as the reader finds it
        state = tab.page.evaluate(_TABLE_WORDS_JS)
    assert not state["problems"], (f"{_where(file)} at {PHONE['width']} px:\n"
                                   + "\n".join(dict.fromkeys(state["problems"])))


def test_the_performance_tables_are_cards_on_a_phone_and_tables_on_a_laptop(tabs):
    file = _page("book/performance")
    phone, laptop = tabs(file, PHONE), tabs(file, LAPTOP)
    # Each table as it is once the reader reaches it (a table of a section
    # the browser skips is measured when that section is shown: dq8.js).
    with phone.every_section_rendered():
        assert phone.page.evaluate(_TABLE_WORDS_JS)["stacked"] >= 2, \
            "the performance page's wide tables are not laid out as cards on a phone"
    with laptop.every_section_rendered():
        assert laptop.page.evaluate(_TABLE_WORDS_JS)["stacked"] == 0, \
            "tables are cards on a laptop"
    # Each card's cells show their column's heading.
    labelled = phone.page.evaluate(
        "() => [...document.querySelectorAll('table.dq8-stacked td:not(:first-child)')]"
        ".every(td => td.dataset.heading || !td.textContent.trim())")
    assert labelled, "a card's cell has no heading"
    table = phone.page.locator("table.dq8-stacked").first
    reach(table)
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    table.screenshot(path=str(SCREENSHOTS / "performance-table-phone.png"))


# ------------------------------------------- layout, a section at a time --
# dq8.css lets the browser skip the layout of the top-level sections out of
# view, and dq8.js (DQ8Parts) reads sizes one section per task, only in the
# sections rendered, in place of the theme's whole-page pass
# (book/performance.md: no task over 200 ms).

_STOPS_JS = """() => {
  const scrolls = el => el.scrollWidth > el.clientWidth || el.scrollHeight > el.clientHeight;
  const wrong = [];
  let scrolling = 0, checked = 0;
  for (const el of document.querySelectorAll('article.bd-article :is(pre, .cell_output > .output, '
      + '.pst-scrollable-table-container)')) {
    checked += 1;
    if (scrolls(el)) scrolling += 1;
    if (el.tabIndex !== (scrolls(el) ? 0 : -1)) wrong.push(el.outerHTML.slice(0, 80));
  }
  for (const box of document.querySelectorAll('mjx-container[display="true"]')) {
    checked += 1;
    const wide = box.scrollWidth > box.clientWidth;
    if (wide) scrolling += 1;
    if (wide !== (box.getAttribute('tabindex') === '0')) wrong.push(box.outerHTML.slice(0, 80));
  }
  return {wrong, scrolling, checked};
}"""


@pytest.mark.parametrize("viewport", [LAPTOP, PHONE], ids=["laptop", "phone"])
def test_what_scrolls_sideways_gets_a_keyboard_stop_section_by_section(tabs, viewport):
    """The theme's rule (a stop for each code block, output and table that
    scrolls, -1 for the rest) and the display equations wider than the
    column, kept by dq8.js a section at a time, on the lesson at both widths,
    every section rendered (as each is once the reader reaches it); and the
    theme's own whole-page pass found and left out."""
    lesson = _page("dq8_optimization_based_robot_control")
    tab = tabs(lesson, viewport)
    page = tab.page
    assert page.evaluate("DQ8Parts.replacedThemeTabStops"), (
        "dq8.js did not find pydata-sphinx-theme's tab-stop pass (its load listener naming "
        "'.pst-scrollable-table-container'): the theme changed; find its pass again, or every "
        "change to the page lays all of it out again (book/performance.md)")
    with tab.every_section_rendered():
        state = page.evaluate(_STOPS_JS)
    assert state["scrolling"] > 0, f"nothing on the lesson scrolls at {viewport['width']} px: {state}"
    assert not state["wrong"], (
        f"{_where(lesson)} at {viewport['width']} px: {len(state['wrong'])} of {state['checked']} "
        f"elements have the wrong keyboard stop:\n" + "\n".join(state["wrong"][:8]))


# Records every size read (what a "does it scroll" check reads) made inside a
# top-level section whose contents the browser is skipping: each such read
# lays that section out, the work content-visibility saves.
_SIZE_READS_INIT = """
window.dq8SizeReads = {inSkipped: [], inShown: 0};
const part = (el) => el.closest && el.closest('%s');
const isSkipped = (section) => !section.firstElementChild?.checkVisibility({contentVisibilityAuto: true});
for (const [proto, names] of [[Element.prototype, ['scrollWidth', 'scrollHeight', 'clientWidth', 'clientHeight']],
                              [HTMLElement.prototype, ['offsetWidth', 'offsetHeight']]]) {
  for (const name of names) {
    const read = Object.getOwnPropertyDescriptor(proto, name).get;
    Object.defineProperty(proto, name, {configurable: true, get() {
      const section = part(this);
      if (section && isSkipped(section)) dq8SizeReads.inSkipped.push(`${name} of <${this.tagName.toLowerCase()}> in #${section.id}`);
      else if (section) dq8SizeReads.inShown += 1;
      return read.call(this);
    }});
  }
}
""" % SECTIONS

_CANDIDATES = ("pre, .nboutput > .output_area, .cell_output > .output, .jp-RenderedHTMLCommon, "
               ".pst-scrollable-table-container")


def test_sections_out_of_view_are_not_measured_until_shown_and_a_change_there_is_checked(browser, site):
    """A reader loads the lesson and scrolls to its first replay: the
    sections far from the view are not laid out (content-visibility), no
    script reads a size inside them, and what might scroll there is a
    keyboard stop until the section is shown; a block added there is checked
    once the reader reaches it (a stop if it scrolls, -1 if not)."""
    context = browser.new_context(viewport=LAPTOP, service_workers="block")
    context.add_init_script(_SIZE_READS_INIT)
    context.route("**/*", lambda route: route.continue_() if route.request.url.startswith(site)
                  else route.abort("blockedbyclient"))
    try:
        page = context.new_page()
        page.set_default_timeout(HANG_MS)
        page.goto(f"{site}/{_page('dq8_optimization_based_robot_control')}.html", wait_until="load")
        page.evaluate("() => document.querySelector('div.dq8-replay').scrollIntoView({block: 'center'})")
        page.wait_for_function("() => document.querySelector('div.dq8-replay').dq8Player?.rendered > 0")
        page.wait_for_function(PARTS_MEASURED)
        state = page.evaluate("""([sections, candidates]) => {
          const parts = [...document.querySelectorAll(sections)];
          const last = parts[parts.length - 1];
          const waiting = parts.filter(p => DQ8Parts.waiting.has(p));
          const unsure = waiting.flatMap(p => [...p.querySelectorAll(candidates)]);
          return {count: parts.length, waiting: waiting.length,
                  auto: parts.every(p => getComputedStyle(p).contentVisibility === 'auto'),
                  lastShown: last.querySelector('p').checkVisibility({contentVisibilityAuto: true}),
                  unsure: unsure.length, notStops: unsure.filter(el => el.tabIndex !== 0).length,
                  reads: dq8SizeReads};
        }""", [SECTIONS, _CANDIDATES])
        assert state["count"] >= 5 and state["auto"], state
        assert not state["lastShown"], (
            "the lesson's last section is laid out while the reader is at its first replay: "
            f"content-visibility is not in effect ({state})")
        assert state["reads"]["inShown"] > 0, f"no size was read in the sections shown: {state}"
        assert not state["reads"]["inSkipped"], (
            f"{len(state['reads']['inSkipped'])} sizes were read in sections the browser skips, "
            "each laying its section out (book/performance.md): "
            + "; ".join(state["reads"]["inSkipped"][:6]))
        assert state["waiting"] >= state["count"] - 4 and state["unsure"] > 0, state
        assert state["notStops"] == 0, (
            f"{state['notStops']} of the {state['unsure']} blocks of the sections not yet shown "
            "are not keyboard stops: until measured, each must be one")

        page.evaluate("""(sections) => {
          const parts = document.querySelectorAll(sections);
          for (const [id, width] of [['dq8-test-wide', 2000], ['dq8-test-narrow', 5]]) {
            const pre = document.createElement('pre');
            pre.id = id;
            pre.textContent = 'x'.repeat(width);
            parts[parts.length - 1].append(pre);
          }
        }""", SECTIONS)
        page.wait_for_function(PARTS_MEASURED)
        stops = "() => ['dq8-test-wide', 'dq8-test-narrow'].map(id => document.getElementById(id).tabIndex)"
        assert page.evaluate(stops) == [0, 0], "a block added to a section not shown is not a stop"
        page.evaluate("() => document.getElementById('dq8-test-wide').scrollIntoView()")
        page.wait_for_function(f"() => String(({stops})()) === '0,-1'")
    finally:
        context.close()
