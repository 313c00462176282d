// A display equation wider than the column scrolls sideways inside its box.
// Such a box gets a keyboard stop, so it can be scrolled without a mouse
// (WCAG 2.1.1; axe: scrollable-region-focusable), as the theme already does
// for its scrolling tables and code blocks. Checked once MathJax has typeset
// the page and its fonts have loaded (widths change with them), and whenever
// the window is resized.
(() => {
  const markScrollingEquations = () => {
    for (const box of document.querySelectorAll('mjx-container[display="true"]')) {
      if (box.scrollWidth > box.clientWidth) {
        box.tabIndex = 0;
      } else {
        box.removeAttribute("tabindex");
      }
    }
  };
  window.addEventListener("load", () => {
    const typeset = window.MathJax?.startup?.promise;
    if (typeset) typeset.then(() => document.fonts.ready).then(markScrollingEquations);
  });
  window.addEventListener("resize", markScrollingEquations);
  // The math is typeset as it comes near the view (dq8-lazy-math.js): mark
  // each batch as it is drawn.
  document.addEventListener("dq8-math-typeset",
    () => document.fonts.ready.then(markScrollingEquations));
})();
