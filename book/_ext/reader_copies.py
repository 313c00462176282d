"""Reader copies: the course's notebooks as plain Jupyter renders them.

The notebooks under ``notebooks/`` are written in MyST for the book. Plain
Jupyter (JupyterLab, Notebook 7, Colab) shows MyST's directives and roles as
raw text, so students read *reader copies*, generated from the sources here
and never committed:

- admonitions (``note``, ``tip``, ``warning``, ... and ``admonition`` with a
  title) and exercises become titled boxes: quotation blocks with the title
  in bold, which every Jupyter front end draws in its theme's colours;
- solutions (``:class: dropdown``) become ``<details>`` folds, closed;
- admonitions show an icon and their kind in the title ("⚠ Warning: ..."),
  so that a warning does not read as an exercise, with or without colour;
- ``{cite:p}``, ``{cite:t}`` become author-year text (with their pre- and
  post-text, ``{cite:p}`marinho2019dynamic{Eq. 3}```), and the notebook's
  references cell (a ``{bibliography}`` filtered to the page, as the book
  shows it) becomes the list of the works it cites, labelled and sorted as
  the book labels and sorts them (``AuthorYearStyle``, which the book uses);
- ``{doc}`` links become links to the page in the published book, and
  ``{download}`` links to the file the published book offers;
- a target label, ``(name)=``, is dropped (the book shows nothing for it);
- ``{math}`` becomes ``$...$``; dollar math is left as it is;
- code cells tagged ``hide-input`` get their input collapsed, as in the book.

Any other MyST construct is refused with an error naming the notebook and
the cell, so that a new construct cannot reach students as raw text.

This one module is used three ways: ``make lab`` (``python
book/_ext/reader_copies.py DEST``), the book build (as a Sphinx extension:
the download button's ``.ipynb`` is the reader copy, and the Colab and
Binder buttons open it), Binder's ``postBuild`` and the tests.

Writing into a folder never overwrites a student's work: a copy is
regenerated only when it is missing or unchanged since it was generated (its
SHA-256 is recorded in ``MANIFEST``); an edited one is kept and reported.
"""
import hashlib
import html
import importlib.util
import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
import yaml

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOKS = ROOT / "notebooks"
#: Where ``make lab`` writes the reader copies (gitignored).
LAB_DIR = ROOT / "lab"
#: The branch that CI publishes the reader copies to, for the Colab button.
READER_BRANCH = "reader-copies"
#: What was written into a folder: relative path -> SHA-256 of the bytes written.
MANIFEST = ".reader-copies.json"

# The admonitions the converter knows, with the title the book shows when the
# directive has none.
DEFAULT_TITLES = {
    "note": "Note", "seealso": "See also", "important": "Important", "hint": "Hint",
    "tip": "Tip", "warning": "Warning", "caution": "Caution", "attention": "Attention",
    "danger": "Danger", "error": "Error",
}
# The options each directive may carry; any other is refused.
OPTIONS = {"admonition": {"class"}, "exercise": {"label", "class"},
           "solution": {"label", "class"}, **{kind: {"class"} for kind in DEFAULT_TITLES}}
ROLES = {"cite", "cite:p", "cite:t", "doc", "download", "math"}
# What an admonition's title starts with in a reader copy: an icon and the
# kind, so that a warning reads as one in any theme, and unlike an exercise.
ICONS = {"note": "ℹ", "seealso": "ℹ", "important": "ℹ", "hint": "ℹ", "tip": "ℹ",
         "warning": "⚠", "caution": "⚠", "attention": "⚠", "danger": "⚠", "error": "⚠"}
# The references cell: the one block of the book's {bibliography} a notebook
# may hold, the list of the works cited on its page.
BIBLIOGRAPHY_FENCE = "{bibliography}"
BIBLIOGRAPHY_FILTER = ":filter: docname in docnames"
REFERENCES_PLACEHOLDER = "\x00references\x00"

