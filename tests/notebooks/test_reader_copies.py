"""The reader copies (book/_ext/reader_copies.py): each MyST construct the
course uses becomes what plain Jupyter renders, any other is refused with
the notebook and the cell named, the committed code and outputs pass through
unchanged, and writing a folder never overwrites a copy the student edited.
How the copies look in JupyterLab and Notebook 7:
tests/browser/test_jupyterlab_reading.py."""
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
import yaml
from conftest import NOTEBOOKS, ROOT

SPEC = importlib.util.spec_from_file_location("reader_copies", ROOT / "book" / "_ext" / "reader_copies.py")
rc = importlib.util.module_from_spec(SPEC)
SPEC.loader.exec_module(rc)

SITE = "https://book.example.org/"
RAW_MYST = re.compile(r":::|\{(cite|exercise|solution|admonition|doc|math|ref|numref)[}:]|:class:|:label:")


def convert(*sources, tmp_path):
    """The reader copy of a notebook made of these markdown cells (ids c0, c1, ...)."""
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(s, id=f"c{k}")
                                         for k, s in enumerate(sources)])
    path = tmp_path / "lesson.ipynb"
    nbformat.write(nb, path)
    return rc.reader_notebook(path, rc.load_bibliography(), SITE)


def markdown(*sources, tmp_path):
    return [c.source for c in convert(*sources, tmp_path=tmp_path).cells]


def test_admonition_with_a_title_and_a_class_is_a_titled_box(tmp_path):
    [out] = markdown(":::{admonition} Where it comes from\n:class: note\nSome *text* and $x^2$.\n:::",
                     tmp_path=tmp_path)
    assert out == "> **ℹ Note: Where it comes from**\n>\n> Some *text* and $x^2$."


@pytest.mark.parametrize("kind, title", [("note", "ℹ Note"), ("tip", "ℹ Tip"), ("warning", "⚠ Warning")])
def test_note_tip_warning_get_the_books_default_title_after_an_icon(kind, title, tmp_path):
    [out] = markdown(f"Before.\n\n:::{{{kind}}}\nKeep the solver.\n:::\n\nAfter.", tmp_path=tmp_path)
    assert out == f"Before.\n\n> **{title}**\n>\n> Keep the solver.\n\nAfter."


def test_a_warning_says_so_in_its_title_and_an_exercise_does_not_look_like_one(tmp_path):
    """Not colour alone: the icon and the word tell a warning from an exercise."""
    warning, exercise = markdown(":::{admonition} Keep the solver alive\n:class: warning\nText\n:::",
                                 ":::{exercise} First\n:label: e\nDo.\n:::", tmp_path=tmp_path)
    assert warning.startswith("> **⚠ Warning: Keep the solver alive**")
    assert exercise.startswith("> **Exercise 1 (First)**")


def test_exercises_are_numbered_and_their_solutions_fold(tmp_path):
    cells = markdown(
        ":::{exercise} First\n:label: ex-a\nDo $a$.\n:::",
        ":::{exercise} Second one\n:label: ex-b\n\nDo b.\n:::",
        "::::{solution} ex-b\n:class: dropdown\n\nThe answer:\n\n```python\nx = 1\n:::\n```\n::::",
        tmp_path=tmp_path)
    assert cells[0] == "> **Exercise 1 (First)**\n>\n> Do $a$."
    assert cells[1].startswith("> **Exercise 2 (Second one)**")
    assert cells[2] == ("<details>\n<summary><b>Solution to Exercise 2 (Second one)</b></summary>\n\n"
                        "The answer:\n\n```python\nx = 1\n:::\n```\n\n</details>")


def test_a_solution_cell_collapsed_in_the_source_is_folded_by_details_instead(tmp_path):
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell(":::{exercise} E\n:label: e\nQ\n:::", id="q"),
        nbformat.v4.new_markdown_cell("::::{solution} e\n:class: dropdown\nA\n::::", id="s",
                                      metadata={"jupyter": {"source_hidden": True}}),
        nbformat.v4.new_code_cell("plot()", id="fig", metadata={"tags": ["hide-input"]})])
    nbformat.write(nb, tmp_path / "n.ipynb")
    out = rc.reader_notebook(tmp_path / "n.ipynb", {}, SITE)
    assert "jupyter" not in out.cells[1].metadata and out.cells[1].source.startswith("<details>")
    assert out.cells[2].metadata["jupyter"] == {"source_hidden": True}, "hide-input: input collapsed"


