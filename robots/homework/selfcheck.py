"""The students' self-check: the grader's judge, in the starter, without the
grader's own inputs: ``python check.py`` in the starter's folder.

The starter carries ``check.py`` and, in ``dq8_check/``, a copy of the
grader's modules and of ``homework_tolerances.py`` (laid out as in the
course, so that the copy finds its numbers where the grader does). The check
grades the folder it is in as the grader does, with the homework's own
targets, cube and sphere where the grader draws its own, and without the
sandbox: it runs the student's own files with the student's permissions.
"""
from pathlib import Path

from . import manifest

HERE = Path(__file__).resolve().parent
#: The folder of the judge's copy in the starter.
FOLDER = "dq8_check"
#: The grader's modules the judge needs.
JUDGE_FILES = manifest.GRADER_MODULES
#: What check.py says and does.
SCRIPT = f'''"""Check your homework as the grader does: python check.py

It prints what the grader would print for the homework's own targets,
cube and sphere (the grader also uses inputs of its own, drawn for each
grading, so your code must serve any of them). It runs your files as you
would, without the grader's sandbox. The judge is a copy of the grader's,
in {FOLDER}/ (you need not hand it in; the grader skips it).
"""
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "{FOLDER}"))    # the judge's robots, not yours

from robots.homework import grade  # noqa: E402

if __name__ == "__main__":
    sys.exit(grade.self_check(HERE))
'''
PACKAGE = '"""A copy of the DQ8 grader, for the self-check (check.py)."""\n'


def write(folder, tolerances_text):
    """Write check.py and the judge's copy into the starter ``folder``, with
    ``tolerances_text``, the numbers as the starter hands them out (without
    the reference-only regions)."""
    folder = Path(folder)
    (folder / "check.py").write_text(SCRIPT)
    judge = folder / FOLDER
    (judge / "robots" / "homework").mkdir(parents=True, exist_ok=True)
    (judge / "robots" / "__init__.py").write_text(PACKAGE)
    for name in JUDGE_FILES:
        (judge / "robots" / "homework" / name).write_bytes((HERE / name).read_bytes())
    tolerances = judge / manifest.TOLERANCES.relative_to(manifest.ROOT)
    tolerances.parent.mkdir(parents=True, exist_ok=True)
    tolerances.write_text(tolerances_text)
