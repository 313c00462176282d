// The search page's results, made to read (issue 26). Sphinx's searchtools
// summarises a page from the text of its whole main block: the header's and
// the sidebar's contents lists come first (for the lesson they are what the
// summary shows) and math is TeX source. Here the summary is taken from the
// article alone, without math, code outputs or contents lists; and each
// result links to the section where the summary's word stands, with
// ?highlight= so that the page marks the words even when it is not the first
// result opened (Sphinx keeps them for one page only).
(() => {
  const SKIP = ".headerlink, script, style, .math, mjx-container, nav, .toctree-wrapper, .cell_output";

  const article = (htmlString) => {
    const doc = new DOMParser().parseFromString(htmlString, "text/html");
    const body = doc.querySelector('[role="main"] article') ?? doc.querySelector('[role="main"]');
    body?.querySelectorAll(SKIP).forEach((element) => element.remove());
    return body;
  };

  const part = (body, anchor) => {
    if (!anchor) return body;
    try {
      return body.querySelector(anchor) ?? body;
    } catch {
      return body;     // an id that is no valid selector
    }
  };

  // Where Sphinx's makeSearchSummary starts its summary: the last keyword found.
  const position = (text, keywords) => [...keywords]
    .map((keyword) => text.toLowerCase().indexOf(keyword.toLowerCase()))
    .filter((index) => index > -1)
    .slice(-1)[0];

  // The id of the innermost section holding the character at `offset` of
  // element.textContent.
  const sectionAt = (element, offset) => {
    const walker = element.ownerDocument.createTreeWalker(element, NodeFilter.SHOW_TEXT);
    for (let node = walker.nextNode(), seen = 0; node; node = walker.nextNode()) {
      seen += node.data.length;
      if (seen > offset) return node.parentElement?.closest("section[id]")?.id ?? null;
    }
    return null;
  };

  // The theme loads searchtools.js (its global Search) on every page, and
  // sphinx_highlight.js marks the words only where Search is undefined (so
  // never): on a page that is not the search page, mark them here.
  const highlightHere = () => {
    if (typeof SphinxHighlight !== "undefined" && typeof Search !== "undefined") {
      SphinxHighlight.highlightSearchWords();
    }
  };

  const install = () => {
    if (!document.getElementById("search-results")) return highlightHere();
    if (typeof Search === "undefined") return;
    const words = (new URLSearchParams(location.search).get("q") ?? "").trim();
    Search.htmlToText = (htmlString, anchor) => {
      const body = article(htmlString);
      return body ? part(body, anchor).textContent : "";
    };
    const summarise = Search.makeSearchSummary;
    Search.makeSearchSummary = (htmlText, keywords, anchor) => {
      const summary = summarise(htmlText, keywords, anchor);
      let section = null;
      if (!anchor) {
        const body = article(htmlText);
        const at = body ? position(body.textContent, keywords) : undefined;
        if (at !== undefined) section = sectionAt(body, at);
      }
      // The caller appends the summary to its result right after this returns.
      queueMicrotask(() => {
        const link = summary?.parentElement?.querySelector("a");
        if (!link) return;
        const url = new URL(link.href);
        if (words) url.searchParams.set("highlight", words);
        if (section) url.hash = section;
        link.href = url.href;
      });
      return summary;
    };
  };

  if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", install);
  else install();
})();
