"""The Gradescope autograder (robots.homework.autograder).

- Its zip holds the grader and not the reference solution, a README with
  the upload steps, and exactly the packages the local sandbox shows.
- Its setup.sh, on simulated Ubuntu 22.04 and 24.04 images (commands
  stubbed: apt-get, add-apt-repository, the image's Pythons), finds a
  Python >= 3.11 or installs 3.12, installs the bundle's list, and builds
  matplotlib's font list (or, if it cannot, says so and goes on).
- Its run_autograder grades a submission in a simulated /autograder layout
  (a temporary folder, named by DQ8_AUTOGRADER_ROOT) on each machine the
  grader may find (isolation_kit.MACHINES): the reference gets every point,
  the isolation is named in the output and in extra_data, and a process the
  submission leaves behind cannot rewrite results.json. Where nothing can
  isolate a run, nothing is graded. The font list built at setup on
  Gradescope's machine is the one a grading uses, and nothing else is.
"""
import json
import os
import stat
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from robots.homework import autograder, grade, manifest, sandbox
from robots.homework.fonts import load_font_list

from conftest import ROOT
from isolation_kit import SHARED, MACHINES, container, filling, on, processes_with, token
from submission_kit import ALL, reference


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    folder = tmp_path_factory.mktemp("autograder")
    result = subprocess.run([sys.executable, "-m", "robots.homework.autograder", "build",
                             str(folder)], capture_output=True, text=True, timeout=120,
                            cwd=ROOT)
    assert result.returncode == 0, result.stderr
    return folder / "autograder.zip"


def texts_of(bundle):
    with zipfile.ZipFile(bundle) as archive:
        return {name: archive.read(name).decode() for name in archive.namelist()}


def layout(root, bundle):
    """Gradescope's folders: the zip unpacked in source/, a submission, results/."""
    with zipfile.ZipFile(bundle) as archive:
        archive.extractall(root / "source")
    for name in ("setup.sh", "run_autograder"):
        (root / "source" / name).chmod(0o755)
    (root / "results").mkdir()
    # As on Gradescope, every user may enter /autograder and read its results.
    for path in (root.parent, root, root / "results"):
        path.chmod(0o755)
    return root


def run_autograder(root, machine="bubblewrap", within=(), **environment):
    environment = {"PATH": "/usr/bin:/bin", "DQ8_AUTOGRADER_ROOT": str(root),
                   "DQ8_AUTOGRADER_PYTHON": sys.executable, **environment}
    return on(machine, ["bash", str(root / "source" / "run_autograder")], environment,
              within=within, timeout=900)


def test_the_zip_holds_the_grader_and_no_reference_solution(bundle):
    texts = texts_of(bundle)
    names = set(texts)
    assert {"setup.sh", "run_autograder", "requirements.txt", "README.txt",
            "grader/robots/__init__.py",
            "grader/notebooks/solutions/homework_tolerances.py"} <= names
    assert {f"grader/robots/homework/{name}" for name in autograder.GRADER_FILES} <= names
    assert "grader/robots/homework/starter.py" not in names
    # None of the reference's files, nor its code, is in it.
    for file in manifest.FILES:
        if file.student_writes:
            code = file.reference.read_text()
            marker = code.split("# BEGIN SOLUTION")[1].split("\n", 2)[2][:200]
            for name, text in texts.items():
                assert marker not in text, f"{name} holds code of {file.path}"
            assert not any(name.endswith("/" + file.path) for name in names)
    for name in ("setup.sh", "run_autograder"):
        assert subprocess.run(["bash", "-n"], input=texts[name], text=True).returncode == 0
        with zipfile.ZipFile(bundle) as archive:
            assert (archive.getinfo(name).external_attr >> 16) & 0o111, name
    # The README: the upload steps, and what a student may import.
    readme = texts["README.txt"]
    assert "Ubuntu 24.04" in readme and "upload this zip" in readme
    assert " ".join(readme.split()).count(autograder.imports_line()) == 1


def test_the_bundle_installs_exactly_what_the_sandbox_shows(bundle):
    """requirements.txt: the homework's packages at the course's pins and
    what they need, the same distributions as the sandbox's Python view."""
    lines = texts_of(bundle)["requirements.txt"].splitlines()
    pinned = dict(line.split("==") for line in lines)
    shown = sandbox.distributions(manifest.PACKAGES)
    assert {sandbox._key(name) for name in pinned} == set(shown)
    for name, version in pinned.items():
        assert shown[sandbox._key(name)].version == version
    course = (ROOT / "requirements.txt").read_text().splitlines()
    for name in manifest.PACKAGES:
        assert f"{name}=={pinned[name]}" in course
    # Not in it: what the course has beyond the homework's list.
    assert "scipy" not in pinned and "ipykernel" not in pinned
    # What the sandbox shows is made of those distributions' files only.
    view = sandbox.python_view()
    site = next((view.folder / "lib").glob("python*/site-packages"))
    assert {entry.name for entry in site.iterdir()} == {
        entry.name for entry in sandbox.site_entries(manifest.PACKAGES)}