COLON_FENCE = re.compile(r"^(?P<indent> *)(?P<colons>:{3,})(?P<rest>.*)$")
DIRECTIVE = re.compile(r"^\{(?P<name>[^{}\s]+)\}\s*(?P<argument>.*)$")
OPTION = re.compile(r"^:(?P<key>[\w-]+):\s*(?P<value>.*)$")
CODE_FENCE = re.compile(r"^(?P<indent> *)(?P<fence>`{3,}|~{3,})(?P<info>.*)$")
# A code span, with the role that may stand right before it.
CODE_SPAN = re.compile(r"(?:\{(?P<role>[^{}\s`]+)\})?(?P<ticks>`+)(?P<body>.+?)(?<!`)(?P=ticks)(?!`)")
# MyST syntax outside code that plain Markdown would show as text.
LINE_SYNTAX = [
    (re.compile(r"^\s*%"), "a MyST comment line, % ..."),
    (re.compile(r"^\s*\+\+\+"), "a block break, +++"),
    (re.compile(r"^:\s"), "a definition list item, : ..."),
    (re.compile(r"\$\$\s*\([\w.:-]+\)\s*$"), "an equation label, $$ (name)"),
]
INLINE_SYNTAX = [
    (re.compile(r"\{\{"), "a substitution, {{ ... }}"),
    (re.compile(r"\[\^[^\]]+\]"), "a footnote, [^...]"),
    (re.compile(r"\{[\w:-]+\}(?=`)"), "a role"),
]


class ReaderCopyError(ValueError):
    """A construct the converter does not know; says where and what to do."""


@dataclass
class Context:
    """What converting one notebook needs, and what it collects."""
    notebook: Path                 # the source, for messages and {doc} paths
    bibliography: dict             # key -> pybtex Entry
    site: str                      # the published book, ending in "/"
    first_exercise: int = 1        # the book numbers exercises across its pages
    exercises: dict = field(default_factory=dict)   # label -> (number, title)
    exercise_count: int = 0
    cited: list = field(default_factory=list)       # keys, in order of first use
    references_cell: str = None                     # the cell holding the {bibliography}
    cell: str = "?"

    def fail(self, what):
        name = self.notebook.relative_to(ROOT) if self.notebook.is_relative_to(ROOT) else self.notebook
        raise ReaderCopyError(
            f"{name}, cell {self.cell}: {what}. The reader copies (book/_ext/reader_copies.py) "
            f"know only: admonitions ({', '.join(['admonition', *DEFAULT_TITLES])}), exercise, solution, "
            f"a {BIBLIOGRAPHY_FENCE} block with {BIBLIOGRAPHY_FILTER}, target labels, "
            f"the roles {', '.join(sorted(ROLES))} and dollar math. Write it with one of those, "
            f"or teach the converter the new construct.")


# ------------------------------------------------------------ bibliography --

def _surnames(entry):
    people = entry.persons.get("author") or entry.persons.get("editor") or []
    return [" ".join(person.last_names) for person in people]


def _plain(text):
    """pybtex's text of a BibTeX field, braces and escapes removed."""
    return text.replace("{", "").replace("}", "").replace("\\&", "&").replace("--", "–")


def author_year(entry, textual=False, pre="", post=""):
    """``Marinho et al., 2019`` (parenthetical) or ``Marinho et al. (2019)``
    (textual), as sphinxcontrib-bibtex's author_year style writes them, with
    the citation's pre-text before and its post-text after the year."""
    names = [_plain(name) for name in _surnames(entry)]
    authors = (names[0] if len(names) == 1 else f"{names[0]} and {names[1]}" if len(names) == 2
               else f"{names[0]} et al.")
    year = entry.fields.get("year", "n.d.") + (f", {post}" if post else "")
    if textual:
        return f"{pre + ' ' if pre else ''}{authors} ({year})"
    return f"{pre + ' ' if pre else ''}{authors}, {year}"


