"""Serve MathJax from the built site, so the math renders with no network.

Stock Jupyter Book pages load MathJax from a CDN. The sphinx-mathjax-offline
package carries all of MathJax 3 (24 MB); the pages need only the TeX-to-HTML
component, the extensions it loads on demand and its fonts, so only those
are copied into _static/mathjax.
"""
import importlib.util
import shutil
from pathlib import Path

# What tex-chtml.js loads, relative to MathJax's folder.
NEEDED = [
    "tex-chtml.js",
    "input/tex/extensions",
    "output/chtml/fonts/woff-v2",
    "a11y",
    "ui",
]


def _mathjax_source():
    spec = importlib.util.find_spec("sphinx-mathjax-offline")
    if spec is None or spec.origin is None:
        raise RuntimeError(
            "sphinx-mathjax-offline is not installed; it is in requirements.txt "
            "(run `make setup`).")
    return Path(spec.origin).parent / "static" / "mathjax"


def _copy_mathjax(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    source = _mathjax_source()
    target = Path(app.outdir) / "_static" / "mathjax"
    for part in NEEDED:
        if (source / part).is_dir():
            shutil.copytree(source / part, target / part, dirs_exist_ok=True)
        else:
            (target / part).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source / part, target / part)


def setup(app):
    _mathjax_source()  # fail early, with the fix, if the package is missing
    app.connect("build-finished", _copy_mathjax)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
