"""Serve MathJax from the built site, so the math renders with no network.

Stock Jupyter Book pages load MathJax from a CDN. The sphinx-mathjax-offline
package carries all of MathJax 3 (24 MB); a page needs only a few of its
components. This extension is the one place that chooses them: it points
Sphinx at MathJax's startup component, tells MathJax's loader which
components to load, and copies exactly those files into _static/mathjax.

The combined tex-chtml.js (1.2 MB) would also bring the contextual menu and
the TeX packages the course never uses; the composition below is about half
of that. Undefined macros are left as MathJax errors (no "noundefined"), so
the browser tests catch them (they typeset the whole page first:
``DQ8Math.typesetAll()``, tests/book_pages.py).

The math is typeset lazily: only what comes near the view, as the reader
scrolls, and the whole page before printing (``lazy_math.js``, served as
``_static/dq8-lazy-math.js``). Typesetting all of the lesson's math at once
was one task of about 5 s on the course's machine, with nothing else
answering (book/performance.md). MathJax's own ``ui/lazy`` module (in the
offline bundle) was tried first: it defers the typesetting but still
measures the surroundings of every formula of the page at start-up, which
was most of that task.
"""
import importlib.util
import shutil
from pathlib import Path

# MathJax components (its own names) the pages load, in order.
COMPONENTS = [
    "input/tex-base",
    "[tex]/ams",
    "[tex]/boldsymbol",
    "output/chtml",
    "a11y/assistive-mml",   # MathML for screen readers, 6 kB
]
TEX_PACKAGES = ["base", "ams", "boldsymbol"]
# Files behind them, relative to MathJax's folder: startup.js (which holds
# the loader) and core.js are always needed; the CHTML output loads fonts.
STARTUP = "startup.js"
ALWAYS = ["core.js", "output/chtml/fonts/tex.js", "output/chtml/fonts/woff-v2"]


def component_file(name):
    if name.startswith("[tex]/"):
        return f"input/tex/extensions/{name.removeprefix('[tex]/')}.js"
    return f"{name}.js"


def mathjax_source():
    spec = importlib.util.find_spec("sphinx-mathjax-offline")
    if spec is None or spec.origin is None:
        raise RuntimeError(
            "sphinx-mathjax-offline is not installed; it is in requirements.txt "
            "(run `make setup`).")
    return Path(spec.origin).parent / "static" / "mathjax"


def _configure(app, config):
    config.mathjax_path = f"mathjax/{STARTUP}"
    mathjax = dict(config.mathjax3_config or {})
    mathjax["loader"] = {"load": COMPONENTS}
    mathjax["tex"] = {**mathjax.get("tex", {}), "packages": TEX_PACKAGES}
    mathjax["startup"] = {**mathjax.get("startup", {}), "typeset": False}   # lazy_math.js does
    config.mathjax3_config = mathjax


def _copy_mathjax(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    source = mathjax_source()
    target = Path(app.outdir) / "_static" / "mathjax"
    for part in [STARTUP, *ALWAYS, *map(component_file, COMPONENTS)]:
        if (source / part).is_dir():
            shutil.copytree(source / part, target / part, dirs_exist_ok=True)
        else:
            (target / part).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source / part, target / part)


LAZY_MATH = Path(__file__).with_name("lazy_math.js")
LAZY_MATH_NAME = "dq8-lazy-math.js"


def _copy_lazy_math(app, exception):
    if exception is not None or app.builder.format != "html":
        return
    shutil.copy2(LAZY_MATH, Path(app.outdir) / "_static" / LAZY_MATH_NAME)


def setup(app):
    mathjax_source()  # fail early, with the fix, if the package is missing
    app.connect("config-inited", _configure)
    app.connect("build-finished", _copy_lazy_math)
    app.add_js_file(LAZY_MATH_NAME, defer="defer")
    app.connect("build-finished", _copy_mathjax)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
