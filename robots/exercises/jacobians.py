"""Exercise 5 of the lesson: which distance Jacobians are zero, and which
are equal (section 7)."""
import numpy as np
from dqrobotics import DQ, E_, Ad, cross, j_, k_, rotation, translation
from dqrobotics.robot_modeling import DQ_Kinematics

from robots.exercises.feedback import BadInput, answered, array, close, verdict
from robots.exercises.registry import LESSON, exercise
from robots.seven_dof_planar import SevenDofPlanarRobotDH

JACOBIAN_ITEMS = {
    "A": "point-to-plane: the tip and the plane z = 1",
    "B": "point-to-point: the tip and the origin",
    "C": "point-to-point: the tip and the point 3k",
    "D": "point-to-line: the tip and the world z axis",
    "E": "line-to-point: the robot line along k (end-effector frame) and the origin",
    "F": "plane-to-point: the robot plane with normal k (end-effector frame) and the point 2j",
    "G": "point-to-plane: the tip and the plane y = 0",
}
# The feedback names no letter: naming the first wrong one would let a learner
# find the answer by flipping letters one at a time. It says which kind of
# mistake there is, how many letters it concerns, and the geometric question
# to ask of each item (section 7's reasoning), never its answer.
ZERO_HINT = ("A distance Jacobian is zero when no joint velocity changes the distance: ask, "
             "for each item, whether this planar robot (every joint axis along z, the tip in "
             "the plane z = 0) can move the distance at all.")
EQUAL_HINT = ("Two Jacobians are equal when their distances differ by a constant at every "
              "configuration: write each squared distance in t_x, t_y (and the constants) "
              "and compare, as section 7 did for the line along k.")


def jacobian_items(q):
    """The seven 1 x n distance Jacobians of exercise 5 at q, by letter."""
    robot = SevenDofPlanarRobotDH.kinematics()
    x = robot.fkm(q)
    Jx = robot.pose_jacobian(q)
    t = translation(x)
    Jt = DQ_Kinematics.translation_jacobian(Jx, x)
    direction = DQ_Kinematics.line_jacobian(Jx, x, k_)
    l = Ad(rotation(x), k_)
    line = l + E_ * cross(t, l)
    origin = DQ([0])
    return {
        "A": DQ_Kinematics.point_to_plane_distance_jacobian(Jt, t, k_ + E_),
        "B": DQ_Kinematics.point_to_point_distance_jacobian(Jt, t, origin),
        "C": DQ_Kinematics.point_to_point_distance_jacobian(Jt, t, 3 * k_),
        "D": DQ_Kinematics.point_to_line_distance_jacobian(Jt, t, k_),
        "E": DQ_Kinematics.line_to_point_distance_jacobian(direction, line, origin),
        "F": DQ_Kinematics.plane_to_point_distance_jacobian(
            DQ_Kinematics.plane_jacobian(Jx, x, k_), 2 * j_),
        "G": DQ_Kinematics.point_to_plane_distance_jacobian(Jt, t, j_),
    }


def _letters(value, name):
    if isinstance(value, str):
        raise BadInput(f"{name} must be a set of letters such as {{'A', 'C'}}; yours is "
                       f"the string {value!r}.")
    try:
        letters = set(value)
    except Exception:               # not iterable, or holds unhashable items
        raise BadInput(f"{name} must be a set of letters such as {{'A', 'C'}}; yours is a "
                       f"{type(value).__name__}.") from None
    unknown = sorted(str(x) for x in letters if x not in JACOBIAN_ITEMS)
    if unknown:
        raise BadInput(f"{name} holds {', '.join(unknown)}: the items are the letters "
                       f"{', '.join(JACOBIAN_ITEMS)} (capitals, as strings).")
    return letters


@exercise(LESSON, 5)
def diagnose_jacobian_predictions(zero, equal, q):
    """zero: the letters whose Jacobian is zero at q. equal: a list of sets,
    each holding letters (of non-zero Jacobians) whose Jacobians are equal
    at q; a letter whose Jacobian equals no other one is left out."""
    answered(zero, equal)
    zero = _letters(zero, "zero")
    try:
        given = list(equal) if not isinstance(equal, str) else None
    except Exception:               # not iterable, or fails when iterated
        given = None
    if given is None or any(isinstance(group, str) for group in given):
        raise BadInput("equal must be a list of sets, such as [{'A', 'B'}, {'C', 'D'}] "
                       "(an empty list if no two are equal).")
    groups = [_letters(group, f"equal[{index}]") for index, group in enumerate(given)]
    seen = set()
    for index, group in enumerate(groups):
        if len(group) < 2:
            raise BadInput(f"equal[{index}] holds a single letter: a group lists at least "
                           "two letters whose Jacobians are equal.")
        if group & seen:
            raise BadInput(f"{sorted(group & seen)[0]} is in two groups of equal: merge "
                           "them, since equality carries over.")
        if group & zero:
            raise BadInput(f"{sorted(group & zero)[0]} is both in zero and in a group: "
                           "group only the non-zero Jacobians.")
        seen |= group
    q = array(q, "q", (7,))

    values = {letter: J.reshape(-1) for letter, J in jacobian_items(q).items()}
    zero_ref = {letter for letter, J in values.items() if np.abs(J).max() < 1e-9}
    problems = []
    wrongly_zero, missed_zero = len(zero - zero_ref), len(zero_ref - zero)
    if wrongly_zero or missed_zero:
        parts = []
        if wrongly_zero:
            parts.append(f"{_count(wrongly_zero)} of the letters in zero "
                         f"{'has' if wrongly_zero == 1 else 'have'} a Jacobian that is not zero")
        if missed_zero:
            parts.append(f"{_count(missed_zero)} zero Jacobian{'' if missed_zero == 1 else 's'} "
                         f"{'is' if missed_zero == 1 else 'are'} missing from zero")
        sentence = " and ".join(parts)
        problems.append(sentence[0].upper() + sentence[1:] + ". Hint: " + ZERO_HINT)
    else:
        # The right partition of the non-zero Jacobians into equal ones.
        nonzero = [letter for letter in JACOBIAN_ITEMS if letter not in zero_ref]
        classes = []
        for letter in nonzero:
            home = next((c for c in classes if close(values[c[0]], values[letter])), None)
            if home is None:
                classes.append([letter])
            else:
                home.append(letter)
        ref_groups = [set(c) for c in classes if len(c) > 1]
        mixed = [g for g in groups if not any(g <= r for r in ref_groups)]
        incomplete = [g for g in groups if g not in ref_groups and g not in mixed]
        ungrouped = [r for r in ref_groups if not any(g & r for g in groups)]
        if mixed:
            problems.append(f"{_count(len(mixed)).title()} of your groups "
                            f"hold{'s' if len(mixed) == 1 else ''} Jacobians that are not all "
                            "equal. Hint: " + EQUAL_HINT)
        elif incomplete:
            problems.append(f"{_count(len(incomplete)).title()} of your groups "
                            f"{'is' if len(incomplete) == 1 else 'are'} right as far as "
                            f"{'it goes' if len(incomplete) == 1 else 'they go'}, but a "
                            "Jacobian left out of it equals those in it (equality carries "
                            "over: merge what is equal). Hint: " + EQUAL_HINT)
        elif ungrouped:
            problems.append("Some Jacobians that you left out of every group are equal to each "
                            "other. Hint: " + EQUAL_HINT)
    return verdict(problems, "Compute the seven Jacobians with DQ_Kinematics to see it.")


def _count(k):
    """1 -> "one", 2 -> "two", ...: how many letters, in words."""
    return ("one", "two", "three", "four", "five", "six", "seven")[k - 1]