#: The pybtex style of both reference lists, the book's (``bibtex_default_style``
#: in _config.yml) and the reader copies': pybtex's plain entries, labelled
#: as the text cites them (``Marinho et al., 2019``), sorted by author and year.
STYLE = "dq8_author_year"
#: The book's citations in the text (``bibtex_reference_style``): author-year
#: in round brackets, several works separated by semicolons, as the reader
#: copies write them (sphinxcontrib-bibtex's own uses square brackets and commas).
REFERENCE_STYLE = "dq8_author_year_round"


def _sorted(entries):
    """Entries in the order both lists and a citation of several works use."""
    from pybtex.plugin import find_plugin

    _register_style()
    return list(find_plugin("pybtex.style.formatting", STYLE)().sort(entries))


def _register_style():
    import dataclasses

    from pybtex.plugin import register_plugin
    from pybtex.style.formatting.plain import Style as PlainStyle
    from pybtex.style.labels import BaseLabelStyle
    from sphinxcontrib.bibtex.plugin import register_plugin as register_bibtex_plugin
    from sphinxcontrib.bibtex.style.referencing import BracketStyle
    from sphinxcontrib.bibtex.style.referencing.author_year import AuthorYearReferenceStyle

    class AuthorYearLabels(BaseLabelStyle):
        def format_labels(self, sorted_entries):
            for entry in sorted_entries:
                yield author_year(entry)

    class AuthorYearStyle(PlainStyle):
        default_label_style = AuthorYearLabels
        default_sorting_style = "author_year_title"

    def round_brackets():
        return BracketStyle(left="(", right=")", sep="; ", sep2="; ", last_sep="; ")

    @dataclasses.dataclass
    class RoundAuthorYear(AuthorYearReferenceStyle):
        bracket_textual: BracketStyle = dataclasses.field(default_factory=round_brackets)
        bracket_parenthetical: BracketStyle = dataclasses.field(default_factory=round_brackets)
        bracket_author: BracketStyle = dataclasses.field(default_factory=round_brackets)
        bracket_label: BracketStyle = dataclasses.field(default_factory=round_brackets)
        bracket_year: BracketStyle = dataclasses.field(default_factory=round_brackets)

    register_plugin("pybtex.style.formatting", STYLE, AuthorYearStyle, force=True)
    register_bibtex_plugin("sphinxcontrib.bibtex.style.referencing", REFERENCE_STYLE, RoundAuthorYear,
                           force=True)


def reference_list(entries):
    """The Markdown list of these pybtex entries, as the book's bibliography
    lists them: ``- **[label]** entry``, in the style's order."""
    from pybtex.plugin import find_plugin

    _register_style()
    style = find_plugin("pybtex.style.formatting", STYLE)()
    return "\n".join(f"- **[{item.label}]** {_plain(item.text.render_as('markdown'))}"
                     for item in style.format_entries(entries))


def load_bibliography(root=ROOT):
    from pybtex.database import parse_file

    config = yaml.safe_load((root / "_config.yml").read_text())
    entries = {}
    for name in config.get("bibtex_bibfiles", []):
        entries.update(parse_file(str(root / name), bib_format="bibtex").entries)
    return entries


def published_site(root=ROOT):
    """The book's address on GitHub Pages, from _config.yml's repository.url."""
    repository = _repository(root)
    return f"https://{repository.owner.lower()}.github.io/{repository.repo}/"


