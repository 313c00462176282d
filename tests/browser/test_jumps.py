"""Readers jump: every replay starts once it is in view, and every jump lands
where it was aimed, however the reader got there (issue 37).

dq8.css lets the browser skip the top-level sections out of view
(content-visibility: auto), each at a placeholder height until it is first
shown, and a replay starts when it comes near the view (robots/viewer/
replay.js). Each test here opens a page fresh, as a reader does, and moves
as a reader moves: a script's ``scrollIntoView``, a URL with a #fragment
loaded directly (a link from elsewhere in the book), a click on a
cross-reference and on a link of the page's Contents, a drag of the scroll
bar (an instant ``scrollBy`` to the part, then small ones to the replay, as
the reader adjusts), the keyboard (Page Down, Space, End, Home) and the
wheel. None starts a replay itself (no ``DQ8Replay.start``, no
``START_EVERY_REPLAY``) and none typesets the math ahead of the reader.

A jump *lands* when, once the page has settled (nothing moved for a while,
no replay half started), the element is drawn (its section rendered) and
its top edge is in the view. A replay has *started* when its canvas exists
and has drawn a frame. Every replay of the three pages that have them is
reached, and a sample of figures, exercises, solutions and equations, at a
laptop's 1280 x 900 (the issue's and the bench's) and a phone's width. Each
fresh page is visited from its end to its start, one target per section,
so that every jump goes to a section the browser has not shown yet, with
every section above it at its placeholder height: the case that failed.
"""
import pytest
from book_pages import HANG_MS, PHONE, READING_LAPTOP, SECTIONS

WIDTHS = {"laptop": READING_LAPTOP, "phone": PHONE}
LESSON = "notebooks/dq8_optimization_based_robot_control"
GOING_FURTHER = "notebooks/dq8_going_further"
HOMEWORK = "notebooks/solutions/dq8_homework_solutions"
REPLAY_PAGES = [LESSON, GOING_FURTHER, HOMEWORK]

# In the page from its first parse: names the targets (every replay, and a
# sample of the rest, spread over the page), and says when the page has
# settled and where a target is.
_HELPERS = """
window.DQ8Jumps = {
  sections: () => [...document.querySelectorAll(%(sections)r)],
  // Every replay, and up to `count` of each other kind, evenly spread;
  // only what a reader can see (not inside a folded solution).
  mark(count) {
    const article = document.querySelector('article.bd-article');
    const spread = (selector) => {
      const all = [...article.querySelectorAll(selector)].filter(
        (el) => !el.closest('.dq8-replay, .solution-content, details:not([open])'));
      const step = Math.max(1, Math.floor(all.length / count));
      return all.filter((_, i) => i %% step === 0).slice(0, count);
    };
    const kinds = {replay: [...article.querySelectorAll('div.dq8-replay')],
                   figure: spread('.cell_output img'), exercise: spread('div.exercise[id]'),
                   solution: spread('div.solution[id]'), equation: spread('div.math')};
    const targets = [];
    for (const [kind, list] of Object.entries(kinds)) list.forEach((el, i) => {
      el.dataset.dq8Jump = `${kind} ${i + 1}`;
      const anchor = kind === 'replay' ? el.querySelector('.dq8-replay-description') : el;
      targets.push({name: el.dataset.dq8Jump, kind, id: anchor.id || null,
                    section: this.sections().indexOf(el.closest(%(sections)r))});
    });
    return targets;
  },
  target: (name) => document.querySelector(`[data-dq8-jump="${name}"]`),
  started: (replay) => !!(replay.querySelector('canvas.dq8-replay-canvas')
                          && replay.dq8Player && replay.dq8Player.rendered > 0),
  // Where the element is, and whether it is drawn: its section rendered
  // (checkVisibility with contentVisibilityAuto is a style question: it
  // lays nothing out).
  where(el) {
    const box = el.getBoundingClientRect(), replay = el.closest('div.dq8-replay');
    const sections = this.sections(), section = el.closest(%(sections)r);
    return {top: Math.round(box.top), bottom: Math.round(box.bottom), height: innerHeight,
            drawn: el.checkVisibility({contentVisibilityAuto: true}),
            started: replay ? this.started(replay) : null, scroll: Math.round(scrollY),
            section: sections.indexOf(section),
            rendered: sections.map((s) => s.firstElementChild.checkVisibility(
              {contentVisibilityAuto: true}) ? 's' : '.').join('')};
  },
  // Resolves once nothing has moved for 20 animation frames in a row and no
  // replay is between its start and its first frame; `el` (if given) is
  // what must not move.
  settled(el) {
    return new Promise((resolve) => {
      let last = null, same = 0;
      const frame = () => {
        const now = `${el ? Math.round(el.getBoundingClientRect().top) : 0} ${Math.round(scrollY)}`;
        const starting = [...document.querySelectorAll('div.dq8-replay')].some(
          (d) => d.dq8Starting && !d.classList.contains('dq8-no-webgl') && !this.started(d));
        same = now === last && !starting ? same + 1 : 0;
        last = now;
        if (same >= 20) resolve(true); else requestAnimationFrame(frame);
      };
      requestAnimationFrame(frame);
    });
  },
};
""" % {"sections": SECTIONS}


