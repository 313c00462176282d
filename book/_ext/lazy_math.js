/* The page's math, typeset as it comes near the view (book/_ext/offline_mathjax.py).
 *
 * MathJax starts without typesetting (startup.typeset: false); each math
 * element is typeset when it comes within a screen's height of the view, in
 * batches of a few elements per task, so that a long page loads without
 * one long task for its math. Before printing, and for the tests
 * (DQ8Math.typesetAll()), all of it.
 */
(function () {
  "use strict";
  const NEAR_VIEW = "100% 0px";
  const MATH = ".math, .output_area, .tex2jax_process, .mathjax_process";
  const pending = new Set();
  let observer = null, flushing = false, done = Promise.resolve();

  const started = () => new Promise((resolve) => {
    const check = () => (window.MathJax && MathJax.startup && MathJax.startup.promise
      ? resolve(MathJax.startup.promise) : setTimeout(check, 50));
    check();
  });

  // A screen's math typeset at once is one long task (about 0.5 s for the
  // lesson's first screen here; eight elements still 0.17 s): it is typeset CHUNK
  // elements at a time, each in a task of its own, so that input and the
  // replays' frames come in between.
  const CHUNK = 3;
  const nextTask = () => new Promise((resolve) => setTimeout(resolve, 0));

  // (dq8.js sees each chunk typeset and gives the display equations that
  // scroll sideways their keyboard stops.)
  function typeset(nodes) {
    for (let start = 0; start < nodes.length; start += CHUNK) {
      const chunk = nodes.slice(start, start + CHUNK);
      done = done.then(started).then(nextTask).then(() => MathJax.typesetPromise(chunk));
    }
    return done;
  }

  function flush() {
    flushing = false;
    const nodes = [...pending];
    pending.clear();
    if (nodes.length) typeset(nodes);
  }

  function observe() {
    observer = new IntersectionObserver((entries) => {
      for (const entry of entries) {
        if (!entry.isIntersecting) continue;
        observer.unobserve(entry.target);
        pending.add(entry.target);
      }
      if (pending.size && !flushing) { flushing = true; setTimeout(flush, 0); }
    }, {rootMargin: NEAR_VIEW});
    document.querySelectorAll(MATH).forEach((node) => observer.observe(node));
  }

  window.DQ8Math = {
    typesetAll() {
      if (observer) observer.disconnect();
      pending.clear();
      return typeset([...document.querySelectorAll(MATH)]);
    },
  };
  window.addEventListener("beforeprint", () => window.DQ8Math.typesetAll());
  // In a task of its own: DOMContentLoaded's task already runs the theme's
  // scripts (and this one watches every formula of the page).
  if (document.readyState === "loading") {
    document.addEventListener("DOMContentLoaded", () => setTimeout(observe, 0));
  } else {
    observe();
  }
})();