def _repository(root=ROOT):
    # The one reader of repository.url (.ci/repository_url.py), not a second one.
    spec = importlib.util.spec_from_file_location("repository_url", ROOT / ".ci" / "repository_url.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.configured(root)


# ---------------------------------------------------------------- inline --

def _title_of(path):
    if path.suffix == ".ipynb":
        cells = nbformat.read(path, as_version=4).cells
        text = next((c.source for c in cells if c.cell_type == "markdown"), "")
    else:
        text = path.read_text(encoding="utf-8")
    heading = re.search(r"^# (.+)$", text, re.M)
    return heading[1].strip() if heading else path.stem


def _doc_link(body, context):
    match = re.fullmatch(r"(?P<text>.+?)\s*<(?P<target>[^<>]+)>", body)
    text, target = (match["text"], match["target"]) if match else (None, body)
    base = ROOT if target.startswith("/") else context.notebook.parent
    page = (base / target.lstrip("/")).resolve()
    for suffix in (".md", ".ipynb"):
        if page.with_suffix(suffix).is_file():
            source = page.with_suffix(suffix)
            break
    else:
        context.fail(f"{{doc}}`{body}` names no page of the book (no .md or .ipynb there)")
    docname = source.relative_to(ROOT).with_suffix("").as_posix()
    return f"[{text or _title_of(source)}]({context.site}{docname}.html)"


def _citation(role, body, context):
    # sphinxcontrib-bibtex's own parser of "{pre}key{post}, ...", which the book uses.
    from sphinxcontrib.bibtex.citation_target import parse_citation_targets

    try:
        targets = list(parse_citation_targets(body))
    except ValueError:
        context.fail(f"{{{role}}}`{body}` is not a list of keys, each written key, "
                     f"{{pre-text}}key or key{{post-text}}")
    for target in targets:
        if target.key not in context.bibliography:
            context.fail(f"{{{role}}}`{body}` cites {target.key!r}, which is in no bibliography "
                         f"file of _config.yml (bibtex_bibfiles)")
        if target.key not in context.cited:
            context.cited.append(target.key)
    # Several works in the order the book cites them (sorted as its lists are).
    by_entry = {id(context.bibliography[t.key]): t for t in targets}
    cited = [(entry, by_entry[id(entry)].pre, by_entry[id(entry)].post)
             for entry in _sorted([context.bibliography[t.key] for t in targets])]
    if role == "cite:t":
        return ", ".join(author_year(entry, True, pre, post) for entry, pre, post in cited)
    return "(" + "; ".join(author_year(entry, False, pre, post) for entry, pre, post in cited) + ")"


def _download_link(body, context):
    """A {download} link, to where the published book serves the file: the
    folder name Sphinx's own DownloadFiles gives it (tests/notebooks/
    test_reader_copies.py compares it with the built page's link)."""
    from sphinx.util import DownloadFiles

    match = re.fullmatch(r"(?P<text>.+?)\s*<(?P<target>[^<>]+)>", body)
    text, target = (match["text"], match["target"]) if match else (None, body)
    base = ROOT if target.startswith("/") else context.notebook.parent
    path = (base / target.lstrip("/")).resolve()
    if not path.is_relative_to(ROOT):
        context.fail(f"{{download}}`{body}` names a file outside the repository")
    served = DownloadFiles().add_file("", path.relative_to(ROOT).as_posix())
    return f"[{text or path.name}]({context.site}_downloads/{served})"


def _inline(text, context):
    """One line outside code blocks: roles converted, code spans kept."""
    out, position = [], 0
    for match in CODE_SPAN.finditer(text):
        out.append(_checked_text(text[position:match.start()], context))
        role, body = match["role"], match["body"]
        if role is None:
            out.append(match[0])
        elif role not in ROLES:
            context.fail(f"the role {{{role}}} is not known")
        elif role == "doc":
            out.append(_doc_link(body.strip(), context))
        elif role == "download":
            out.append(_download_link(body.strip(), context))
        elif role == "math":
            out.append(f"${body}$")
        else:
            out.append(_citation(role, body.strip(), context))
        position = match.end()
    out.append(_checked_text(text[position:], context))
    return "".join(out)


def _checked_text(text, context):
    for pattern, what in INLINE_SYNTAX:
        if pattern.search(text):
            context.fail(f"{what} ({text.strip()[:60]!r}) is MyST that plain Jupyter shows as text")
    return text


# ----------------------------------------------------------------- blocks --

def _convert_lines(lines, context):
    out, k = [], 0
    while k < len(lines):
        line = lines[k]
        code = CODE_FENCE.match(line)
        if code and code["info"].strip() == BIBLIOGRAPHY_FENCE:
            k = _references(lines, k, code, out, context)
            continue
        if code:
            if code["info"].strip().startswith("{"):
                context.fail(f"the directive {code['info'].strip()!r} in a backtick fence is not known")
            end = _fence_end(lines, k, code)
            out.extend(lines[k:end + 1])
            k = end + 1
            continue
        colon = COLON_FENCE.match(line)
        if colon:
            k = _directive(lines, k, colon, out, context)
            continue
        if TARGET_LABEL.match(line):
            k += 1      # the book shows nothing for it either
            continue
        for pattern, what in LINE_SYNTAX:
            if pattern.search(line):
                context.fail(f"{what} ({line.strip()[:60]!r}) is MyST that plain Jupyter shows as text")
        out.append(_inline(line, context))
        k += 1
    return out


TARGET_LABEL = re.compile(r"^\s*\([\w.:-]+\)=\s*$")


def _references(lines, start, code, out, context):
    """The notebook's references cell: its {bibliography} block, filtered to
    the page, is where the list of the works cited goes (reader_notebook)."""
    end = _fence_end(lines, start, code)
    options = [line.strip() for line in lines[start + 1:end] if line.strip()]
    if options != [BIBLIOGRAPHY_FILTER]:
        context.fail(f"a {BIBLIOGRAPHY_FENCE} block must hold exactly {BIBLIOGRAPHY_FILTER!r} "
                     f"(the works cited on this page), not {options}")
    if context.references_cell is not None:
        context.fail(f"a second {BIBLIOGRAPHY_FENCE} block (the first is in cell "
                     f"{context.references_cell}): a notebook has one references cell")
    context.references_cell = context.cell
    out.append(REFERENCES_PLACEHOLDER)
    return end + 1


def _fence_end(lines, start, code):
    fence = code["fence"]
    closing = re.compile(rf"^ *{re.escape(fence[0])}{{{len(fence)},}}\s*$")
    for k in range(start + 1, len(lines)):
        if closing.match(lines[k]):
            return k
    return len(lines) - 1     # an unclosed fence runs to the end, as in CommonMark


def _directive(lines, start, colon, out, context):
    directive = DIRECTIVE.match(colon["rest"])
    if colon["indent"] or not directive:
        context.fail(f"the colon fence {lines[start].strip()[:60]!r} is not a directive the "
                     f"converter knows (directives start a line with :::{{name}})")
    name, argument = directive["name"], directive["argument"].strip()
    if name not in OPTIONS:
        context.fail(f"the directive {{{name}}} is not known")
    closing = re.compile(rf"^:{{{len(colon['colons'])},}}\s*$")
    k, options = start + 1, {}
    while k < len(lines) and OPTION.match(lines[k]):
        option = OPTION.match(lines[k])
        if option["key"] not in OPTIONS[name]:
            context.fail(f"the option :{option['key']}: of {{{name}}} is not known")
        options[option["key"]] = option["value"].strip()
        k += 1
    body, in_code = [], None
    while k < len(lines):
        if in_code is None and closing.match(lines[k]):
            break
        code = CODE_FENCE.match(lines[k])
        if code and in_code is None:
            in_code = code
        elif in_code is not None and re.match(
                rf"^ *{re.escape(in_code['fence'][0])}{{{len(in_code['fence'])},}}\s*$", lines[k]):
            in_code = None
        body.append(lines[k])
        k += 1
    else:
        context.fail(f"the directive {{{name}}} opened by {lines[start].strip()[:60]!r} is never closed")
    content = _convert_lines(body, context)
    out.extend(_box(name, argument, options, content, context))
    return k + 1


def _classes(name, options, context):
    classes = options.get("class", "").split()
    for cls in classes:
        if cls not in DEFAULT_TITLES and cls != "dropdown":
            context.fail(f"the class {cls!r} of {{{name}}} is not known")
    return classes


def _box(name, argument, options, content, context):
    classes = _classes(name, options, context)
    if name == "exercise":
        number = context.first_exercise + context.exercise_count
        context.exercise_count += 1
        if "label" in options:
            context.exercises[options["label"]] = (number, argument)
        title = f"Exercise {number}" + (f" ({argument})" if argument else "")
    elif name == "solution":
        if argument not in context.exercises:
            context.fail(f"the solution names {argument!r}, which is the label of no exercise above it")
        number, exercise_title = context.exercises[argument]
        title = f"Solution to Exercise {number}" + (f" ({exercise_title})" if exercise_title else "")
    elif name == "admonition":
        if not argument:
            context.fail("an {admonition} needs a title")
        title = argument
    else:
        if argument:
            context.fail(f"{{{name}}} takes no title (use {{admonition}} with :class: {name})")
        title = DEFAULT_TITLES[name]
    title = _inline(title, context)
    kind = name if name in ICONS else next((cls for cls in classes if cls in ICONS), None)
    if kind is not None:
        word = DEFAULT_TITLES[kind]
        title = f"{ICONS[kind]} {word}" + ("" if title == word else f": {title}")
    while content and not content[0].strip():
        content = content[1:]
    while content and not content[-1].strip():
        content = content[:-1]
    if "dropdown" in classes:
        # Markdown inside <details> needs the blank lines around it.
        return ["<details>", f"<summary><b>{_html_title(title)}</b></summary>", "", *content, "",
                "</details>"]
    # A quotation block: JupyterLab, Notebook 7 and Colab draw it as a box with a
    # bar, in the theme's own text colours. (JupyterLab's div.alert boxes keep a
    # light background in the dark theme, at a contrast of 2.1 to 3.5.)
    body = _one_line_display_math("\n".join(content)).split("\n")
    return [f"> **{title}**", ">", *[f"> {line}" if line.strip() else ">" for line in body]]


def _one_line_display_math(text):
    # In a quotation every line starts with "> ", which would land inside a
    # multi-line $$...$$; TeX reads the block the same on one line.
    return re.sub(r"\$\$(.+?)\$\$", lambda m: "$$" + " ".join(m[1].split("\n")) + "$$", text, flags=re.S)


def _html_title(title):
    # A <summary> is HTML: its Markdown is not parsed; keep math, escape the rest.
    parts = re.split(r"(\$[^$]+\$)", title)
    return "".join(part if part.startswith("$") else
                   re.sub(r"`([^`]+)`", r"<code>\1</code>", html.escape(part, quote=False))
                   for part in parts)


# -------------------------------------------------------------- notebooks --

def convert_markdown(source, context):
    return "\n".join(_convert_lines(source.split("\n"), context))


EXERCISE_FENCE = re.compile(r"^:{3,}\{exercise\}", re.M)


def toc_notebooks(root=ROOT):
    """The notebooks that are pages of the book, in the order of _toc.yml."""
    found = []

    def walk(entry):
        if isinstance(entry, dict):
            name = str(entry.get("file", ""))
            if (root / f"{name.removesuffix('.ipynb')}.ipynb").is_file():
                found.append((root / f"{name.removesuffix('.ipynb')}.ipynb").resolve())
            for value in entry.values():
                for child in value if isinstance(value, list) else []:
                    walk(child)

    walk(yaml.safe_load((root / "_toc.yml").read_text()))
    return found


def first_exercise_number(path, root=ROOT):
    """1 + the exercises of the pages before this one: the book numbers them
    across pages (sphinx-exercise), so Exercise 10 is the same in both."""
    pages = toc_notebooks(root)
    if Path(path).resolve() not in pages:
        return 1
    before = 0
    for notebook in pages[:pages.index(Path(path).resolve())]:
        before += sum(len(EXERCISE_FENCE.findall(cell.source))
                      for cell in nbformat.read(notebook, as_version=4).cells if cell.cell_type == "markdown")
    return before + 1


def reader_notebook(path, bibliography=None, site=None):
    """The reader copy of the notebook at ``path``, as a NotebookNode."""
    nb = nbformat.read(path, as_version=4)
    context = Context(Path(path).resolve(), load_bibliography() if bibliography is None else bibliography,
                      published_site() if site is None else site, first_exercise_number(path))
    for cell in nb.cells:
        context.cell = cell.get("id", "?")
        if cell.cell_type == "markdown":
            converted = convert_markdown(cell.source, context)
            if converted != cell.source:
                cell.source = converted
                # A solution cell collapsed in the source is folded by <details> now.
                cell.metadata.get("jupyter", {}).pop("source_hidden", None)
                if cell.metadata.get("jupyter") == {}:
                    del cell.metadata["jupyter"]
        elif cell.cell_type == "code" and "hide-input" in cell.metadata.get("tags", []):
            cell.metadata.setdefault("jupyter", {})["source_hidden"] = True
    if context.cited and context.references_cell is None:
        context.cell = "(none)"
        context.fail(f"the notebook cites {', '.join(context.cited)} but has no references cell: "
                     f"end it with a markdown cell '## References' holding a {BIBLIOGRAPHY_FENCE} "
                     f"block with {BIBLIOGRAPHY_FILTER}, where the book lists them")
    if context.references_cell is not None:
        [cell] = [c for c in nb.cells if c.get("id", "?") == context.references_cell]
        listed = (reference_list([context.bibliography[key] for key in context.cited])
                  if context.cited else "(This notebook cites no work.)")
        cell.source = cell.source.replace(REFERENCES_PLACEHOLDER, listed)
    source = Path(path).resolve()
    nb.metadata["dq8_reader_copy"] = {
        "source": (source.relative_to(ROOT) if source.is_relative_to(ROOT) else source).as_posix(),
        "note": "Generated from the source by book/_ext/reader_copies.py; edit the source, not this copy.",
    }
    nbformat.validate(nb)
    return nb


def notebook_bytes(nb):
    return (nbformat.writes(nb) + "\n").encode("utf-8")


def sources(notebooks=NOTEBOOKS):
    """Each source notebook, and the other files that sit beside it and that
    it imports (the homework solutions' .py files), relative to ``notebooks``."""
    for path in sorted(notebooks.rglob("*.ipynb")):
        if ".ipynb_checkpoints" in path.parts:
            continue
        yield path, sorted(path.parent.glob("*.py"))


def planned_files(notebooks=NOTEBOOKS):
    """Relative path -> bytes, for every file of the reader folder."""
    bibliography, site = load_bibliography(), published_site()
    files = {}
    for path, companions in sources(notebooks):
        relative = path.relative_to(notebooks)
        files[relative.as_posix()] = notebook_bytes(reader_notebook(path, bibliography, site))
        for companion in companions:
            files[(relative.parent / companion.name).as_posix()] = companion.read_bytes()
    return files


def _sha(data):
    return hashlib.sha256(data).hexdigest()


def write_reader_copies(dest, notebooks=NOTEBOOKS, files=None):
    """Write the reader folder ``dest``; returns (written, kept). ``kept``
    lists the files the student changed since they were generated, left as
    they are, each with whether the course's version has changed since."""
    dest = Path(dest)
    files = planned_files(notebooks) if files is None else files
    manifest_path = dest / MANIFEST
    manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
    written, kept = [], []
    for relative, data in files.items():
        target = dest / relative
        current = target.read_bytes() if target.exists() else None
        if current is not None and current != data and _sha(current) != manifest.get(relative):
            kept.append((relative, manifest.get(relative) != _sha(data)))
            continue
        if current != data:
            target.parent.mkdir(parents=True, exist_ok=True)
            temporary = target.with_name(target.name + ".tmp")
            temporary.write_bytes(data)
            temporary.replace(target)
            written.append(relative)
        manifest[relative] = _sha(data)
    dest.mkdir(parents=True, exist_ok=True)
    manifest_path.write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    return written, kept


def main(argv):
    if len(argv) != 1 or argv[0].startswith("-"):
        print("usage: python book/_ext/reader_copies.py DEST   (make lab writes lab/)", file=sys.stderr)
        return 2
    dest = Path(argv[0])
    try:
        written, kept = write_reader_copies(dest)
    except ReaderCopyError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    for relative in written:
        print(f"reader copy written: {dest / relative}")
    for relative, outdated in kept:
        newer = " The course's version has changed since." if outdated else ""
        print(f"kept {dest / relative}: you changed it since it was generated, so it was not "
              f"replaced.{newer} For a fresh copy, rename or delete it and run `make lab` again.")
    return 0


# ---------------------------------------------------------- Sphinx (book) --

def _download_reader_copies(app, exception):
    """The download button's .ipynb (_sources/...) becomes the reader copy."""
    if exception is not None or app.builder.format != "html":
        return
    from sphinx.errors import ExtensionError

    bibliography, site = load_bibliography(), published_site()
    for path, _ in sources():
        target = Path(app.outdir) / "_sources" / path.relative_to(ROOT)
        if not target.parent.is_dir():
            continue      # a notebook that is not a page of the book
        try:
            target.write_bytes(notebook_bytes(reader_notebook(path, bibliography, site)))
        except ReaderCopyError as error:
            raise ExtensionError(f"reader_copies: {error}") from error


def colab_url(docname, root=ROOT):
    """The reader copy of a notebook page on the branch that CI publishes."""
    repository = _repository(root)
    relative = (ROOT / docname).with_suffix(".ipynb").relative_to(NOTEBOOKS).as_posix()
    return (f"https://colab.research.google.com/github/{repository.owner}/{repository.repo}"
            f"/blob/{READER_BRANCH}/{relative}")


def binder_url(docname, root=ROOT):
    """The reader copy of a notebook page on Binder: Binder builds main, whose
    postBuild writes the reader copies into lab/ as `make lab` does, and
    opens the page's copy there in JupyterLab."""
    repository = _repository(root)
    config = yaml.safe_load((root / "_config.yml").read_text())
    hub = config["launch_buttons"]["binderhub_url"].rstrip("/")
    branch = config["repository"].get("branch", "main")
    relative = (ROOT / docname).with_suffix(".ipynb").relative_to(NOTEBOOKS).as_posix()
    return (f"{hub}/v2/gh/{repository.owner}/{repository.repo}/{branch}"
            f"?urlpath=lab/tree/{LAB_DIR.name}/{relative}")


def _point_launch_buttons_at_reader_copies(app, pagename, templatename, context, doctree):
    if not (ROOT / pagename).with_suffix(".ipynb").is_relative_to(NOTEBOOKS):
        return
    for group in context.get("header_buttons", []):
        for button in group.get("buttons", []):
            if button.get("text") == "Colab":
                button["url"] = colab_url(pagename)
            elif button.get("text") == "Binder":
                button["url"] = binder_url(pagename)


def setup(app):
    _register_style()   # the book's reference lists: bibtex_default_style in _config.yml
    # After sphinx-book-theme has added its launch buttons (priority 501).
    app.connect("html-page-context", _point_launch_buttons_at_reader_copies, priority=900)
    app.connect("build-finished", _download_reader_copies)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
