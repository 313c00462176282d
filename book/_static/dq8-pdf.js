// The book's PDF (make pdf) in the download menu, beside .ipynb and .md. It
// is linked only where it is served: a book built without `make pdf` has no
// dead link.
(() => {
  const root = document.documentElement.dataset.content_root || "./";
  const url = new URL(root + "dq8-course.pdf", document.baseURI).href;
  const addToMenu = () => {
    const menu = document.querySelector(".dropdown-download-buttons ul");
    if (!menu || menu.querySelector(".dq8-pdf")) return;
    const item = document.createElement("li");
    item.innerHTML = `<a href="${url}" class="btn btn-sm dropdown-item dq8-pdf" target="_blank">
      <span class="btn__icon-container"><i class="fas fa-file-pdf"></i></span>
      <span class="btn__text-container">The whole book (.pdf)</span></a>`;
    menu.appendChild(item);
  };
  if (!/^https?:$/.test(location.protocol)) return;
  fetch(url, {method: "HEAD"}).then((response) => {
    if (!response.ok) return;
    if (document.readyState === "loading") document.addEventListener("DOMContentLoaded", addToMenu);
    else addToMenu();
  }).catch(() => {});
})();
