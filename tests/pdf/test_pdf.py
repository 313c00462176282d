"""The book as a PDF (``make pdf``, built by ``make test`` before pytest).

Read with poppler's ``pdftotext`` (Debian's poppler-utils, which
``.ci/install-tex`` installs with TeX Live): every notebook's section
headings are in it, no raw MyST, every exercise with its solution in the
"Solutions" section at its chapter's end, every replay as its strip of
keyframes with the address of its live page (and its QR code), every
figure a vector drawing, one bibliography, every internal link landing on
a destination of the PDF (each citation on its entry; every link read
with pypdf), and a size within its budget (a count of bytes, not a time).
"""
import json
import re
import shutil
import subprocess
from functools import lru_cache

import pytest

from conftest import NOTEBOOKS, ROOT

PDF = ROOT / "_build" / "pdf" / "dq8-course.pdf"
#: Budget of the PDF's size [bytes] (issue 25): a byte count, stable on any machine.
MOST_BYTES = 20 * 1024 * 1024
#: What raw MyST looks like when a directive or role was not rendered.
RAW_MYST = re.compile(r":::|\{cite|\{exercise|\{solution|\{doc\}|\{math\}|\{ref\}|```\{")
#: Replay cells are the only cells tagged so (tests/notebooks/test_notebook_contract.py).
REPLAY_TAG = "nbval-ignore-output"


@lru_cache(maxsize=None)
def pdf_text():
    if not PDF.is_file():
        pytest.fail(f"{PDF} is missing: run `make pdf` (make test builds it).")
    if shutil.which("pdftotext") is None:
        pytest.fail("pdftotext is missing: run `bash .ci/install-tex` "
                    "(or: sudo apt-get install poppler-utils).")
    text = subprocess.run(["pdftotext", "-layout", "-enc", "UTF-8", str(PDF), "-"],
                          capture_output=True, text=True, check=True).stdout
    return text


def flat(text):
    """Words only, one space apart (pdftotext breaks and hyphenates lines)."""
    text = text.replace("\u2019", "'").replace("\u2018", "'")
    text = re.sub(r"-\n\s*", "", text)
    return re.sub(r"\s+", " ", text).strip()


def _markdown_cells(notebook):
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    return [("".join(c["source"]), c.get("id")) for c in cells if c["cell_type"] == "markdown"]


MATH = "\x00"   # where a heading has math: typeset apart, matched by anything short


def headings(notebook):
    """The notebook's section headings, as words (markup removed, math as MATH)."""
    found = []
    for source, _ in _markdown_cells(notebook):
        fence = False
        for line in source.splitlines():
            if line.startswith("```"):
                fence = not fence
            match = re.match(r"^(#{1,4})\s+(.*)$", line)
            if match and not fence:
                title = re.sub(r"\$[^$]*\$", f" {MATH} ", match.group(2))
                title = re.sub(r"\{[a-z]+\}`([^`<]*)[^`]*`", r"\1", title)   # roles
                title = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", title)         # links
                title = re.sub(r"[`*]", "", title)
                found.append(" ".join(title.split()))
    return [title for title in found if title.strip(MATH + " ")]


def heading_pattern(title):
    """Its words in order, whatever pdftotext put between them."""
    parts = []
    for word in title.split():
        if word == MATH:
            parts.append(r".{0,60}?")
        else:
            word = re.sub(r"^\W+|\W+$", "", word.lower())
            if word:
                parts.append(re.escape(word))
    return r"\W*".join(parts)


def replay_cells(notebook):
    cells = json.loads(notebook.read_text(encoding="utf-8"))["cells"]
    return [c.get("id") for c in cells if c["cell_type"] == "code"
            and REPLAY_TAG in c.get("metadata", {}).get("tags", [])]


