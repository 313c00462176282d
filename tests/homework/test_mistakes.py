"""The natural mistakes of the rows, each graded whole: the report names the
mistake, the part's motion is not judged on rows that are not the VFI's,
and the other part is judged as if nothing were wrong.

Each mistake is the reference with one change, as a student makes it
(``submission_kit.seed``: it follows the reference when the reference
changes). MISTAKES maps each to the words its row criterion must contain;
the instructors' page lists the same table (a test below checks it).
"""
import re

import pytest

from robots.homework.manifest import PART_OF

from conftest import ROOT
from submission_kit import criteria, failed, graded, reasons, reference, seed

pytestmark = pytest.mark.grading

PLANE = "vs050_plane_constraints.py"
SPHERE = "vs050_entry_sphere_constraint.py"
PLANE_W = "            rows.append(-DQ_Kinematics.point_to_plane_distance_jacobian(Jt, t, plane))\n"
PLANE_W_WRONG = "            rows.append(DQ_Kinematics.point_to_plane_distance_jacobian(Jt, t, plane))\n"
PLANE_LOOP = "        for _, plane in planes:\n"
PLANE_BOUND = "        return np.vstack(rows), vfi_gain * distances, distances\n"
SPHERE_SAFE = "    squared_radius = radius ** 2\n"
SPHERE_RETURN = "        return J_D, w, np.array([np.sqrt(D)])\n"
SPHERE_BOUND = "        w = np.array([vfi_gain * (squared_radius - D)])\n"


def bound(expression):
    """Part 1's rows with the bound w written as ``expression``."""
    return PLANE, [(PLANE_BOUND, f"        return np.vstack(rows), {expression}, distances\n")]


#: mistake: (file, [(text in the reference, replacement)] or one pair,
#:           words its row criterion's reason must contain)
MISTAKES = {
    "W = +J_d (the sign of W flipped alone)": (
        PLANE, [(PLANE_W, PLANE_W_WRONG)], "W has its sign flipped (W = +J_d where the VFI has -J_d"),
    "w = -eta_d d (the sign of w flipped alone)": (
        *bound("-vfi_gain * distances"), "w has its sign flipped"),
    "the row of a face missing": (
        PLANE, [(PLANE_LOOP, "        for _, plane in planes[1:]:\n")],
        "the row of face x min is missing"),
    "the row of a face computed for another face": (
        PLANE, [(PLANE_LOOP, "        for _, plane in [planes[0]] + list(planes[:1]) + "
                             "list(planes[2:]):\n")],
        "the row of face x max is missing (your rows give face x min more than once)"),
    "the rows of the flange, not the tip": (
        PLANE, [("        x = robot.fkm(q)\n        t = translation(x)\n"
                 "        Jt = DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q), x)\n",
                 "        x = robot.raw_fkm(q)\n        t = translation(x)\n"
                 "        Jt = DQ_Kinematics.translation_jacobian(robot.raw_pose_jacobian(q), x)\n")],
        "it is for the flange (the last joint's frame), not the tool tip"),
    "eta_d missing": (*bound("distances"), "w misses the VFI gain"),
    "eta_d squared": (*bound("vfi_gain ** 2 * distances"), "w has the VFI gain squared"),
    "a margin of 0.5 mm on d_safe, part 1": (
        *bound("vfi_gain * (distances - 0.0005)"),
        "as if each face were 0.5 mm inside the cube: a margin on d_safe"),
    "the planes argument ignored": (
        PLANE, [(PLANE_LOOP, "        for _, plane in cube_planes():\n")],
        "it is for the homework's own cube, not the planes it was given"),
    "the vfi_gain argument ignored": (
        *bound("DEFAULTS.vfi_gain * distances"),
        "its VFI gain is 5 (your DEFAULTS), not the vfi_gain"),
    "W = -J_D (the sign of W flipped alone), part 2": (
        SPHERE, [(SPHERE_RETURN, "        return -J_D, w, np.array([np.sqrt(D)])\n")],
        "W has its sign flipped (W = -J_D where the VFI has +J_D"),
    "D_safe missing": (
        SPHERE, [(SPHERE_BOUND, "        w = np.array([vfi_gain * (0.0 - D)])\n")],
        "D_safe is missing"),
    "D_safe = the radius, not its square": (
        SPHERE, [(SPHERE_SAFE, "    squared_radius = radius\n")],
        "D_safe is the radius, not its square"),
    "the distance, not its square": (
        SPHERE, [(SPHERE_RETURN, "        d = np.sqrt(D)\n        return J_D / (2 * d), "
                                 "np.array([vfi_gain * (radius - d)]), np.array([d])\n")],
        "the VFI is on the distance d, not its square D"),
    "the homework's p2 and radius, not the centre and radius given": (
        SPHERE, [(SPHERE_SAFE, "    squared_radius = SPHERE_RADIUS ** 2\n"),
                 ("line_to_point_distance_jacobian(J_line, line, centre)",
                  "line_to_point_distance_jacobian(J_line, line, SPHERE_CENTRE)"),
                 ("point_to_line_squared_distance(centre, line)",
                  "point_to_line_squared_distance(SPHERE_CENTRE, line)")],
        "it is for the homework's own sphere (p2, 5 mm), not the centre and radius"),
    "the lesson's shaft, along the x axis": (
        SPHERE, [("    direction = Ad(rotation(x), k_)\n", "    direction = Ad(rotation(x), i_)\n"),
                 ("robot.pose_jacobian(q), x, k_)", "robot.pose_jacobian(q), x, i_)")],
        "its line runs along the tip frame's x axis"),
    "a margin of 0.5 mm on d_safe, part 2": (
        SPHERE, [(SPHERE_SAFE, "    squared_radius = (radius - 0.0005) ** 2\n")],
        "a margin on d_safe"),
}


