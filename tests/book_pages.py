"""The book's pages: which they are (as _toc.yml lists them) and a local
server for the built site. Shared by the browser tests and the benchmark."""
import contextlib
import functools
import http.server
import re
import threading
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
# Debian's Chromium, never a browser download; without the background
# networking flags it tries to reach Google's hosts at every start.
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]


def toc_pages(root=ROOT):
    """The pages of the book in order, as paths without suffix
    (``book/intro``, ``notebooks/...``): every ``file:`` and ``glob:`` entry."""
    toc = yaml.safe_load((root / "_toc.yml").read_text())
    pages = []

    def add(entry):
        if "file" in entry:
            pages.append(re.sub(r"\.(md|ipynb)$", "", entry["file"]))
        if "glob" in entry:
            for source in sorted(root.glob(entry["glob"])):
                if source.suffix in (".md", ".ipynb"):
                    pages.append(source.relative_to(root).with_suffix("").as_posix())
        for key in ("parts", "chapters", "sections", "subtrees", "entries"):
            for child in entry.get(key) or []:
                add(child)

    add({"file": toc["root"], **{k: v for k, v in toc.items() if k != "root"}})
    return pages


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):
        pass


class _QuietServer(http.server.ThreadingHTTPServer):
    daemon_threads = True

    def handle_error(self, request, client_address):
        pass  # a browser that drops a connection mid-file is not an error


@contextlib.contextmanager
def served(html_root):
    """Serve the folder html_root on 127.0.0.1 (a free port); yields its base
    URL, without a trailing slash."""
    handler = functools.partial(_QuietHandler, directory=str(html_root))
    server = _QuietServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)
