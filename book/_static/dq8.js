// Work that reads the page's layout, done one part of the page at a time,
// and only in the parts the browser has laid out.
//
// A lesson is about 60,000 px of text, math and replays. Reading a size
// (scrollWidth, clientWidth) lays out what it depends on first: with the
// whole page, about 0.2 s on the course's machine, in one task. dq8.css lets
// the browser skip the top-level sections out of view (content-visibility),
// and the checks below read one section per task, and never a section the
// browser is skipping: a size read there lays that section out (0.05 to
// 0.13 s each), which is the work content-visibility saves. Such a section
// waits until the browser shows it (book/performance.md: no task over
// 200 ms); until then, what might scroll in it is a keyboard stop (one stop
// too many for a while, never one missing).
//
// The theme (pydata-sphinx-theme) gives a keyboard stop to every code block
// and output that scrolls, measuring all of them at load, on each resize
// and after each change to the page (each batch of typeset math): one
// whole-page layout each time. Its pass is replaced here by the same rule
// checked a section at a time (DQ8Parts.replacedThemeTabStops says it was
// found; tests/browser/test_book_pages.py checks it).
(() => {
  const PART = ".bd-article > section > section";   // as in dq8.css
  const parts = {checks: [], pending: new Set(), waiting: new Set(), running: false,
                 replacedThemeTabStops: false};

  // The theme's pass is its one "load" listener that names these selectors.
  const addEventListener = window.addEventListener;
  window.addEventListener = function (type, listener, options) {
    if (type === "load" && typeof listener === "function"
        && String(listener).includes(".pst-scrollable-table-container")) {
      parts.replacedThemeTabStops = true;
      return undefined;
    }
    return addEventListener.call(this, type, listener, options);
  };

  // The units of work: each top-level section, and the rest of the article.
  const units = () => {
    const article = document.querySelector("article.bd-article");
    return article ? [article, ...article.querySelectorAll(PART)] : [];
  };
  const unitOf = (node) => node.closest?.(PART) || document.querySelector("article.bd-article");
  const within = (unit, selector) => [...unit.querySelectorAll(selector)].filter(
    (el) => unit.matches(PART) || !el.closest(PART));
  // Whether the browser skips the section's contents (a style question: no
  // layout is read).
  const skipped = (unit) => unit.matches(PART)
    && !(unit.firstElementChild?.checkVisibility({contentVisibilityAuto: true}) ?? true);

  // A skipped section is checked again when the browser starts to render
  // it: as it comes near the view (the browser's event), or when it takes
  // a size other than its placeholder's. (A section rendered once keeps its
  // size as its placeholder: what forces every section visible tells the
  // page with checkAll, as tests/book_pages.py does.)
  const shown = (unit) => {
    if (!parts.waiting.delete(unit)) return;
    parts.pending.add(unit);
    if (!parts.running) run();
  };
  document.addEventListener("contentvisibilityautostatechange", (event) => {
    if (!event.skipped) shown(event.target);
  }, true);
  const resized = new ResizeObserver((entries) => entries.forEach((entry) => shown(entry.target)));
  const watched = new WeakSet();

  const nextTask = () => new Promise((resolve) => setTimeout(resolve, 0));
  async function run() {
    parts.running = true;
    while (parts.pending.size) {
      await nextTask();
      const [unit] = parts.pending;
      parts.pending.delete(unit);
      if (!unit.isConnected) continue;
      if (skipped(unit)) {
        parts.waiting.add(unit);
        if (!watched.has(unit)) {    // its first report comes at once: checked again, still skipped
          watched.add(unit);
          resized.observe(unit);
        }
        for (const {selector, unmeasured} of parts.checks) {
          if (unmeasured) within(unit, selector).forEach(unmeasured);
        }
        continue;
      }
      for (const {selector, apply} of parts.checks) within(unit, selector).forEach(apply);
    }
    parts.running = false;
    document.dispatchEvent(new Event("dq8-parts-checked"));
  }
  function schedule(list) {
    for (const unit of list) if (unit) { parts.waiting.delete(unit); parts.pending.add(unit); }
    if (parts.pending.size && !parts.running) run();
  }
  parts.checkAll = () => schedule(units());
  parts.check = (nodes) => schedule([...nodes].map(unitOf));
  // `apply(element)` for every element matching `selector`, section by
  // section: at load, once fonts and math have their widths, on a resize,
  // and in the sections the page changes (math typeset, a replay drawn), in
  // each once the browser renders it; `unmeasured(element)`, if given, for
  // those of a section not yet rendered.
  parts.add = (selector, apply, unmeasured) => parts.checks.push({selector, apply, unmeasured});
  window.DQ8Parts = parts;

  let resizing = null;
  addEventListener.call(window, "resize", () => {
    clearTimeout(resizing);
    resizing = setTimeout(parts.checkAll, 100);
  });
  addEventListener.call(window, "load", () => {
    parts.checkAll();
    const main = document.getElementById("main-content");
    if (!main) return;
    // A replay that plays rewrites its clock every frame: once it has
    // started, what changes inside it is not a change to check.
    const changed = (record) => !record.target.closest?.(".dq8-replay")?.dq8Player;
    new MutationObserver((records) => parts.check(records.filter(changed).map((r) => r.target)))
      .observe(main, {subtree: true, childList: true});
  });
  document.addEventListener("DOMContentLoaded", parts.checkAll);
  document.fonts.addEventListener("loadingdone", parts.checkAll);   // widths change with them

  // What scrolls sideways gets a keyboard stop, so it can be scrolled
  // without a mouse (WCAG 2.1.1; axe: scrollable-region-focusable): the
  // theme's code blocks, outputs and tables (its rule: a stop if it scrolls,
  // tabindex -1 if not), and display equations wider than the column.
  const scrolls = (el) => el.scrollWidth > el.clientWidth || el.scrollHeight > el.clientHeight;
  parts.add("pre, .nboutput > .output_area, .cell_output > .output, .jp-RenderedHTMLCommon, "
            + ".pst-scrollable-table-container", (el) => { el.tabIndex = scrolls(el) ? 0 : -1; },
            (el) => { el.tabIndex = 0; });
  parts.add('mjx-container[display="true"]', (box) => {
    if (box.scrollWidth > box.clientWidth) box.tabIndex = 0;
    else box.removeAttribute("tabindex");
  }, (box) => { box.tabIndex = 0; });
})();