class Reader:
    """A page opened fresh in a context of its own, as a reader opens it:
    nothing started, nothing typeset ahead."""

    def __init__(self, browser, site, file, viewport, fragment=""):
        self.file, self.viewport = file, viewport
        self.context = browser.new_context(viewport=viewport, service_workers="block",
                                           is_mobile=viewport is PHONE, has_touch=viewport is PHONE)
        self.context.set_default_timeout(HANG_MS)
        self.context.route("**/*", lambda route: route.continue_() if route.request.url.startswith(site)
                           else route.abort())
        self.context.add_init_script(_HELPERS)
        self.errors = []
        self.page = self.context.new_page()
        self.page.on("pageerror", lambda error: self.errors.append(str(error)))
        self.page.goto(f"{site}/{file}.html" + (f"#{fragment}" if fragment else ""), wait_until="load")
        self.targets = self.page.evaluate("() => DQ8Jumps.mark(3)")

    def where(self, name):
        return self.page.evaluate("(name) => DQ8Jumps.where(DQ8Jumps.target(name))", name)

    def settle(self, name=None):
        self.page.evaluate("(name) => DQ8Jumps.settled(name ? DQ8Jumps.target(name) : null)", name)

    def close(self):
        self.context.close()


def _label(reader, door, target):
    width = "laptop" if reader.viewport is READING_LAPTOP else "phone"
    return f"{reader.file} at {width} width, {door} to {target['name']} (section {target['section'] + 1})"


def _landed(reader, door, target):
    """Waits for the page to settle (and a replay to start), then checks the
    target is drawn with its top edge in the view."""
    name = target["name"]
    if target["kind"] == "replay":
        try:
            reader.page.wait_for_function(
                "(name) => DQ8Jumps.started(DQ8Jumps.target(name))", arg=name, timeout=HANG_MS)
        except Exception:  # noqa: BLE001 - the assertion below says where it is
            pass
    reader.settle(name)
    at = reader.where(name)
    what = _label(reader, door, target)
    assert at["drawn"], (f"{what}: not drawn, its section is still skipped ({at}): the jump "
                         f"aimed at a place the browser does not show")
    assert 0 <= at["top"] < at["height"], (f"{what}: it ended with its top at {at['top']} px, "
                                           f"outside the {at['height']} px view ({at})")
    if target["kind"] == "replay":
        assert at["started"], f"{what}: the replay is in view but never started ({at})"
    assert not reader.errors, f"{what}: page errors {reader.errors}"


def _one_per_section(targets):
    """Rounds of targets, each round at most one per section, from the end of
    the page to its start: in each round, every jump goes to a section not
    yet shown, below every section it passes."""
    rounds, left = [], list(targets)
    while left:
        taken, rest = {}, []
        for target in left:
            (rest if target["section"] in taken else taken.setdefault(target["section"], [])).append(target)
        rounds.append(sorted((t for group in taken.values() for t in group),
                             key=lambda t: -t["section"]))
        left = rest
    return rounds