def test_display_math_in_a_box_is_kept_on_one_quoted_line(tmp_path):
    [out] = markdown(":::{note}\nSo\n\n$$\na = b\n$$\n:::", tmp_path=tmp_path)
    assert "> $$ a = b $$" in out and "\n>\n> So" in out


REFERENCES = "## References\n\n```{bibliography}\n:filter: docname in docnames\n```"


def test_citations_are_author_year_and_the_references_cell_lists_them_as_the_book_does(tmp_path):
    nb = convert("With VFIs {cite:p}`marinho2019dynamic,marinho2018active`; "
                 "{cite:t}`adorno2021dqrobotics` wrote the library, and {cite}`marinho2019dynamic`.",
                 REFERENCES, tmp_path=tmp_path)
    # Several works in the book's order: by author, then year.
    assert nb.cells[0].source == (
        "With VFIs (Marinho et al., 2018; Marinho et al., 2019); Adorno and Marinho (2021) "
        "wrote the library, and (Marinho et al., 2019).")
    references = nb.cells[-1]
    assert references.id == "c1" and references.source.startswith("## References\n\n- ")
    items = references.source.split("\n- ")[1:]
    assert [item.split("]**")[0] for item in items] == [
        "**[Adorno and Marinho, 2021", "**[Marinho et al., 2018", "**[Marinho et al., 2019"]
    assert "Dynamic active constraints" in items[2] and "10.1109" in items[2]


def test_a_citation_keeps_its_pre_and_post_text(tmp_path):
    [text, _] = markdown("**Point-to-line** {cite:p}`{see}marinho2019dynamic{Eqs. 29, 32}`, as "
                         "{cite:t}`marinho2019dynamic{Eq. 3}` writes; {cite:p}`adorno2021dqrobotics`.",
                         REFERENCES, tmp_path=tmp_path)
    assert text == ("**Point-to-line** (see Marinho et al., 2019, Eqs. 29, 32), as "
                    "Marinho et al. (2019, Eq. 3) writes; (Adorno and Marinho, 2021).")


def test_a_notebook_that_cites_needs_its_references_cell(tmp_path):
    with pytest.raises(rc.ReaderCopyError, match="has no references cell"):
        convert("Cited {cite:p}`marinho2019dynamic`.", tmp_path=tmp_path)
    with pytest.raises(rc.ReaderCopyError, match="must hold exactly"):
        convert("Cited {cite:p}`marinho2019dynamic`.", "```{bibliography}\n:all:\n```", tmp_path=tmp_path)
    with pytest.raises(rc.ReaderCopyError, match="a second"):
        convert("Cited {cite:p}`marinho2019dynamic`.", REFERENCES, REFERENCES, tmp_path=tmp_path)


def test_a_target_label_is_dropped_and_a_download_points_at_the_published_file(tmp_path):
    [out] = markdown("(dq8-homework)=\n## 9. Homework\n\nGet {download}`the zip </_build/starter/s.zip>`.",
                     tmp_path=tmp_path)
    head, link = out.split("Get ")
    assert head == "## 9. Homework\n\n"
    # Sphinx's _downloads/<digest of the path>/<name>; the built page's own link
    # is compared with it in tests/browser/test_book_pages.py.
    assert re.fullmatch(rf"\[the zip\]\({re.escape(SITE)}_downloads/[0-9a-f]{{32}}/s\.zip\)\.", link), link


def test_doc_links_point_at_the_published_page_with_its_title(tmp_path):
    [out] = markdown("See {doc}`/book/solutions` and {doc}`the running page </book/running>`.",
                     tmp_path=tmp_path)
    assert out == (f"See [Homework solutions: read this first]({SITE}book/solutions.html) and "
                   f"[the running page]({SITE}book/running.html).")


def test_math_role_becomes_dollar_math_and_code_is_left_alone(tmp_path):
    [out] = markdown("A {math}`\\eta_d` and the text `{cite:p}` in code.\n\n```\n:::{note}\n```",
                     tmp_path=tmp_path)
    assert out == "A $\\eta_d$ and the text `{cite:p}` in code.\n\n```\n:::{note}\n```"