// A jump lands where it was aimed. A section the browser has not shown yet
// counts as its placeholder height (dq8.css); when a jump (the scroll bar, a
// link, End, a script's scrollBy) lands at the top of such a section, the
// browser renders it and the one above it, which then takes its real
// height, often thousands of pixels more. The browser's own scroll anchoring
// cannot hold the view then: what is in the view has not been laid out, so
// there is nothing in it to anchor to, and the view ended in the middle of
// the section above (tests/browser/test_jumps.py). So the top-level section
// at the top of the view is the anchor here: when it has moved while the
// view has not (neither the reader nor the browser's own anchoring scrolled
// it: that anchoring keeps what is in the view when something changes inside
// the section, and then it is left alone), the view follows it. Seen by
// a ResizeObserver, after layout and before paint: no layout is read that the
// frame has not done, and a section moved is put back before it is seen.
(() => {
  const PART = ".bd-article > section > section";   // as in dq8.css and DQ8Parts
  let anchor = null, anchorTop = 0, anchorScroll = 0;
  // The section under the line where a jump puts its target (the page's
  // scroll-padding, just below the theme's header), if any: what is above
  // that line is out of view or under the header. (The browser's own anchor
  // may be under the header: after a link to a section, the end of the
  // section above, which then took its real height, 136 px less, and
  // carried the target out of the view.)
  function choose() {
    anchor = null;
    anchorScroll = window.scrollY;
    const line = (parseFloat(getComputedStyle(document.documentElement).scrollPaddingTop) || 0) + 1;
    for (const section of document.querySelectorAll(PART)) {
      const box = section.getBoundingClientRect();
      if (box.top <= line && box.bottom > line) {
        anchor = section;
        anchorTop = box.top;
        return;
      }
    }
  }
  // Not while a scroll goes on (the keyboard's and the wheel's are animated,
  // a drag of the scroll bar lasts): the reader is moving, and a correction
  // would stop the animation or pull the page from under the pointer.
  let scrolling = false;
  // Home and End go to the page's start and end, and the view stays there
  // while the sections it passes and lands in, rendered as it goes, take
  // their real heights: the browser's own scroll, animated, ended 53 to 105
  // px short of the top and thousands of px above the end. Until the reader
  // moves again.
  let edge = null;
  const toEdge = () => {
    const to = edge === "end" ? document.scrollingElement.scrollHeight - window.innerHeight : 0;
    if (Math.abs(window.scrollY - to) >= 0.5) window.scrollTo(0, to);
  };
  addEventListener("keydown", (event) => {
    const plain = !event.defaultPrevented && !event.altKey && !event.metaKey && !event.shiftKey
      && !event.target.closest?.("input, textarea, select, [contenteditable]");
    edge = plain && event.key === "End" ? "end" : plain && event.key === "Home" ? "start" : null;
  });
  for (const type of ["wheel", "pointerdown", "touchstart"]) {
    addEventListener(type, () => { edge = null; }, {passive: true, capture: true});
  }
  // A link's jump (the Contents, a cross-reference, Back: a fragment changed) holds
  // its target where the jump put it, at the line, while the sections it
  // passed take their real heights, until the reader moves. The section
  // anchor alone lost it on a busy machine: the browser's own anchoring then
  // moved the view in the same frames as the sections, and the target ended
  // under the header (tests/browser/test_jumps.py, beside a CPU hog). A tap
  // in a dialog (the phone's Contents, closed by a tap beside them) is not
  // a move. Jumps are instant here (the theme sets no smooth scrolling).
  let held = null;
  const targetOf = (hash) => {
    try { return hash.length > 1 ? document.getElementById(decodeURIComponent(hash.slice(1))) : null; }
    catch { return null; }
  };
  // Only a jump that happened: a click a script took over (a solution's
  // title link opens the solution, book/_static/dq8-folds.js) changes no
  // fragment. Put back at once too: the sections may have rendered already.
  addEventListener("hashchange", () => { held = targetOf(location.hash); keepHeld(); });
  const moves = (event) => { if (!event.target.closest?.("dialog")) held = null; };
  addEventListener("pointerdown", moves, {passive: true, capture: true});
  addEventListener("touchstart", moves, {passive: true, capture: true});
  for (const type of ["wheel", "touchmove", "keydown"]) {
    addEventListener(type, () => { held = null; }, {passive: true, capture: true});
  }
  const heldLine = () => (parseFloat(getComputedStyle(document.documentElement).scrollPaddingTop) || 0)
    + (parseFloat(getComputedStyle(held).scrollMarginTop) || 0);
  // A scroll that takes the target out of the view is a script's, not the
  // browser's anchoring (which keeps what is in the view): the hold ends.
  const scrolledAway = () => {
    if (held && held.isConnected
        && Math.abs(held.getBoundingClientRect().top - heldLine()) > window.innerHeight) held = null;
  };
  // Whether a target is held; if so, put back at the line (as far as the
  // page can scroll). A target without a box (hidden) is not held.
  function keepHeld() {
    if (!held || !held.isConnected || !held.getClientRects().length) return false;
    const room = document.scrollingElement.scrollHeight - window.innerHeight - window.scrollY;
    const by = Math.max(-window.scrollY, Math.min(room, held.getBoundingClientRect().top - heldLine()));
    if (Math.abs(by) >= 1) window.scrollBy(0, by);
    return true;
  }
  function follow() {
    if (edge && !scrolling) toEdge();
    else if (keepHeld()) { /* held where the link's jump put it */ }
    else if (!scrolling && anchor && anchor.isConnected && window.scrollY === anchorScroll) {
      const moved = anchor.getBoundingClientRect().top - anchorTop;
      if (Math.abs(moved) >= 1) window.scrollBy(0, moved);
    }
    choose();
  }
  const sections = new ResizeObserver(follow);
  let choosing = false;
  // A scroll event that left the view where it was (the browser's own
  // anchoring netting to nothing, a link to where the view already is) keeps
  // the anchor as it was: a section that moved meanwhile is still followed.
  addEventListener("scroll", () => {
    if (window.scrollY === anchorScroll) return;
    scrolling = true;
    scrolledAway();
    if (choosing) return;
    choosing = true;
    requestAnimationFrame(() => { choosing = false; choose(); });
  }, {passive: true});
  addEventListener("scrollend", () => {
    if (!scrolling && window.scrollY === anchorScroll) return;
    scrolling = false;
    if (edge) toEdge();
    else keepHeld();
    choose();
  });
  // Each section's first report, after the page's first layout, chooses the
  // anchor: nothing is laid out for it.
  document.addEventListener("DOMContentLoaded", () => {
    document.querySelectorAll(PART).forEach((section) => sections.observe(section));
  });
  // `keep()`: what changed where a jump puts its target (a replay's
  // description, whose scroll margin is the player above it) puts a held
  // target back.
  window.DQ8Anchor = {get section() { return anchor; }, keep: () => { keepHeld(); }};
})();