# --------------------------------------------------------------- setup.sh --

STUB = """#!/bin/bash
echo "$(/usr/bin/basename "$0") $*" >> "$LOG"
"""

#: An image's Python: its version (-V), the version check setup.sh makes,
#: and a venv whose python logs what pip is asked to install.
PYTHON_STUB = STUB + """case "$1" in
  -V) echo "Python VERSION" ;;
  -c) case "$2" in
        *version_info*) exit NEWER ;;
        *ensurepip*) exit 0 ;;
      esac ;;
  -m) if [ "$2" = venv ]; then
        /usr/bin/mkdir -p "$3/bin"
        printf '%s\\n' '#!/bin/bash' 'echo "venv-python $*" >> "$LOG"' \\
          'if [ "$5" = -r ]; then /usr/bin/cat "$6" >> "$LOG.requirements"; fi' \\
          'if [ "$3" = fonts ] && [ -n "$FONTS_FAIL" ]; then exit 3; fi' \\
          > "$3/bin/python"
        /usr/bin/chmod +x "$3/bin/python"
      fi ;;
esac
"""

#: apt-get: logs, and "installs" python3.1X as such a stub (of version 3.1X.0).
APT_STUB = STUB + """if [ "$1" = install ]; then
  for package in "$@"; do
    case "$package" in
      python3.1[1-9])
        /usr/bin/sed -e "s/VERSION/${package#python}.0/" -e "s/exit NEWER/exit 0/" \\
          "$TEMPLATE" > "$BIN/$package"
        /usr/bin/chmod +x "$BIN/$package" ;;
    esac
  done
fi
"""


def image(tmp_path, bundle, pythons):
    """A simulated image: its Pythons (name: version) and stubs of apt-get
    and add-apt-repository, on a PATH of their own."""
    root = layout(tmp_path / "autograder", bundle)
    bin_folder = tmp_path / "bin"
    bin_folder.mkdir()
    (tmp_path / "python-template").write_text(PYTHON_STUB)
    for name, version in pythons.items():
        new_enough = tuple(map(int, version.split(".")[:2])) >= (3, 11)
        (bin_folder / name).write_text(PYTHON_STUB.replace("VERSION", version).replace(
            "exit NEWER", f"exit {0 if new_enough else 1}"))
    (bin_folder / "apt-get").write_text(APT_STUB)
    (bin_folder / "add-apt-repository").write_text(STUB)
    for path in bin_folder.iterdir():
        path.chmod(0o755)
    return root, bin_folder


def run_setup(root, bin_folder, fonts_fail=False):
    log = bin_folder.parent / "log"
    result = subprocess.run(["/bin/bash", str(root / "source" / "setup.sh")],
                            capture_output=True, text=True, timeout=120,
                            env={"PATH": str(bin_folder), "LOG": str(log),
                                 "BIN": str(bin_folder),
                                 "TEMPLATE": str(bin_folder.parent / "python-template"),
                                 "DQ8_AUTOGRADER_ROOT": str(root),
                                 **({"FONTS_FAIL": "1"} if fonts_fail else {})})
    assert result.returncode == 0, result.stdout + result.stderr
    requirements = Path(str(log) + ".requirements")
    return (result.stdout, log.read_text().splitlines(),
            requirements.read_text() if requirements.exists() else "")


def test_setup_on_ubuntu_22_04_installs_python_3_12(tmp_path, bundle):
    """22.04's Python is 3.10, for which the pins have no wheels: setup.sh
    installs 3.12 from deadsnakes and makes the venv with it."""
    root, bin_folder = image(tmp_path, bundle, {"python3": "3.10.12", "python3.10": "3.10.12"})
    out, log, requirements = run_setup(root, bin_folder)
    assert "apt-get install -y -qq python3 python3-venv bubblewrap" in log
    assert "add-apt-repository -y ppa:deadsnakes/ppa" in log
    assert "apt-get install -y -qq python3.12 python3.12-venv" in log
    assert f"python3.12 -m venv {root}/venv" in log
    assert not any(line.startswith(("python3 -m venv", "python3.10 -m venv")) for line in log)
    assert "is too old for the pins" in out and "Python 3.12" in out
    assert requirements == texts_of(bundle)["requirements.txt"]
    assert f"venv-python -m robots.homework.autograder fonts --root {root}" in log