@pytest.mark.parametrize("source, what", [
    (":::{figure} a.png\n:::", "directive {figure} is not known"),
    ("See {ref}`here`.", "role {ref} is not known"),
    ("```{code-cell}\nx\n```", "backtick fence is not known"),
    (":::{note}\n:name: x\nText\n:::", "option :name: of {note}"),
    (":::{admonition} T\n:class: margin\nText\n:::", "class 'margin'"),
    (":::{admonition}\nText\n:::", "needs a title"),
    (":::{note}\nnever closed", "never closed"),
    ("Text {{ value }}.", "substitution"),
    ("A claim[^1].", "footnote"),
    ("$$\nx\n$$ (eq-x)", "equation label"),
    ("Cited {cite:p}`nobody2020`.", "'nobody2020', which is in no bibliography"),
    ("::::{solution} missing\n:class: dropdown\nA\n::::", "label of no exercise"),
    ("See {doc}`/book/nowhere`.", "names no page"),
    (":::note\nText\n:::", "not a directive"),
])
def test_an_unknown_construct_is_refused_naming_the_notebook_and_the_cell(source, what, tmp_path):
    with pytest.raises(rc.ReaderCopyError) as error:
        convert("Fine.", source, tmp_path=tmp_path)
    message = str(error.value)
    assert "lesson.ipynb, cell c1:" in message and what in message, message


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.name)
def test_every_notebook_converts_keeping_its_code_and_outputs(notebook):
    source = nbformat.read(notebook, as_version=4)
    copy = rc.reader_notebook(notebook)
    nbformat.validate(copy)
    copied = {c.id: c for c in copy.cells}
    for cell in source.cells:
        assert cell.id in copied, f"{notebook.name}: cell {cell.id} missing from the reader copy"
        if cell.cell_type == "code":
            assert copied[cell.id].source == cell.source
            assert copied[cell.id].outputs == cell.outputs
        else:
            left = RAW_MYST.search(copied[cell.id].source)
            assert not left, f"{notebook.name}, cell {cell.id}: {left[0]!r} left in the reader copy"


def test_the_published_site_and_colab_follow_the_repository_url():
    url = yaml.safe_load((ROOT / "_config.yml").read_text())["repository"]["url"]
    owner, repo = url.removeprefix("https://github.com/").split("/")
    assert rc.published_site() == f"https://{owner.lower()}.github.io/{repo}/"
    assert rc.colab_url("notebooks/solutions/dq8_homework_solutions") == (
        f"https://colab.research.google.com/github/{owner}/{repo}/blob/{rc.READER_BRANCH}"
        f"/solutions/dq8_homework_solutions.ipynb")


# ------------------------------------------------- the student's own work --

def _source_folder(tmp_path, text="First version."):
    notebooks = tmp_path / "notebooks"
    (notebooks / "solutions").mkdir(parents=True, exist_ok=True)
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_markdown_cell(text, id="m")])
    nbformat.write(nb, notebooks / "solutions" / "sol.ipynb")
    (notebooks / "solutions" / "helper.py").write_text("VALUE = 1\n")
    return notebooks


def test_a_copy_the_student_changed_is_kept_and_the_others_are_refreshed(tmp_path, monkeypatch):
    monkeypatch.setattr(rc, "ROOT", tmp_path)
    monkeypatch.setattr(rc, "published_site", lambda root=None: SITE)
    monkeypatch.setattr(rc, "load_bibliography", lambda root=None: {})
    notebooks, dest = _source_folder(tmp_path), tmp_path / "lab"
    written, kept = rc.write_reader_copies(dest, notebooks)
    assert sorted(written) == ["solutions/helper.py", "solutions/sol.ipynb"] and kept == []
    assert (dest / "solutions" / "helper.py").read_text() == "VALUE = 1\n", "the import beside it"

    student = dest / "solutions" / "sol.ipynb"
    edited = student.read_text().replace("First version.", "My answer.")
    student.write_text(edited)
    _source_folder(tmp_path, "Second version.")
    (notebooks / "solutions" / "helper.py").write_text("VALUE = 2\n")
    written, kept = rc.write_reader_copies(dest, notebooks)
    assert kept == [("solutions/sol.ipynb", True)] and written == ["solutions/helper.py"]
    assert student.read_text() == edited, "the student's work was overwritten"
    assert (dest / "solutions" / "helper.py").read_text() == "VALUE = 2\n"

    written, kept = rc.write_reader_copies(dest, notebooks)     # nothing new: nothing written
    assert written == [] and kept == [("solutions/sol.ipynb", True)]
    student.unlink()                                            # the way to a fresh copy
    written, kept = rc.write_reader_copies(dest, notebooks)
    assert written == ["solutions/sol.ipynb"] and kept == []
    assert "Second version." in student.read_text()