def _visit(browser, site, file, viewport, door, jump, kinds=None):
    reader = Reader(browser, site, file, viewport)
    targets = [t for t in reader.targets if kinds is None or t["kind"] in kinds]
    assert targets, f"{file}: nothing to jump to"
    if file in REPLAY_PAGES and (kinds is None or "replay" in kinds):
        assert any(t["kind"] == "replay" for t in targets), f"{file}: no replay found"
    try:
        for number, round_ in enumerate(_one_per_section(targets)):
            if number:
                reader.close()
                reader = Reader(browser, site, file, viewport)
            reader.settle()
            for target in round_:
                jump(reader, target)
                _landed(reader, door, target)
    finally:
        reader.close()
    return targets


# ------------------------------------------------------------- the doors --

@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_a_script_scrolling_an_element_into_view_lands_on_it_and_starts_its_replay(browser, site, file, width):
    def jump(reader, target):
        reader.page.evaluate("(name) => DQ8Jumps.target(name).scrollIntoView()", target["name"])

    targets = _visit(browser, site, file, WIDTHS[width], "scrollIntoView", jump)
    kinds = {t["kind"] for t in targets}
    assert {"replay", "figure", "equation"} <= kinds, f"{file}: sampled only {kinds}"


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_a_url_with_a_fragment_lands_on_its_element_and_starts_its_replay(browser, site, file, width):
    """A link from elsewhere in the book: the page loads with the #fragment
    (for a replay, its description's id, inside it)."""
    viewport = WIDTHS[width]
    probe = Reader(browser, site, file, viewport)
    targets = [t for t in probe.targets if t["id"]]
    probe.close()
    assert any(t["kind"] == "replay" for t in targets), f"{file}: no replay with an id to link to"
    # Every replay; at the laptop's width the sampled exercises and
    # solutions too (the phone's page is the same page, longer).
    kinds = ("replay", "exercise", "solution") if width == "laptop" else ("replay",)
    for target in targets:
        if target["kind"] not in kinds:
            continue
        reader = Reader(browser, site, file, viewport, fragment=target["id"])
        try:
            _landed(reader, f"#{target['id']} loaded", target)
        finally:
            reader.close()