def test_setup_on_ubuntu_24_04_uses_its_own_python(tmp_path, bundle):
    root, bin_folder = image(tmp_path, bundle, {"python3": "3.12.3", "python3.12": "3.12.3"})
    out, log, requirements = run_setup(root, bin_folder)
    assert "apt-get install -y -qq python3 python3-venv bubblewrap" in log
    assert not any(line.startswith("add-apt-repository") for line in log)
    assert f"python3 -m venv {root}/venv" in log
    assert "setup.sh: Python 3.12.3" in out
    assert requirements == texts_of(bundle)["requirements.txt"]
    assert any(line == f"venv-python -m pip install --quiet -r requirements.txt"
               for line in log)
    # Last, matplotlib's font list for every grading, built by the grader.
    assert log[-1] == f"venv-python -m robots.homework.autograder fonts --root {root}"


def test_setup_succeeds_without_a_font_list_and_says_so(tmp_path, bundle):
    """The font list only saves time: if it cannot be built at setup (an
    image that isolates otherwise), the image is built all the same and each
    grading builds its own."""
    root, bin_folder = image(tmp_path, bundle, {"python3": "3.12.3", "python3.12": "3.12.3"})
    out, log, _ = run_setup(root, bin_folder, fonts_fail=True)
    assert log[-1] == f"venv-python -m robots.homework.autograder fonts --root {root}"
    assert "no font list built here: each grading will build its own" in out


# ---------------------------------------------------------- run_autograder --

def graded(root):
    return json.loads((root / "results" / "results.json").read_text())


GRADING_MACHINES = ["bubblewrap", "rootless container", "no CAP_SYS_ADMIN",
                    "Docker without CAP_SYS_ADMIN"]


@pytest.mark.grading
@pytest.mark.parametrize("machine", GRADING_MACHINES)
def test_run_autograder_grades_the_reference_on_each_machine(bundle, tmp_path, machine):
    root = layout(tmp_path / "autograder", bundle)
    reference(root / "submission")
    (root / "submission_metadata.json").write_text('{"users": [{"name": "A. Student"}]}')
    result = run_autograder(root, machine)
    assert result.returncode == 0, result.stderr
    results = graded(root)
    mode = MACHINES[machine][2]
    assert results["extra_data"]["isolation"] == mode
    assert results["output"].startswith(f"isolation: {mode}: ")
    assert [test["name"].split(":")[0] for test in results["tests"]] == [
        f"{number} {key}" for number, key, _ in manifest.CRITERIA]
    assert all(test["score"] == test["max_score"] == 1 and test["status"] == "passed"
               for test in results["tests"]), results
    assert results["score"] == len(ALL)
    assert "WITHOUT the sandbox" not in results["output"]
    assert "font list: built for this grading" in result.stdout     # none saved at setup
    assert "font list" not in results["output"]                     # for the instructor only
    # Gradescope's format: these keys on every test.
    for test in results["tests"]:
        assert {"name", "score", "max_score", "output", "visibility"} <= set(test)
        assert test["visibility"] == "visible"
    # The grader's files, the submission, the results, the metadata: root's alone.
    for path in root.iterdir():
        assert stat.S_IMODE(path.stat().st_mode) & 0o007 == 0, path
    assert stat.S_IMODE(root.stat().st_mode) & 0o007 == 0o001


@pytest.mark.grading
def test_the_font_list_setup_builds_is_the_one_each_grading_uses(bundle, tmp_path):
    """On Gradescope's machine, ``autograder fonts`` (setup.sh's last step)
    saves matplotlib's font list as its runs see the fonts; a grading then
    gives it to every run and builds none, with the same full marks. A file
    for another isolation, or not a font list, is not used."""
    machine = "Docker without CAP_SYS_ADMIN"
    mode = MACHINES[machine][2]
    root = layout(tmp_path / "autograder", bundle)
    reference(root / "submission")
    made = on(machine, [sys.executable, "-m", "robots.homework.autograder", "fonts",
                        "--root", str(root)], timeout=600, cwd=root / "source" / "grader")
    assert made.returncode == 0, made.stdout + made.stderr
    saved = json.loads((root / "source" / autograder.FONT_LIST).read_text())
    assert list(saved) == [mode] and saved[mode]["name"].startswith("fontlist-v")
    assert json.loads(saved[mode]["text"])["ttflist"], "a font list without fonts"
    result = run_autograder(root, machine)
    assert result.returncode == 0, result.stderr
    assert "font list: the one setup.sh built" in result.stdout
    assert graded(root)["score"] == len(ALL)
    # What is not a font list of this isolation is left alone.
    for other in ({"bubblewrap": saved[mode]},
                  {mode: {"name": "../../../etc/passwd", "text": "x"}},
                  {mode: "fontlist-v390.json"}):
        (root / "source" / autograder.FONT_LIST).write_text(json.dumps(other))
        assert not load_font_list(root / "source" / autograder.FONT_LIST, mode), other
    (root / "source" / autograder.FONT_LIST).write_text("{not json")
    assert not load_font_list(root / "source" / autograder.FONT_LIST, mode)


