"""The course's package builds quietly and whole: setuptools is told about
every folder of ``robots/`` that Python could import (robots/viewer holds
only the replay player's files), so it prints no "Package would be ignored"
warning, which `make setup` and `make book` used to show (issue 26), and
the wheel carries the player it serves."""
import subprocess
import sys
import zipfile

from conftest import ROOT

VIEWER_FILES = sorted(p.name for p in (ROOT / "robots" / "viewer").glob("*.js"))


def test_the_wheel_builds_without_setuptools_warnings_and_carries_the_player(tmp_path):
    # The same PEP 517 build that `pip install -e .` (make setup) runs, as a wheel.
    result = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--wheel-dir", str(tmp_path), str(ROOT)],
        capture_output=True, text=True, timeout=600)   # a guard against a hang, not a budget
    output = result.stdout + result.stderr
    assert result.returncode == 0, output
    for warning in ("would be ignored", "is absent from the `packages` configuration"):
        assert warning not in output, f"setuptools warns while building the package:\n{output}"
    [wheel] = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "replay.js" in VIEWER_FILES and "three-bundle.min.js" in VIEWER_FILES
    missing = [name for name in VIEWER_FILES if f"robots/viewer/{name}" not in names]
    assert not missing, f"the wheel lacks the player's files {missing}"