def _drag_then_adjust(reader, target):
    """As a reader drags the scroll bar to the part they want (an instant
    jump to its section, whose box is where the browser shows it), then
    adjusts to the replay as it comes into view: six small jumps 0.4 s apart
    putting it 200 px below the top of the view."""
    page = reader.page
    page.evaluate(f"""(name) => window.scrollBy(0, DQ8Jumps.target(name).closest({SECTIONS!r})
                                              .getBoundingClientRect().top)""", target["name"])
    for _ in range(6):
        page.wait_for_timeout(400)
        page.evaluate("""(name) => { const el = DQ8Jumps.target(name);
          // What the reader sees: once drawn, where it is; before, onwards.
          if (el.checkVisibility({contentVisibilityAuto: true}))
            window.scrollBy(0, el.getBoundingClientRect().top - 200);
          else window.scrollBy(0, innerHeight / 2); }""", target["name"])


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_a_scroll_bar_drag_and_small_jumps_to_a_replay_start_it(browser, site, file, width):
    _visit(browser, site, file, WIDTHS[width], "scrollBy", _drag_then_adjust, kinds={"replay"})


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("file", [LESSON, GOING_FURTHER])
def test_a_click_on_a_cross_reference_lands_on_its_target(browser, site, file, width):
    """A citation in the first sections, to its entry in the references at
    the page's end; then the entry's link back to the citation, up across
    sections the browser has not shown."""
    reader = Reader(browser, site, file, WIDTHS[width])
    try:
        page = reader.page
        citation = page.locator("article a.reference.internal[href^='#']:not(.admonition-title a)").first
        href = citation.get_attribute("href")
        citation.scroll_into_view_if_needed()
        reader.settle()
        cited = page.evaluate("(id) => document.getElementById(id).id", href[1:])
        page.evaluate("(id) => document.getElementById(id).dataset.dq8Jump = 'entry'", cited)
        start = page.evaluate(f"(a) => DQ8Jumps.sections().indexOf(a.closest({SECTIONS!r}))",
                              citation.element_handle())
        citation.click()
        entry = {"name": "entry", "kind": "citation", "section": page.evaluate(
            f"() => DQ8Jumps.sections().indexOf(DQ8Jumps.target('entry').closest({SECTIONS!r}))")}
        assert entry["section"] > start + 1, f"{file}: the citation is not far from its entry"
        _landed(reader, "a click on a citation", entry)
        back = page.locator(f"[id='{cited}'] a[href^='#']").first
        back_href = back.get_attribute("href")
        page.evaluate("(id) => document.getElementById(id).dataset.dq8Jump = 'back'", back_href[1:])
        back.click()
        _landed(reader, "a click on a reference's link back", {"name": "back", "kind": "citation",
                "section": start})
    finally:
        reader.close()


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_a_click_in_the_contents_lands_on_its_section(browser, site, file, width):
    """The page's Contents (the theme's secondary sidebar; on a phone behind
    its toggle): each top-level entry, from the last to the first."""
    reader = Reader(browser, site, file, WIDTHS[width])
    try:
        page = reader.page
        contents = page.locator("#pst-page-toc-nav > ul > li > a[href^='#']")
        hrefs = contents.evaluate_all("(links) => links.map(a => a.getAttribute('href'))")
        assert len(hrefs) >= 3, f"{file}: the Contents have {hrefs}"
        reader.settle()
        for href in reversed(hrefs):
            name = href[1:]
            page.evaluate("(id) => document.getElementById(id).dataset.dq8Jump = id", name)
            if width == "phone":
                page.locator("button.secondary-toggle").click()
            link = page.locator(f".bd-sidebar-secondary a[href='{href}']")
            link.click()
            if width == "phone":     # the reader taps beside the Contents, which close
                page.mouse.click(10, WIDTHS[width]["height"] / 2)
                page.wait_for_function("() => !document.querySelector('dialog.bd-sidebar-secondary[open]')")
            section = page.evaluate(f"(id) => DQ8Jumps.sections().indexOf("
                                    f"document.getElementById(id).closest({SECTIONS!r}))", name)
            _landed(reader, f"a click on Contents {href}", {"name": name, "kind": "section",
                                                            "section": section})
    finally:
        reader.close()


# ------------------------------------------------ passing through the page --

_PASS_STATE = """() => [...document.querySelectorAll('div.dq8-replay')].map((d, i) => {
  const box = d.getBoundingClientRect();
  return {replay: i + 1, inView: d.checkVisibility({contentVisibilityAuto: true})
          && box.bottom > 0 && box.top < innerHeight, started: DQ8Jumps.started(d)};
})"""


def _replays_in_view_start(reader, door, seen):
    """Every replay in view starts (waited for one at a time); adds them to ``seen``."""
    page = reader.page
    for replay in page.evaluate(_PASS_STATE):
        if not replay["inView"]:
            continue
        seen.add(replay["replay"])
        started = "(k) => DQ8Jumps.started(document.querySelectorAll('div.dq8-replay')[k])"
        try:
            page.wait_for_function(started, arg=replay["replay"] - 1, timeout=HANG_MS)
        except Exception:  # noqa: BLE001 - the assertion says which
            pass
        assert page.evaluate(started, replay["replay"] - 1), \
            f"{reader.file}: replay {replay['replay']} in view after {door} never started"
    assert not reader.errors, f"{reader.file}: page errors {reader.errors}"


