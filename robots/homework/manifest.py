"""The homework in one place: its files, its two parts and their figures.

The starter generator writes these files, the grader checks that a
submission has them, and the runner (inside the sandbox, where it loads this
file by path) imports the parts' modules and runs their scripts by these
names. Plain data and the standard library only, for that reason.
"""
import importlib.util
from dataclasses import dataclass
from pathlib import Path

#: The course's checkout (the reference files live there; a Gradescope
#: bundle holds only this package and the tolerances). Inside the sandbox,
#: where this file is alone in /grader, nothing uses it.
ROOT = Path(__file__).resolve().parent.parent.parent
SOLUTIONS = ROOT / "notebooks" / "solutions"
#: The numbers the homework is graded with; the starter carries it unchanged.
TOLERANCES = SOLUTIONS / "homework_tolerances.py"


@dataclass(frozen=True)
class HomeworkFile:
    """One file of a submission."""

    path: str              #: where it is in the submission (POSIX, relative)
    reference: Path        #: the reference file it is generated from (None: written here)
    student_writes: bool   #: False: handed out unchanged, not the student's work
    what: str              #: what it holds, for the starter's README


@dataclass(frozen=True)
class Figure:
    """A figure a part's script writes with ``--figures DIR``."""

    name: str          #: the PNG file's name
    curves: int        #: how many axes must each show a curve of one point per sample
    what: str          #: what it shows
    shows: str = "task error"   #: which of the grader's signals its curves must show


@dataclass(frozen=True)
class Part:
    """One of the homework's two parts: a script and the figures it writes."""

    key: str           #: "plane" or "sphere"
    label: str         #: "part 1", "part 2"
    module: str        #: the module name the grader imports
    figures: tuple     #: its Figures

    @property
    def script(self):
        return f"{self.module}.py"


PARTS = {
    "plane": Part("plane", "part 1", "vs050_plane_constraints", (
        Figure("vs050_plane_task_error.png", 1, "the task error"),
        Figure("vs050_plane_distances.png", 6, "the tip's distance to each plane, "
               "one subplot per plane", "faces"))),
    "sphere": Part("sphere", "part 2", "vs050_entry_sphere_constraint", (
        Figure("vs050_sphere_task_error.png", 1, "the task error"),
        Figure("vs050_sphere_shaft_distance.png", 1, "the shaft's distance to the "
               "sphere's centre", "shaft distance"))),
}

#: Every file of a submission, in the starter's layout.
FILES = (
    HomeworkFile("robots/__init__.py", None, False,
                 "the package the scripts import the model from"),
    HomeworkFile("robots/vs050.py", ROOT / "robots" / "vs050.py", True,
                 "VS050RobotDH.kinematics(): the model"),
    HomeworkFile("vs050_common.py", SOLUTIONS / "vs050_common.py", True,
                 "the control loop and the parameters"),
    HomeworkFile(PARTS["plane"].script, SOLUTIONS / PARTS["plane"].script, True,
                 "part 1: the tip inside a cube"),
    HomeworkFile(PARTS["sphere"].script, SOLUTIONS / PARTS["sphere"].script, True,
                 "part 2: the shaft through an entry sphere"),
    HomeworkFile("homework_tolerances.py", TOLERANCES, False,
                 "the numbers you are graded with (do not edit)"),
)

#: What the grader judges, one criterion each, in the order of the report:
#: (number, key, what it checks). Each part's criteria are judged on that
#: part's runs alone, so that a mistake in one part costs nothing in the other.
CRITERIA = (
    (1, "model", "the VS050 model, with its 20 cm shaft: its pose and pose Jacobian "
                 "agree with an independent DH computation"),
    (2, "planes", "part 1: the six planes' normals point into the cube"),
    (3, "plane_rows", "part 1: plane_constraint gives the six point-to-plane VFI rows"),
    (4, "cube", "part 1: the tool tip never leaves the cube"),
    (5, "cube_ends", "part 1: each segment ends at the cube's point nearest its target"),
    (6, "plane_figures", "part 1: the script writes its two figures, of its own run"),
    (7, "plane_smooth", "part 1: the control is smooth"),
    (8, "sphere_row", "part 2: sphere_constraint gives the line-to-point VFI row"),
    (9, "sphere", "part 2: the shaft enters the sphere and, once in, stays within 5 mm "
                  "of p2, its nearest point to p2 on the physical shaft"),
    (10, "sphere_targets", "part 2: each target is reached"),
    (11, "sphere_figures", "part 2: the script writes its two figures, of its own run"),
    (12, "sphere_smooth", "part 2: the control is smooth"),
)
#: The part each criterion judges (None: the model, both parts use it).
PART_OF = {"model": None, **{key: "plane" for key in (
    "planes", "plane_rows", "cube", "cube_ends", "plane_figures", "plane_smooth")},
    **{key: "sphere" for key in ("sphere_row", "sphere", "sphere_targets",
                                 "sphere_figures", "sphere_smooth")}}

#: What a submission may import beyond the standard library (distribution,
#: import name): the packages the Gradescope bundle installs and the only
#: ones the local sandbox shows (with what they need).
PACKAGES = ("dqrobotics", "dqrobotics-pyplot", "quadprog", "numpy", "matplotlib", "pillow")
IMPORT_NAMES = {"dqrobotics": "dqrobotics", "dqrobotics-pyplot": "dqrobotics_extensions.pyplot",
                "quadprog": "quadprog", "numpy": "numpy", "matplotlib": "matplotlib",
                "pillow": "PIL"}

#: The file that marks the folder holding a submission.
MARKER = PARTS["plane"].script


def load_tolerances(path=TOLERANCES):
    """The module of the numbers the homework is graded with."""
    if not path.is_file():
        raise ImportError(f"the homework's numbers are in {path}, which is missing: "
                          f"run this from a clone of the course's repository")
    spec = importlib.util.spec_from_file_location("homework_tolerances", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


#: The modules of robots/homework that grade a submission: the Gradescope
#: bundle carries these (with autograder.py), and no other (the starter
#: generator is not one). The students' self-check carries far fewer
#: (selfcheck_build.JUDGE_MODULES), none that computes a pose, a VFI row or
#: a step of the loop, and the values of those at public inputs instead.
GRADER_MODULES = ("__init__.py", "manifest.py", "geometry.py", "dualquat.py", "rubric.py",
                  "rows.py", "figures.py", "report.py", "conversation.py", "inputs.py",
                  "loop.py", "fonts.py", "runs.py", "criteria.py", "sandbox.py", "runner.py",
                  "submissions.py", "grade.py")
