"""The runs' Python wherever the grader's checkout is.

It must work for a fresh uid in a home closed to other users (root's is
0700 here, and so are new homes on current Debian and Ubuntu), and after
the hardening advice (chmod -R o= on the checkout): a copy of the
checkout's grader in such a place, with a .venv of the grader's interpreter
holding the homework's packages, runs on each machine
(isolation_kit.MACHINES): the mode is the machine's (no fall-back), every
package imports from its files, and the checkout stays out of the run's
reach. From the 0700 home, the test of a process left behind (which failed
from a clone in a 0700 folder) passes too.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from robots.homework import manifest, sandbox

from conftest import ROOT
from isolation_kit import MACHINES, WRITING_MACHINES, run_one

#: What a submission may import (the homework's list), by import name.
IMPORTS = list(manifest.IMPORT_NAMES.values())

PRIVATE_LAYOUTS = ["a 0700 home", "chmod -R o="]


def copy_tree(source, destination, link):
    """``source`` copied to ``destination`` (``link``: hard links, no data)."""
    shutil.copytree(source, destination, symlinks=True,
                    ignore=shutil.ignore_patterns("__pycache__"),
                    copy_function=os.link if link else shutil.copy2)


@pytest.fixture(scope="module", params=PRIVATE_LAYOUTS)
def private_checkout(request):
    """(python, checkout): the grader's files and a .venv in a private place.
    For the chmod the packages are real copies (it would change the
    originals' modes through hard links)."""
    layout = request.param
    top = Path(tempfile.mkdtemp(prefix="dq8-test-private-"))
    top.chmod(0o755)
    home = top / "home"
    home.mkdir(mode=0o700 if layout == "a 0700 home" else 0o755)
    checkout = home / "dq8"
    try:
        for part in ("robots", "tests/homework", "notebooks/solutions"):
            copy_tree(ROOT / part, checkout / part, link=False)
        base = Path(getattr(sys, "_base_executable", sys.executable))
        subprocess.run([str(base), "-m", "venv", "--without-pip", str(checkout / ".venv")],
                       check=True, timeout=120)
        site = next((checkout / ".venv" / "lib").glob("python*/site-packages"))
        for entry in sandbox.site_entries(manifest.PACKAGES):
            if entry.is_dir():
                copy_tree(entry, site / entry.name, link=layout == "a 0700 home")
            else:
                shutil.copy2(entry, site / entry.name)
        (site / "dq8-course.pth").write_text(f"{checkout}\n")   # as the editable install
        if layout == "chmod -R o=":
            subprocess.run(["chmod", "-R", "o=", str(checkout)], check=True)
        yield checkout / ".venv" / "bin" / "python", checkout
    finally:
        shutil.rmtree(top, ignore_errors=True)


@pytest.mark.parametrize("machine", WRITING_MACHINES)
def test_the_runs_python_works_from_a_private_checkout(private_checkout, machine):
    python, checkout = private_checkout
    reference = checkout / "notebooks" / "solutions" / "vs050_common.py"
    report = run_one(machine, kind="importing", python=python, cwd=checkout,
                     forbidden=reference)
    assert report["mode"] == MACHINES[machine][2], report["description"]
    found = json.loads(report["heard"][0])
    for name in IMPORTS:
        assert str(found[name]).endswith((".py", ".so")), (name, found[name])   # not a namespace
    assert found["forbidden"] in ("Permission denied", "No such file or directory")
    # The test of a process left behind, which failed from a clone in a 0700
    # folder (its Python unreachable, the grader fell back to no isolation).
    if checkout.parent.stat().st_mode & 0o077:
        return       # the chmod: the imports above are its test
    report = run_one(machine, python=python, cwd=checkout)
    assert report["mode"] == MACHINES[machine][2], report["description"]
    assert report["heard"] == [f"left behind as uid {report['uid']}\nthe runner goes on\n"]
    assert report["alive_later"] == [] and report["target"] == "graded\n"
