"""An accessibility audit of the built book with axe-core.

Every page of ``_toc.yml`` and the search page (with results) is opened in
Chromium as ``tests/browser/test_book_pages.py`` opens it (served on 127.0.0.1, nothing
from the network, MathJax and whatever the page embeds given time to
settle), at laptop and then at phone width (one tab, resized), in light and in dark mode, and audited
with axe-core (shipped by ``axe-playwright-python``, injected from disk). The
audit covers whatever the page holds: the theme, the prose, the math, the
figures and every embedded player or viewer.

No violation of impact "serious" or "critical" may remain. Each audit prints
its counts per impact, and the whole audit is written, page by page, to
``_build/accessibility/axe-results.md`` (and ``.json``) for the record (run
the module in one process, as ``make test``'s ``--dist loadfile`` does, for
the whole table).

Run ``make book`` first; ``make test`` does both.
"""
import json

import pytest
from book_pages import HANG_MS, LAPTOP, PAGES, PHONE, SCHEMES, SEARCH_WORD, Tab
from conftest import HTML

RESULTS = HTML.parent / "accessibility"
IMPACTS = ["critical", "serious", "moderate", "minor"]
FORBIDDEN = {"critical", "serious"}
# (page, query): the book's pages, and the search page showing results.
AUDITED = [(file, "") for file in PAGES] + [("search", f"?q={SEARCH_WORD}")]
WIDTHS = {"laptop": LAPTOP, "phone": PHONE}


@pytest.fixture(scope="module")
def axe():
    try:
        from axe_playwright_python.sync_playwright import Axe
    except ImportError as error:
        pytest.fail(f"axe-playwright-python is missing ({error}); run `make setup`.")
    return Axe()


@pytest.fixture(scope="module")
def record():
    """Collects every audit's violations; writes them out at the end."""
    audits = []
    yield audits
    if not audits:
        return
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "axe-results.json").write_text(json.dumps(audits, indent=1))
    lines = ["| page | mode | width | " + " | ".join(IMPACTS) + " | rules |",
             "|---|---|---|" + "---|" * len(IMPACTS) + "---|"]
    for audit in audits:
        counts = audit["counts"]
        rules = ", ".join(f"{v['id']} ({v['impact']}, {v['nodes']})" for v in audit["violations"])
        lines.append(f"| {audit['page']} | {audit['mode']} | {audit['width']} | "
                     + " | ".join(str(counts[i]) for i in IMPACTS) + f" | {rules or '-'} |")
    (RESULTS / "axe-results.md").write_text(
        f"axe-core {audits[0]['axe']}: elements failing a rule, per impact, and the "
        f"rules broken (impact, elements), page by page\n\n"
        + "\n".join(lines) + "\n")


def _open(browser, site, file, query, viewport, scheme):
    """The page in a fresh tab, settled: typeset, its fonts loaded, its
    search (if any) finished."""
    tab = Tab(browser, site, file, viewport, scheme)
    if query:
        tab.page.goto(f"{tab.url}{query}", wait_until="load")
        tab.page.wait_for_function(
            "() => /finished/i.test(document.querySelector('#search-results')?.innerText)")
    tab.page.evaluate("() => document.fonts.ready.then(() => true)")
    return tab


def _describe(violation):
    nodes = violation["nodes"]
    where = "\n".join(f"      {', '.join(map(str, node['target']))}: {node['html'][:160]}"
                      for node in nodes[:5])
    more = f"\n      ... and {len(nodes) - 5} more" if len(nodes) > 5 else ""
    return (f"  {violation['id']} ({violation['impact']}, {len(nodes)} elements): "
            f"{violation['help']} ({violation['helpUrl']})\n{where}{more}")


def _audit(axe, record, tab, target, scheme, width):
    """One axe-core audit of the tab as it is; its serious violations."""
    assert tab.page.evaluate("document.documentElement.dataset.theme") == scheme
    response = axe.run(tab.page).response
    violations = response["violations"]
    # Elements that fail, per impact (a rule broken by three images counts three).
    counts = {impact: sum(len(v["nodes"]) for v in violations if v["impact"] == impact)
              for impact in IMPACTS}
    record.append({
        "page": target, "mode": scheme, "width": width,
        "axe": response.get("testEngine", {}).get("version", "?"), "counts": counts,
        "violations": [{"id": v["id"], "impact": v["impact"], "nodes": len(v["nodes"]),
                        "help": v["help"]} for v in violations],
    })
    print(f"{target} [{scheme}, {width}]: "
          + ", ".join(f"{counts[i]} {i}" for i in IMPACTS)
          + "".join(f"\n  {v['id']} ({v['impact']}, {len(v['nodes'])})" for v in violations))
    return [v for v in violations if v["impact"] in FORBIDDEN]


_LAID_OUT = """() => new Promise(resolve =>
    requestAnimationFrame(() => requestAnimationFrame(() => resolve(window.innerWidth))))"""
# The theme gives a keyboard stop to what scrolls (these elements), on a
# resize too, after a debounce of 300 ms: settled once every scrolling code block has one (if it
# never comes, the guard ends the wait and the audit reports it).
_TAB_STOPS_SETTLED = """() => [...document.querySelectorAll('pre, .nboutput > .output_area, '
    + '.cell_output > .output, .jp-RenderedHTMLCommon, .pst-scrollable-table-container')]
    .every(el => !(el.scrollWidth > el.clientWidth || el.scrollHeight > el.clientHeight)
                 || el.tabIndex === 0)"""


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("file, query", AUDITED, ids=[f + q for f, q in AUDITED])
def test_no_serious_accessibility_violation(browser, site, axe, record, file, query, scheme):
    """At each width in turn, in one tab: loading, typesetting and starting
    a page's replays is most of an audit's time, and is the same at both
    (the page reflows to the phone's width as a turned phone's does)."""
    target = f"{file}.html{query}"
    found = {}
    tab = _open(browser, site, file, query, WIDTHS["laptop"], scheme)
    # Every section rendered (Tab.every_section_rendered): axe finds what lies
    # under a text from the layout, and over a section out of view a replay's
    # labels would seem to lie on the page's background, not on their canvas.
    try:
        with tab.every_section_rendered():
            for width, viewport in WIDTHS.items():
                if tab.page.viewport_size != viewport:
                    tab.page.set_viewport_size(viewport)
                    # Laid out at the new width: two frames after the resize.
                    assert tab.page.evaluate(_LAID_OUT) == viewport["width"]
                    try:
                        tab.page.wait_for_function(_TAB_STOPS_SETTLED, timeout=HANG_MS)  # a guard
                    except Exception:  # noqa: BLE001 - the audit below says what is wrong
                        pass
                found[width] = _audit(axe, record, tab, target, scheme, width)
    finally:
        tab.close()
    problems = [
        f"{target} in {scheme} mode at {WIDTHS[width]['width']} px: {len(serious)} serious or "
        f"critical accessibility violations (axe-core):\n" + "\n".join(map(_describe, serious))
        for width, serious in found.items() if serious]
    assert not problems, "\n".join(problems)
