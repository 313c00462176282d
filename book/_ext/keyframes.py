"""Every replay as a strip of keyframes, where WebGL cannot show it.

A replay's cell output is HTML (``robots.replay``): the LaTeX builder would
drop it without a trace, and a printed page or a browser without WebGL shows
an empty box. This extension draws each replay's strip
(``robots.keyframes.keyframe_strip``) from the replay's own data, at build
time, and puts it

- in the HTML book, inside the replay, as ``<figure class="dq8-keyframes">``:
  hidden while the player runs, shown by the print stylesheet and where the
  player finds no WebGL (``dq8.css``); the image loads only then (lazy);
- in the PDF (``make pdf``), in place of the replay, with a caption that
  gives the address of the live page.

The strips are cached by the data's hash in ``_build/.keyframes``, so a
rebuild draws only new ones. Any other raw HTML output is refused in the PDF
(a warning, which fails the ``-W`` build), so nothing is dropped silently.
"""
import hashlib
import html
import json
import re
import shutil
from pathlib import Path

from docutils import nodes
from sphinx.transforms.post_transforms import SphinxPostTransform
from sphinx.util import logging

from robots.keyframes import keyframe_strip, strip_frames

logger = logging.getLogger(__name__)
REPLAY_DATA = re.compile(
    r'<script type="application/json" class="dq8-replay-data">(.*?)</script>', re.S)
REPLAY_OPENING = re.compile(r'<div class="dq8-replay"[^>]*>')
CACHE = Path("_build") / ".keyframes"
STATIC = "_static/keyframes"


def pages_url(app):
    """The published book's address, from repository.url (GitHub Pages)."""
    url = app.config.html_theme_options.get("repository_url", "") or ""
    match = re.match(r"https://github\.com/([^/]+)/([^/]+?)/?$", url)
    if not match:
        return ""
    return f"https://{match.group(1).lower()}.github.io/{match.group(2)}/"


def strip_file(app, payload):
    """The cached PNG of one replay's data (a JSON string): its path."""
    data = json.loads(payload)
    digest = hashlib.sha256(payload.encode("utf-8")).hexdigest()[:16]
    cache = Path(app.confdir) / CACHE
    cache.mkdir(parents=True, exist_ok=True)
    path = cache / f"keyframes-{digest}.png"
    if not path.exists():
        path.write_bytes(keyframe_strip(data))
    return path, data


def qr_file(app, url):
    """A QR code of url (segno, a pure-Python QR library), cached like the strips."""
    import segno
    digest = hashlib.sha256(url.encode("utf-8")).hexdigest()[:16]
    path = Path(app.confdir) / CACHE / f"qr-{digest}.png"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        segno.make(url, error="m").save(str(path), scale=6, border=2)
    return path


def describe(data):
    """The strip's text: which frames it shows, for alt text and captions."""
    times = ", ".join(f"{time:.2f} s" + (f" ({reason})" if reason else "")
                      for _, time, reason in strip_frames(data))
    sweep = ""
    if data["parameter"] is not None:
        p = data["parameter"]
        sweep = (f" The plot overlays the runs for {p['name'].replace('_', '')} = "
                 f"{', '.join(p['labels'])}{(' ' + p['unit']) if p['unit'] else ''}; "
                 f"the frames show {p['labels'][p['initial']]}.")
    return f"Keyframes of the replay at t = {times}.{sweep}"


# ---------------------------------------------------------------- HTML --

def _html_strips(app, pagename, templatename, context, doctree):
    body = context.get("body", "")
    if "dq8-replay-data" not in body or app.builder.format != "html":
        return
    out = Path(app.outdir) / STATIC
    out.mkdir(parents=True, exist_ok=True)
    pieces, last = [], 0
    for opening in REPLAY_OPENING.finditer(body):
        found = REPLAY_DATA.search(body, opening.end())
        if found is None:
            logger.warning(f"keyframes: a replay on {pagename} has no data")
            continue
        path, data = strip_file(app, found.group(1).replace("<\\/", "</"))
        shutil.copyfile(path, out / path.name)
        src = context["pathto"](f"{STATIC}/{path.name}", 1)
        text = html.escape(describe(data))
        figure = (f'<figure class="dq8-keyframes"><img src="{src}" loading="lazy" '
                  f'alt="{text}"><figcaption>{text}</figcaption></figure>')
        pieces += [body[last:opening.end()], figure]
        last = opening.end()
    context["body"] = "".join(pieces) + body[last:]


# --------------------------------------------------------------- LaTeX --

class ReplaysAsStrips(SphinxPostTransform):
    """In the PDF, each replay's raw HTML becomes its strip and a caption."""

    default_priority = 750          # after sphinx-jupyterbook-latex's restructuring
    builders = ("latex",)

    def run(self, **kwargs):
        from pdf_book import chapter_of, repair_parents

        repair_parents(self.document)
        app, base = self.app, pages_url(self.app)
        for raw in list(self.document.findall(nodes.raw)):
            if "html" not in raw.get("format", "").split():
                continue
            found = REPLAY_DATA.search(raw.astext())
            if found is None:
                if raw.astext().strip():
                    logger.warning("keyframes: an HTML output has no PDF form "
                                   f"(it would be dropped): {raw.astext()[:80]!r}",
                                   location=raw)
                raw.parent.remove(raw)
                continue
            path, data = strip_file(app, found.group(1).replace("<\\/", "</"))
            shutil.copyfile(path, Path(app.outdir) / path.name)
            chapter = chapter_of(raw)
            docname = chapter["docname"] if chapter is not None else self.env.docname
            live = f"{base}{docname}.html" if base else ""
            caption = describe(data) + (f" Live replay: \\url{{{live}}}" if live else "")
            latex = ("\\begin{center}\n"
                     f"\\includegraphics[width=\\linewidth]{{{path.name}}}\n"
                     "\\end{center}\n")
            if live:
                code = qr_file(app, live)
                shutil.copyfile(code, Path(app.outdir) / code.name)
                latex += ("\\noindent\\begin{minipage}[t]{0.82\\linewidth}\\small "
                          f"{_latex_text(caption)}\\end{{minipage}}\\hfill"
                          "\\begin{minipage}[t]{0.14\\linewidth}\\vspace{0pt}"
                          f"\\includegraphics[width=\\linewidth]{{{code.name}}}"
                          "\\end{minipage}\n\n")
            else:
                latex += f"{{\\small {_latex_text(caption)}}}\n\n"
            raw.replace_self(nodes.raw("", latex, format="latex"))


def _latex_text(text):
    """Text for LaTeX, keeping the \\url{...} it carries."""
    parts = re.split(r"(\\url\{[^}]*\})", text)
    special = {"&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_",
               "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\^{}",
               "\\": r"\textbackslash{}"}
    return "".join(part if part.startswith("\\url{") else
                   "".join(special.get(ch, ch) for ch in part) for part in parts)


def setup(app):
    app.connect("html-page-context", _html_strips)
    app.add_post_transform(ReplaysAsStrips)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