def test_the_pdf_is_there_and_within_its_size():
    assert PDF.is_file(), f"{PDF} is missing: run `make pdf`"
    size = PDF.stat().st_size
    assert 100_000 < size <= MOST_BYTES, f"the PDF is {size / 1e6:.1f} MB (budget 20 MB)"


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_every_heading_of_every_notebook_is_in_the_pdf(notebook):
    text = flat(pdf_text()).lower()
    missing = []
    for title in headings(notebook):
        if not re.search(heading_pattern(title), text):
            missing.append(title)
    assert not missing, f"{notebook.name}: headings missing from the PDF: {missing}"
    assert headings(notebook), f"{notebook.name}: no heading found (the reader is broken)"


def test_no_raw_myst_in_the_pdf():
    hits = [m.group(0) + " in «" + flat(pdf_text()[max(0, m.start() - 60):m.end() + 60]) + "»"
            for m in RAW_MYST.finditer(pdf_text())]
    assert not hits, f"raw MyST in the PDF: {hits[:5]}"


def _exercise_numbers():
    from robots.exercises.registry import exercises
    return sorted({exercise.number for exercise in exercises()})


def test_every_exercise_is_in_the_pdf_with_its_solution_at_its_chapters_end():
    from robots.exercises.registry import exercises
    text = flat(pdf_text())
    chapters = {}
    for exercise in exercises():
        chapters.setdefault(exercise.chapter, []).append(exercise.number)
    assert chapters, "the registry lists no exercise"
    for chapter, numbers in chapters.items():
        asked, solved = [], []
        for n in sorted(numbers):
            exercise = re.search(rf"\bExercise {n}\b", text)
            solution = re.search(rf"\bSolution to Exercise {n}\b", text)
            assert exercise, f"Exercise {n} is not in the PDF"
            assert solution, f"the solution to Exercise {n} is not in the PDF"
            asked.append(exercise.start())
            solved.append(solution.start())
        # Never inline: every solution after the chapter's last exercise,
        # in a Solutions section that starts after it.
        assert max(asked) < min(solved), \
            f"{chapter.notebook}: a solution comes before the chapter's last exercise"
        heading = text.rfind(" Solutions ", max(asked), min(solved))
        assert heading != -1, f"{chapter.notebook}: no Solutions section before its solutions"
        assert solved == sorted(solved), f"{chapter.notebook}: solutions out of order"


def test_every_replay_is_a_strip_of_keyframes_with_its_live_address():
    text = flat(pdf_text())
    expected = {nb: len(replay_cells(nb)) for nb in NOTEBOOKS}
    assert sum(expected.values()) > 0, f"no cell tagged {REPLAY_TAG}: the contract changed"
    strips = re.findall(r"Keyframes of the replay at t = 0\.00 s", text)
    assert len(strips) == sum(expected.values()), \
        f"{len(strips)} strips in the PDF for {sum(expected.values())} replay cells"
    assert len(re.findall(r"Live replay: https:\s*//", text)) == len(strips)
    linked = {url for _, url in links("/URI")}
    for notebook, count in expected.items():
        if count:
            page = notebook.relative_to(ROOT).with_suffix(".html").as_posix()
            assert any(url.endswith("/" + page) and ".github.io/" in url for url in linked), \
                f"no link to the live page of {notebook.name}"


def test_one_bibliography():
    text = pdf_text()
    # Each entry is listed once: one bibliography at the end, not one per page
    # (the HTML pages keep their own lists; book/_ext/pdf_book.py).
    entries = re.findall(r"^\s*\[Adorno and Marinho, 2021\]\s+Bruno", text, re.M)
    assert len(entries) == 1, f"the entry Adorno and Marinho, 2021 is listed {len(entries)} times"
    assert len(re.findall(r"^Bibliography\s+\d+\s*$", text, re.M)) == 1, \
        "the contents should list one Bibliography"
    assert not re.search(r"^\s*References\s*$", text, re.M), "an empty References section"


@lru_cache(maxsize=None)
def pdf_reader():
    import pypdf

    return pypdf.PdfReader(PDF)