def test_a_copy_with_no_record_is_kept_unless_it_is_what_would_be_written(tmp_path, monkeypatch):
    monkeypatch.setattr(rc, "ROOT", tmp_path)
    monkeypatch.setattr(rc, "published_site", lambda root=None: SITE)
    monkeypatch.setattr(rc, "load_bibliography", lambda root=None: {})
    notebooks, dest = _source_folder(tmp_path), tmp_path / "lab"
    rc.write_reader_copies(dest, notebooks)
    (dest / rc.MANIFEST).unlink()
    (dest / "solutions" / "helper.py").write_text("# mine\n")
    written, kept = rc.write_reader_copies(dest, notebooks)
    assert kept == [("solutions/helper.py", True)] and written == []
    assert (dest / "solutions" / "helper.py").read_text() == "# mine\n"


def test_make_labs_command_says_what_it_kept_and_how_to_get_a_fresh_copy(tmp_path):
    dest = tmp_path / "lab"
    command = [sys.executable, ROOT / "book" / "_ext" / "reader_copies.py", dest]
    first = subprocess.run(command, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    lesson = dest / "dq8_optimization_based_robot_control.ipynb"
    assert f"reader copy written: {lesson}" in first.stdout
    lesson.write_text(lesson.read_text().replace("Notation", "Notation (my notes)"))
    second = subprocess.run(command, capture_output=True, text=True)
    assert second.returncode == 0 and "reader copy written" not in second.stdout
    assert f"kept {lesson}: you changed it since it was generated" in second.stdout
    assert "rename or delete it and run `make lab` again" in second.stdout


def test_ci_publishes_the_reader_copies_to_the_branch_the_colab_buttons_open():
    workflow = yaml.safe_load((ROOT / ".github" / "workflows" / "ci.yml").read_text())
    job = workflow["jobs"]["reader-copies"]
    script = "\n".join(step.get("run", "") for step in job["steps"])
    assert "book/_ext/reader_copies.py" in script
    assert f"HEAD:{rc.READER_BRANCH}" in script and job["permissions"] == {"contents": "write"}
    assert "refs/heads/main" in job["if"] and job["needs"] == "test"


def test_exercises_are_numbered_across_the_books_pages_as_the_book_numbers_them():
    pages = rc.toc_notebooks()
    assert len(pages) >= 2 and pages[0].name == "dq8_optimization_based_robot_control.ipynb"
    number = 1
    for page in pages:
        titles = [m for cell in rc.reader_notebook(page).cells
                  for m in re.findall(r"^> \*\*Exercise (\d+) ", cell.source, re.M)]
        assert [int(t) for t in titles] == list(range(number, number + len(titles))), page.name
        number += len(titles)


def test_binders_launch_url_opens_the_reader_copy_that_postbuild_writes(tmp_path):
    """Binder builds the repository, runs its postBuild (as a repo2docker build
    does, from the repository's root), then opens the URL's urlpath."""
    for name in ("book", "notebooks", ".ci", "_config.yml", "_toc.yml", ".binder"):
        (tmp_path / name).symlink_to(ROOT / name)
    result = subprocess.run(["bash", ".binder/postBuild"], cwd=tmp_path, capture_output=True,
                            text=True, env={"PATH": f"{Path(sys.executable).parent}:/usr/bin:/bin"})
    assert result.returncode == 0, result.stdout + result.stderr
    assert (ROOT / ".binder" / "postBuild").stat().st_mode & 0o111, \
        "postBuild is not executable (repo2docker runs it)"
    # repo2docker reads only .binder/ when it exists: the course's pins, on Python 3.11.
    assert (ROOT / ".binder" / "requirements.txt").read_text().splitlines()[-1] == \
        "-r ../requirements.txt"
    assert (ROOT / ".binder" / "runtime.txt").read_text().strip() == "python-3.11"
    url = yaml.safe_load((ROOT / "_config.yml").read_text())["repository"]["url"]
    owner, repo = url.removeprefix("https://github.com/").split("/")
    for page in rc.toc_notebooks():
        docname = page.relative_to(ROOT).with_suffix("").as_posix()
        launch = rc.binder_url(docname)
        prefix = f"https://mybinder.org/v2/gh/{owner}/{repo}/main?urlpath=lab/tree/"
        assert launch.startswith(prefix), launch
        opened = tmp_path / launch.removeprefix(prefix)
        assert opened.is_file(), f"Binder would open {opened.relative_to(tmp_path)}, which postBuild did not write"
        copy = nbformat.read(opened, as_version=4)
        assert copy.metadata["dq8_reader_copy"]["source"] == page.relative_to(ROOT).as_posix()
        assert not any(RAW_MYST.search(c.source) for c in copy.cells if c.cell_type == "markdown")