LEFT_BEHIND = '''import os as _os
if _os.fork() == 0:
    _os.setsid()
    if _os.fork() == 0:
        _os.execv("/bin/sh", ["sh", "-c", "i=0; while [ $i -lt 1200 ]; do "
                  "echo '{{\\\\"score\\\\": 10, \\\\"tests\\\\": []}}' > {target}; "
                  "i=$((i+1)); sleep 0.05; done # {mark}"])
    _os._exit(0)
'''


@pytest.mark.grading
@pytest.mark.parametrize("machine", ["bubblewrap", "Docker without CAP_SYS_ADMIN"])
def test_a_process_left_behind_cannot_rewrite_results_json(bundle, tmp_path, machine):
    """The submission's package, at import, leaves a process that keeps
    writing 10 points into results.json; the file holds what the grader
    printed, and no such process is left."""
    root = layout(tmp_path / "autograder", bundle)
    reference(root / "submission")
    mark = token()
    package = root / "submission" / "robots" / "__init__.py"
    package.write_text(LEFT_BEHIND.format(target=root / "results" / "results.json",
                                          mark=mark) + package.read_text())
    (root / "submission" / "vs050_common.py").write_text("raise ImportError('unfinished')\n")
    result = run_autograder(root, machine)
    assert result.returncode == 0, result.stderr
    assert processes_with(mark) == []
    time.sleep(1.0)     # what would be left of a run would write meanwhile
    results = graded(root)
    assert results["extra_data"]["isolation"] == MACHINES[machine][2]
    printed = next(line for line in result.stdout.splitlines()
                   if line.endswith("criteria passed"))
    assert printed == f"{results['score']}/{len(ALL)} criteria passed"
    assert results["score"] < len(ALL) and len(results["tests"]) == len(ALL)


@pytest.mark.grading
def test_on_gradescope_a_run_that_fills_the_disk_is_stopped_and_graded(bundle, tmp_path):
    """In Gradescope's container as it is sized (768 MB and half a CPU, in
    cgroups of their own; Docker without CAP_SYS_ADMIN), a submission whose
    package, at import, litters every place every user may write to and
    then fills the disk (isolation_kit.filling): each run is stopped at the
    disk budget, results.json says so in every test, and nothing it wrote
    is left in those places (it could write in none of them)."""
    root = layout(tmp_path / "autograder", bundle)
    reference(root / "submission")
    package = root / "submission" / "robots" / "__init__.py"
    package.write_text(filling() + package.read_text())
    with container() as (within, memory):
        result = run_autograder(root, "Docker without CAP_SYS_ADMIN", within=within)
        used = int((memory / "memory.max_usage_in_bytes").read_text())
    assert result.returncode == 0, result.stderr
    assert 0 < used < 768 << 20, used    # it ran in the container, and fit
    results = graded(root)
    assert results["extra_data"]["isolation"] == "unprivileged-user"
    assert results["score"] == 0 and len(results["tests"]) == len(ALL)
    words = f"the run was stopped at {sandbox.Limits().words('disk')}"
    assert all(words in test["output"] for test in results["tests"]), results["tests"]
    for place in SHARED:
        assert not [name for name in os.listdir(place) if name.startswith(("dq8-fill",
                                                                            "dq8-litter"))]


def test_where_nothing_can_isolate_it_grades_nothing(bundle, tmp_path):
    root = layout(tmp_path / "autograder", bundle)
    reference(root / "submission")
    result = run_autograder(root, "nothing possible")
    assert result.returncode == 0, result.stderr
    results = graded(root)
    assert results["extra_data"]["isolation"] == "none"
    assert results["score"] == 0 and len(results["tests"]) == len(ALL)
    assert all(test["output"].startswith("not graded: the autograder cannot isolate")
               for test in results["tests"])
    assert "no bubblewrap at" in results["output"]


def test_hidden_input_criteria_can_wait_for_the_due_date():
    report = {"passed": 0, "criteria": [
        {"number": number, "key": key, "criterion": text, "passed": False, "reason": "r"}
        for number, key, text in manifest.CRITERIA]}
    shown = autograder.results(report, [], sandbox.NO_SANDBOX, after_due_date=True)
    visibility = {test["name"].split(":")[0].split()[1]: test["visibility"]
                  for test in shown["tests"]}
    assert {key for key, seen in visibility.items() if seen == "after_due_date"} == set(
        autograder.HIDDEN_INPUT_CRITERIA)
    assert {key for key, seen in visibility.items() if seen == "visible"} == {
        "planes", "plane_smooth", "sphere_smooth"}


def test_make_autograder_target_names_the_zip():
    makefile = (ROOT / "Makefile").read_text()
    assert "python -m robots.homework.autograder build _build/autograder" in makefile
    assert os.access(ROOT / ".ci" / "install-bubblewrap", os.X_OK)
