// A folded block (a solution, or an admonition with :class: dropdown) opens
// from anywhere on its title bar. sphinx-togglebutton listens on the title
// but finds its button only when the click lands on the bare title or on
// the button; on anything inside the title (the link "Exercise 1 (...)",
// code, math) it throws "button is not defined", and the link jumps the page
// to the exercise instead. Such a click is taken here, before the theme's
// handlers and the link see it, and passed on as a click on the button.
(() => {
  document.addEventListener("click", (event) => {
    const title = event.target.closest?.(".admonition.toggle > .admonition-title");
    if (!title || event.target === title || event.target.closest(".toggle-button")) return;
    const button = title.querySelector(".toggle-button");
    if (!button) return;
    event.preventDefault();
    event.stopPropagation();
    button.click();
  }, true);
})();
