"""The commands the README and the *Running the course* page name work:
every `make TARGET` they write is a target of the Makefile, none writes the
`jupyter notebook lab` of old (no such command in a plain shell), and
`make notebook` opens the reader copies in Jupyter Notebook 7 as `make lab`
opens them in JupyterLab (that Notebook 7 renders them:
tests/browser/test_jupyterlab_reading.py)."""
import re
import subprocess

import pytest
from conftest import ROOT

DOCUMENTS = [ROOT / "README.md", ROOT / "book" / "running.md"]
MAKE_COMMAND = re.compile(r"`make ([a-z][\w-]*)")


def _dry_run(*arguments):
    """What make would run, without running it (make -n)."""
    result = subprocess.run(["make", "-n", "--no-print-directory", *arguments], cwd=ROOT,
                            capture_output=True, text=True)
    assert result.returncode == 0, f"make -n {' '.join(arguments)} fails: {result.stderr}"
    return result.stdout.splitlines()


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: p.name)
def test_every_make_command_named_is_a_target(document):
    text = document.read_text()
    named = sorted(set(MAKE_COMMAND.findall(text)))
    assert "lab" in named and "notebook" in named, f"{document.name} does not name make lab and make notebook"
    targets = set(re.findall(r"^([a-z][\w-]*):", (ROOT / "Makefile").read_text(), re.M))
    unknown = [name for name in named if name not in targets]
    assert not unknown, f"{document.name} names make targets that do not exist: {unknown}"
    assert "jupyter notebook lab" not in text, \
        f"{document.name} still writes `jupyter notebook lab`, which a plain shell does not know"


def test_make_notebook_writes_the_reader_copies_and_opens_them_in_notebook_7(tmp_path):
    folder = tmp_path / "copies"
    commands = {app: [line for line in _dry_run(app, f"LAB_DIR={folder}")
                      if "reader_copies.py" in line or "/jupyter " in line]
                for app in ("lab", "notebook")}
    assert commands["notebook"] == [
        f".venv/bin/python book/_ext/reader_copies.py {folder}",
        f".venv/bin/jupyter notebook {folder}"], commands["notebook"]
    assert commands["lab"][0] == commands["notebook"][0], "make lab and make notebook write different copies"
    assert (ROOT / ".venv" / "bin" / "jupyter-notebook").is_file(), "Notebook 7 is not installed by make setup"