def links(kind):
    """Every link of the PDF of one kind: "/GoTo" (within it: page number and
    destination name) or "/URI" (leaving it: page number and address)."""
    field = {"/GoTo": "/D", "/URI": "/URI"}[kind]
    found = []
    for number, page in enumerate(pdf_reader().pages):
        for annotation in page.get("/Annots") or []:
            annotation = annotation.get_object()
            action = annotation.get("/A")
            action = action.get_object() if action is not None else {}
            if annotation.get("/Subtype") == "/Link" and action.get("/S") == kind:
                found.append((number, str(action[field])))
    return found


def page_words(number):
    """The words of one page (0-based): pdftotext ends each page with a form feed."""
    return flat(pdf_text().split("\f")[number])


def test_every_internal_link_lands_on_a_destination_and_each_citation_on_its_entry():
    """A link whose destination is missing does nothing when clicked: the
    PDF's one bibliography must carry the anchor of every page's citations."""
    reader = pdf_reader()
    named = reader.named_destinations
    internal = links("/GoTo")
    missing = sorted({(name, page + 1) for page, name in internal if name not in named})
    assert not missing, (f"{len(missing)} internal links of the PDF go nowhere (destination, "
                         f"page): {missing[:8]}")
    # Each citation as LaTeX wrote it, \hyperlink{cite.PAGE:ID}{its text}, and
    # the entry of the bibliography each anchor is in (its \bibitem's own, or
    # one it carries for a page's copy of it).
    tex = (ROOT / "_build" / "latex" / "dq8-course.tex").read_text(encoding="utf-8")
    plain = lambda text: re.sub(r"\\sphinxstyleemphasis\{([^}]*)\}", r"\1", text)
    texts = {}
    for key, text in re.findall(r"\\hyperlink\{(cite\.[^}]+)\}\{((?:[^{}]|\{[^}]*\})+)\}", tex):
        texts.setdefault(key, set()).add(plain(text))
    entries = {}
    bibliography = tex[tex.index(r"\begin{sphinxthebibliography}"):]
    for label, key, body in re.findall(r"\\bibitem\[([^\]]*)\]\{([^}]*)\}(.*?)"
                                       r"(?=\\bibitem|\\end\{sphinxthebibliography\})",
                                       bibliography, re.S):
        for anchor in ["cite." + key, *re.findall(r"\\hypertarget\{(cite\.[^}]+)\}", body)]:
            entries[anchor] = plain(label)
    citations = [name for _, name in internal if name.startswith("cite.")]
    # (A citation broken across two lines is two links.)
    assert set(citations) == set(texts) and \
        len(citations) >= sum(len(re.findall(r"\\hyperlink\{" + re.escape(key) + "\\}", tex))
                              for key in texts) > 20, \
        "not every citation of the text is a link in the PDF"
    assert {name.split(":")[0] for name in citations} >= {
        "cite.book/intro", "cite.notebooks/dq8_optimization_based_robot_control",
        "cite.notebooks/dq8_going_further"}, "citations of every chapter are links"
    for name in sorted(set(citations)):
        entry = entries.get(name)
        assert entry and all(text in entry for text in texts[name]), \
            f"the citation {texts[name]} ({name}) is anchored in the entry {entry}"
        page = reader.get_destination_page_number(named[name])
        assert f"[{entry}]" in page_words(page), \
            f"the citation {texts[name]} ({name}) lands on page {page + 1}, not on [{entry}]"


def test_the_figures_are_vector_only_the_strips_and_their_codes_are_images():
    """make pdf keeps every matplotlib figure as a vector PDF (the Makefile's
    DQ8_PRINT_FIGURES): the PDF's only raster images are the keyframe strips
    and their QR codes (each with its transparency mask)."""
    listing = subprocess.run(["pdfimages", "-list", str(PDF)], capture_output=True,
                             text=True, check=True).stdout.splitlines()[2:]
    images = [line.split() for line in listing if line.split() and line.split()[2] == "image"]
    strips = len(re.findall(r"Keyframes of the replay at t = 0\.00 s", flat(pdf_text())))
    assert strips > 0
    assert len(images) == 2 * strips, \
        f"{len(images)} raster images for {strips} strips and their QR codes: a figure " \
        "was printed as a bitmap (is DQ8_PRINT_FIGURES set for the build?)"
