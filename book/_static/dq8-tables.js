// A table wider than its column gets the class dq8-stacked, which dq8.css
// lays out as one card per row; each cell is given its column's heading
// (data-heading) to show before it. Checked section by section (dq8.js,
// DQ8Parts) at load, on every resize and when the page changes, so a table
// that fits (a laptop, a phone turned sideways) stays a table.
(() => {
  const headings = (table) => [...(table.tHead?.rows[0]?.cells ?? [])].map((th) => th.textContent.trim());
  const label = (table) => {
    const names = headings(table);
    for (const row of table.tBodies[0]?.rows ?? []) {
      [...row.cells].forEach((cell, k) => {
        if (names[k]) cell.dataset.heading = names[k];
        if (!cell.textContent.trim()) cell.classList.add("dq8-empty");   // no card line for it
      });
    }
  };
  const fit = (table) => {
    if (!table.tHead) return;
    if (!table.dataset.labelled) { label(table); table.dataset.labelled = "true"; }
    table.classList.remove("dq8-stacked");
    const column = (table.closest(".pst-scrollable-table-container") ?? table.parentElement).clientWidth;
    // Too narrow to read: wider than the column, or cells of prose (more
    // than four words) in columns narrower than about nine letters' worth
    // of words each. (A table of short numbers, like the DH table, fits.)
    const columns = Math.max(0, ...[...table.rows].map((row) => row.cells.length));
    const em = parseFloat(getComputedStyle(table).fontSize);
    const prose = [...table.querySelectorAll("td")].some((td) => td.textContent.trim().split(/\s+/).length > 4);
    if (table.scrollWidth > column + 1 || (prose && columns * 9 * em > column)) {
      table.classList.add("dq8-stacked");
    }
  };
  window.DQ8Parts.add("table", fit);
})();