#: Mistakes that show only when the rows are asked for another cube, sphere
#: or gain than the homework's: the grader's loop asks for the homework's own,
#: with the submission's own gain, so they cost the row criterion alone.
ARGUMENTS_ONLY = {"the planes argument ignored", "the vfi_gain argument ignored",
                  "the homework's p2 and radius, not the centre and radius given"}


def row_criterion(file):
    return "plane_rows" if file == PLANE else "sphere_row"


@pytest.fixture(scope="module", params=list(MISTAKES))
def mistake(request, tmp_path_factory):
    file, changes, words = MISTAKES[request.param]
    folder = seed(reference(tmp_path_factory.mktemp("mistake") / "sub"), file, changes)
    return request.param, file, words, graded(folder)


def test_the_report_names_the_mistake(mistake):
    name, file, words, report = mistake
    reason = reasons(report)[criteria(row_criterion(file)).pop()]
    assert words in reason, f"{name}: {reason}"


def test_the_part_is_not_judged_on_rows_that_are_not_the_vfis(mistake):
    """Its motion criteria fail, saying that the grader's own run stopped
    at its first step, in the constraint, with the same words; but for a
    mistake that only another cube, sphere or gain shows, which the loop
    (on the homework's own) does not see: there they pass."""
    name, file, words, report = mistake
    part = "plane" if file == PLANE else "sphere"
    for key in (("cube", "cube_ends", "plane_smooth") if part == "plane"
                else ("sphere", "sphere_targets", "sphere_smooth")):
        reason = reasons(report)[criteria(key).pop()]
        if name in ARGUMENTS_ONLY:
            assert criteria(key).isdisjoint(failed(report)), (name, key, reason)
        else:
            assert "at t = 0.00 s (step 1)" in reason and words in reason, (name, key, reason)


def test_the_other_part_is_judged_as_if_nothing_were_wrong(mistake):
    """A mistake in one part costs nothing in the other (nor the model)."""
    name, file, _, report = mistake
    part = "plane" if file == PLANE else "sphere"
    mine = criteria(*(key for key, owner in PART_OF.items() if owner == part))
    assert failed(report) <= mine, (name, failed(report))
    assert criteria(row_criterion(file)) <= failed(report)


def test_the_instructors_page_lists_the_table():
    page = (ROOT / "book" / "instructors.md").read_text()
    rows = dict(re.findall(r"^\| (.+?) \| `(.+?)` \|$", page, re.M))
    assert {name: words for name, (_, _, words) in MISTAKES.items()} == {
        name: words for name, words in rows.items() if name in MISTAKES}, rows
    assert set(MISTAKES) <= set(rows)