def _through_the_page(reader, step, door):
    """Moves through the page with ``step`` until its end; after each move,
    every replay in view must start. Returns the replays seen in view."""
    seen = set()
    for _ in range(2000):
        step(reader.page)
        reader.settle()
        _replays_in_view_start(reader, door, seen)
        scroll, end = reader.page.evaluate("() => [scrollY, document.scrollingElement.scrollHeight"
                                           " - innerHeight]")
        if scroll >= end - 1:
            return seen
    raise AssertionError(f"{reader.file}: {door} did not reach the end of the page")


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_page_down_and_space_through_the_page_start_every_replay(browser, site, file, width):
    reader = Reader(browser, site, file, WIDTHS[width])
    try:
        replays = sum(t["kind"] == "replay" for t in reader.targets)
        reader.page.locator("article h1").first.click()       # the keyboard's focus in the page
        keys = iter(["PageDown", "Space"] * 1000)
        seen = _through_the_page(reader, lambda page: page.keyboard.press(next(keys)), "Page Down and Space")
        assert seen == set(range(1, replays + 1)), f"{file}: the pass saw replays {sorted(seen)} of {replays}"
    finally:
        reader.close()


@pytest.mark.parametrize(("file", "width"), [(LESSON, "laptop"), (HOMEWORK, "phone")])
def test_the_wheel_through_the_page_starts_every_replay(browser, site, file, width):
    reader = Reader(browser, site, file, WIDTHS[width])
    try:
        replays = sum(t["kind"] == "replay" for t in reader.targets)
        page = reader.page
        page.mouse.move(WIDTHS[width]["width"] / 3, WIDTHS[width]["height"] / 2)
        seen = _through_the_page(reader, lambda page: page.mouse.wheel(0, 600), "the wheel")
        assert seen == set(range(1, replays + 1)), f"{file}: the wheel saw replays {sorted(seen)} of {replays}"
    finally:
        reader.close()


@pytest.mark.parametrize("width", WIDTHS)
@pytest.mark.parametrize("file", REPLAY_PAGES)
def test_end_and_home_land_at_the_ends_and_start_what_is_there(browser, site, file, width):
    reader = Reader(browser, site, file, WIDTHS[width])
    try:
        page = reader.page
        page.locator("article h1").first.click()
        reader.settle()
        page.keyboard.press("End")
        reader.settle()
        end = page.evaluate("() => [scrollY, document.scrollingElement.scrollHeight - innerHeight]")
        assert end[0] >= end[1] - 1, f"{file}: End ended at {end[0]} px, the page's end is at {end[1]}"
        _replays_in_view_start(reader, "End", set())
        page.keyboard.press("Home")
        reader.settle()
        top = page.evaluate("() => scrollY")
        assert top == 0, f"{file}: Home ended at {top} px"
        _replays_in_view_start(reader, "Home", set())
    finally:
        reader.close()


def test_a_link_jump_holds_its_target_when_the_view_moves_as_the_sections_render(browser, site):
    """On a busy machine the browser's own anchoring moved the view in the
    same frame as a section above took its real height, and the Contents'
    target ended under the header (a CI run beside a CPU hog). Here both
    happen in one task after a click on a Contents entry: the section above
    grows by 300 px and the view moves by 79 px, as that anchoring moved it.
    The target is back where the jump put it once the page settles."""
    reader = Reader(browser, site, LESSON, READING_LAPTOP)
    try:
        page = reader.page
        hrefs = page.locator("#pst-page-toc-nav > ul > li > a[href^='#']").evaluate_all(
            "(links) => links.map(a => a.getAttribute('href'))")
        href = hrefs[3]
        name = href[1:]
        page.evaluate("(id) => document.getElementById(id).dataset.dq8Jump = id", name)
        reader.settle()
        page.locator(f".bd-sidebar-secondary a[href='{href}']").click()
        reader.settle(name)
        landed = reader.where(name)
        assert 0 <= landed["top"] < landed["height"], landed
        page.evaluate("""(name) => {
          const target = DQ8Jumps.target(name);
          const above = target.closest(%r).previousElementSibling;
          const pad = document.createElement('div');
          pad.style.height = '300px';
          pad.style.overflowAnchor = 'none';
          above.style.overflowAnchor = 'none';
          above.append(pad);
          window.scrollBy(0, 79);
        }""" % SECTIONS, name)
        reader.settle(name)
        at = reader.where(name)
        assert abs(at["top"] - landed["top"]) <= 1, (
            f"{LESSON}: after a Contents click to {name}, the section above grew and the view "
            f"moved in one frame: the target went from {landed['top']} px to {at['top']} px ({at})")
    finally:
        reader.close()
