"""Only stated thresholds, and a rubric that separates right from wrong.

Every number the grader judges with comes from homework_tolerances.py and is
stated where students read the homework (the lesson's s9-01, the starter's
README) and where instructors read about the grader (book/instructors.md).
The reference's parameter ranges are not stated to students, and the
starter holds none of the reference's parameter values. The reference
meets every threshold with a margin at the corners of its ranges, on the
homework's targets and on targets drawn as the grader draws them; and the
runs the solutions page calls wrong fail their criterion with a margin
too, so that no reason sits on a threshold's edge.
"""
import re
import sys
from itertools import product
from math import log10

import nbformat
import numpy as np
import pytest

from robots.homework import criteria as checks, manifest, rubric, starter
from robots.homework.inputs import draw_inputs
from robots.homework import geometry as hw

t = manifest.load_tolerances()

from conftest import LESSON, ROOT, SOLUTIONS


def power(value):
    return f"$10^{{{round(log10(value))}}}$"


#: How the homework's statement (s9-01) writes each number the grader uses.
STATED = {
    "GEOMETRY_TOLERANCE": [f"within {power(t.GEOMETRY_TOLERANCE)} m of the DH table"],
    "ROW_TOLERANCE": [f"compared to {power(t.ROW_TOLERANCE)} per entry"],
    "CONSTRAINT_TOLERANCE": [f"never\n  below $-{1e3 * t.CONSTRAINT_TOLERANCE:g}$ mm",
                             f"never pass more than {1e3 * t.CONSTRAINT_TOLERANCE:g} mm beyond"],
    "END_POINT_TOLERANCE": [f"within {1e3 * t.END_POINT_TOLERANCE:g} mm of its target"],
    "MAX_VELOCITY_CHANGE": [f"by more than {t.MAX_VELOCITY_CHANGE:g} rad/s within"],
    "SMOOTHNESS_WINDOW": [f"within any {t.SMOOTHNESS_WINDOW} steps "
                          f"({1e3 * t.SMOOTHNESS_WINDOW * t.TAU:.0f} ms)"],
    "FIGURE_POINTS": [f"at least {t.FIGURE_POINTS}"],
    "FIGURE_TOLERANCE": [f"within {t.FIGURE_TOLERANCE:.0%} of its largest value"],
    "APPROACH_FRACTION": [f"at most {t.APPROACH_FRACTION:g} times as far"],
    "PLANE_TARGET_HALF_SIDE": [f"within {t.PLANE_TARGET_HALF_SIDE:g} m of"],
    "SPHERE_TARGET_X": [f"$x$ from {t.SPHERE_TARGET_X[0]:g} to {t.SPHERE_TARGET_X[1]:g} m"],
    "SPHERE_TARGET_Z": [f"$z$ from {t.SPHERE_TARGET_Z[0]:g} to {t.SPHERE_TARGET_Z[1]:g} m"],
}


#: The reference's parameter ranges: for instructors and tests, never stated
#: to students (the choice is theirs).
REFERENCE_ONLY = {"GAIN_RANGE", "DAMPING_RANGE", "VFI_GAIN_RANGE"}
#: Read by the grader but not a threshold: the sampling time, stated as tau.
NOT_A_THRESHOLD = {"TAU"}


def used_by_the_grader():
    """The numbers of homework_tolerances that the grader's code reads."""
    code = "\n".join((ROOT / "robots" / "homework" / name).read_text()
                     for name in manifest.GRADER_MODULES)
    return set(re.findall(r"tolerances\.([A-Z][A-Z0-9_]+)", code)) - NOT_A_THRESHOLD


def statement():
    cells = nbformat.read(LESSON, as_version=4).cells
    return next(cell.source for cell in cells if cell.get("id") == "s9-01")


def unwrapped(text):
    return re.sub(r"\s+", " ", text)


def test_every_number_the_grader_judges_with_is_stated_in_the_lesson():
    assert used_by_the_grader() - REFERENCE_ONLY == set(STATED), (
        "a number the grader uses is not listed in STATED (state it in s9-01 and here)")
    text = unwrapped(statement())
    for name, phrases in STATED.items():
        for phrase in phrases:
            assert unwrapped(phrase) in text, f"s9-01 does not state {name}: {phrase!r}"


def test_the_statement_leaves_the_design_to_the_student():
    """No passing ranges, no reasons for them, and one wording for targets
    outside the cube (the nearest point), not a "decide" hint beside it."""
    text = unwrapped(statement())
    for name in REFERENCE_ONLY:
        low, high = getattr(t, name)
        assert f"from {low:g} to {high:g}" not in text, name
    for giveaway in ("every correct solution passes", "$\\lambda^2 = 1$", "decide what",
                     "millimetres short"):
        assert giveaway not in text, giveaway
    assert "justify the choice from your own measurements" in text
    assert "the cube's point nearest to it" in text


def test_the_starters_readme_and_docstrings_state_them_too(tmp_path):
    folder = starter.write_submission(tmp_path / "starter")
    readme = unwrapped((folder / "README.txt").read_text())
    for phrase in (f"within {t.GEOMETRY_TOLERANCE:g} m",
                   f"within {t.FIGURE_TOLERANCE:.0%} of its largest value",
                   f"at most {t.APPROACH_FRACTION:g} times as far",
                   f"to {t.ROW_TOLERANCE:g} per entry",
                   f"below -{1e3 * t.CONSTRAINT_TOLERANCE:g} mm",
                   f"more than {1e3 * t.CONSTRAINT_TOLERANCE:g} mm beyond",
                   f"within {1e3 * t.END_POINT_TOLERANCE:g} mm",
                   f"more than {t.MAX_VELOCITY_CHANGE:g} rad/s within any "
                   f"{t.SMOOTHNESS_WINDOW} steps",
                   f"at least {t.FIGURE_POINTS} points",
                   f"within {t.PLANE_TARGET_HALF_SIDE:g} m",
                   f"x from {t.SPHERE_TARGET_X[0]:g} to {t.SPHERE_TARGET_X[1]:g} m",
                   f"z from {t.SPHERE_TARGET_Z[0]:g} to {t.SPHERE_TARGET_Z[1]:g} m",
                   "pip install --pre dqrobotics==", "dqrobotics-pyplot==",
                   "Python 3.11 or newer",
                   f"ending within {1e3 * t.END_POINT_TOLERANCE:g} mm of where it should",
                   "A margin on d_safe (a smaller safe zone) is not part of the answer"):
        assert phrase in readme, phrase
    # As many criteria as the grader judges, each listed once.
    bullets = re.findall(r"^- ", (folder / "README.txt").read_text(), flags=re.M)
    assert len(bullets) == len(manifest.CRITERIA)
    assert f"judges {len(manifest.CRITERIA)} criteria" in readme
    for part in manifest.PARTS.values():
        docstring = (folder / part.script).read_text().split('"""')[1]
        assert "runs the motion itself" in docstring and "homework_tolerances.py" in docstring
    # The 0.2 m of an older box is gone: the grader's box is stated once.
    plane = (folder / "vs050_plane_constraints.py").read_text()
    assert "0.2 m of the" not in unwrapped(plane) and "PLANE_TARGET_HALF_SIDE" in plane


def test_the_starter_names_its_stubs_by_their_code(tmp_path):
    """A module-level stub is listed by the name it assigns (DEFAULTS), not
    by the first comment line of its STARTER text."""
    folder = starter.write_submission(tmp_path / "starter")
    docstring = (folder / "vs050_common.py").read_text().split('"""')[1]
    assert "\n- DEFAULTS: choose the three parameters" in docstring
    assert "- #:" not in docstring
    text, stubs = starter.strip_solution(
        "# BEGIN SOLUTION: pick it\n# STARTER: #: a comment = not a name\n"
        "# STARTER: VALUE = 1\nVALUE = 2\n# END SOLUTION\n")
    assert stubs == [("VALUE", "pick it")] and text == "#: a comment = not a name\nVALUE = 1\n"


def reference_parameters():
    """The reference's DEFAULTS, and the numbers that follow from them and
    would give them away: tau eta_d, the time constants 1/eta and 1/eta_d,
    lambda."""
    sys.path.insert(0, str(SOLUTIONS))
    try:
        import vs050_common as common
    finally:
        sys.path.pop(0)
    p = common.DEFAULTS
    values = {p.gain, p.damping, p.vfi_gain, t.TAU * p.vfi_gain, 1 / p.gain,
              1 / p.vfi_gain, float(np.sqrt(p.damping))}
    for name in REFERENCE_ONLY:
        values |= set(getattr(t, name))
    return values


#: A parameter named in prose or code, then a number: "eta_d = 5", "gain=4.0",
#: "lambda^2 0.01", "tau eta_d = 0.05", "1/eta_d = 0.2 s", "damping of 0.01".
PARAMETER_NUMBER = re.compile(
    r"(?:\b(?:eta(?:_d)?|gains?|damping|vfi_gain|lambda(?:\^2|2)?|tau\s*eta_d|1\s*/\s*eta(?:_d)?)"
    r"|η_d|η|λ²|λ)\s*(?:=|:|is|of|to|from|\()?\s*(?P<number>[0-9]*\.?[0-9]+(?:e-?[0-9]+)?)",
    re.IGNORECASE)


def test_the_shipped_starter_holds_none_of_the_references_parameter_values(tmp_path):
    """Every file of the starter, README included: no number written next to
    a parameter's name is one of the reference's (or follows from them), the
    tolerances carry no range, and DEFAULTS is the placeholder."""
    folder = starter.write_submission(tmp_path / "starter")
    secret = reference_parameters()
    found = {}
    for path in sorted(folder.rglob("*")):
        if path.is_file():
            text = path.read_text()
            for match in PARAMETER_NUMBER.finditer(text):
                value = float(match["number"])
                if any(np.isclose(value, s, rtol=1e-9, atol=0) for s in secret):
                    found.setdefault(path.name, []).append(match[0])
    assert not found, f"the starter gives the reference's parameters away: {found}"
    handed_out = manifest.load_tolerances(folder / "homework_tolerances.py")
    assert not [name for name in dir(handed_out) if name.endswith("_RANGE")]
    assert "REFERENCE ONLY" not in (folder / "homework_tolerances.py").read_text()
    assert "DEFAULTS = ControlParameters(gain=1.0, damping=1.0, vfi_gain=1.0)" in (
        folder / "vs050_common.py").read_text()


def test_the_parameter_pattern_catches_what_it_guards():
    """The scan above is real: it finds the reference's values written in
    each of the ways the solution's files write them."""
    secret = reference_parameters()
    for text in ("eta_d = 5 /s", "DEFAULTS = ControlParameters(gain=4.0, damping=0.01,"
                 " vfi_gain=5.0)", "tau eta_d = 0.05", "1/eta_d = 0.2 s",
                 "a damping of 0.01", "lambda^2 = 0.01", "the gain eta from 3 to 4 /s"):
        values = [float(m["number"]) for m in PARAMETER_NUMBER.finditer(text)]
        assert any(np.isclose(v, s) for v in values for s in secret), text


def test_the_instructors_page_quotes_the_modules_numbers():
    page = unwrapped((ROOT / "book" / "instructors.md").read_text())
    quoted = {name: float(value) for name, value in
              re.findall(r"`([A-Z][A-Z0-9_]+)` = ([0-9.e-]+)", page)}
    assert quoted == {name: float(getattr(t, name)) for name in
                      used_by_the_grader() - {"GAIN_RANGE", "DAMPING_RANGE", "VFI_GAIN_RANGE",
                                              "SPHERE_TARGET_X", "SPHERE_TARGET_Z"}}
    for name in ("GAIN_RANGE", "DAMPING_RANGE", "VFI_GAIN_RANGE", "SPHERE_TARGET_X",
                 "SPHERE_TARGET_Z"):
        low, high = getattr(t, name)
        assert f"`{name}` = ({low:g}, {high:g})" in page, name


# --------------------------------------------- the reference at the corners --

@pytest.fixture(scope="module")
def parts():
    sys.path.insert(0, str(SOLUTIONS))
    try:
        import vs050_common as common
        import vs050_entry_sphere_constraint as sphere
        import vs050_plane_constraints as planes
    finally:
        sys.path.pop(0)
    return common, planes, sphere


def dq(points):
    from dqrobotics import i_, j_, k_

    return [x * i_ + y * j_ + z * k_ for x, y, z in points]


def measure(q, targets, kind):
    """What the grader measures on one run: the worst crossing, the worst
    end-point error and the largest change of a joint velocity within the
    smoothness window."""
    flange, tip, direction = hw.shaft(q)
    if kind == "plane":
        crossing = -rubric.cube_distances(tip, hw.CUBE_CENTRE, hw.CUBE_HALF_SIDE).min()
        low, high = hw.CUBE_CENTRE - hw.CUBE_HALF_SIDE, hw.CUBE_CENTRE + hw.CUBE_HALF_SIDE
        ends = np.clip(targets, low, high)
    else:
        distance = np.linalg.norm(np.cross(hw.SPHERE_CENTRE - tip, direction), axis=1)
        entry = np.flatnonzero(distance <= hw.SPHERE_RADIUS)[0]
        crossing = distance[entry:].max() - hw.SPHERE_RADIUS
        ends = targets
    short = np.linalg.norm(tip[hw.SEGMENT_ENDS] - ends, axis=1).max()
    step = rubric.velocity_changes(rubric.joint_velocities(q, hw.TAU), hw.SEGMENT_ENDS,
                                   t.SMOOTHNESS_WINDOW).max()
    return crossing, short, step


def test_the_reference_keeps_a_margin_at_the_corners_of_the_ranges(parts):
    """At each of the eight corners of the stated ranges, on the homework's
    targets and on two draws of the grader's, the reference stays within half
    of the constraint and end-point tolerances and within 80 % of the
    smoothness limit (test_grader.py grades five such choices whole)."""
    common, planes, sphere = parts
    worst = {}
    for corner in product(t.GAIN_RANGE, t.DAMPING_RANGE, t.VFI_GAIN_RANGE):
        parameters = common.ControlParameters(*corner)
        for draw in (None, 1, 2):
            inputs = draw_inputs(draw) if draw else None
            for kind, module, homework in (("plane", planes, hw.PLANE_TARGETS),
                                           ("sphere", sphere, hw.SPHERE_TARGETS)):
                targets = homework if inputs is None else getattr(inputs, f"{kind}_targets")
                q = module.simulate(parameters, dq(targets)).q
                for name, value in zip(("crossing", "short", "step"),
                                       measure(np.asarray(q), targets, kind)):
                    if name == "step" and draw:
                        continue      # smoothness is judged on the homework's targets
                    key = (kind, name)
                    if value > worst.get(key, (-np.inf,))[0]:
                        worst[key] = (value, corner, draw)
    limits = {"crossing": 0.5 * t.CONSTRAINT_TOLERANCE, "short": 0.5 * t.END_POINT_TOLERANCE}
    over = {key: value for key, value in worst.items()
            if value[0] > (0.8 * t.MAX_VELOCITY_CHANGE if key[1] == "step" else limits[key[1]])}
    assert not over, f"worst (value, corner, draw) over the margin: {over}; all: {worst}"
    # The instructors' page quotes the worst smoothness of each part.
    page = (ROOT / "book" / "instructors.md").read_text()
    for kind in ("plane", "sphere"):
        assert f"{worst[(kind, 'step')][0]:.3f} rad/s" in page, worst[(kind, "step")]


class Recorded:
    """A part's run as the grader reads it, from a trajectory simulated here."""

    def __init__(self, kind, q):
        self.kind, self.q = kind, np.asarray(q)

    def value(self, step):
        return self.q.tolist(), None


#: What the solutions page calls wrong, and the runs the issues named, with
#: the criterion that must fail and by how much at least (measure /
#: threshold): no reason on a threshold's edge.
#: (label, (eta, lambda^2, eta_d), part, measure, factor)
WRONG = [
    ("eta_d = 100, cube: the tip stopped at a face in one step", (4.0, 0.01, 100.0),
     "plane", "step", 1.5),
    ("eta_d = 100, sphere: the shaft's line slammed against the border", (4.0, 0.01, 100.0),
     "sphere", "step", 1.1),
    ("eta = 10: the shaft swept across the sphere", (10.0, 0.01, 5.0), "sphere", "step", 1.4),
    ("eta 5, lambda^2 1e-4, eta_d 20: a peak joint speed of 1.71 rad/s", (5.0, 1e-4, 20.0),
     "sphere", "step", 1.1),
    ("eta 5, lambda^2 1e-4, eta_d 10: a peak of 1.75 rad/s, no one step over 0.7 rad/s",
     (5.0, 1e-4, 10.0), "sphere", "step", 1.1),
    ("eta_d = 1: still short of a face", (4.0, 0.01, 1.0), "plane", "short", 1.8),
    ("eta = 2: short of a target while the shaft pivots", (2.0, 0.01, 5.0), "sphere",
     "short", 2.0),
    ("lambda^2 = 1, the lesson's damping", (4.0, 1.0, 5.0), "plane", "short", 10.0),
]


@pytest.mark.parametrize("label, parameters, kind, name, factor", WRONG,
                         ids=[w[0].split(":")[0] for w in WRONG])
def test_what_the_solutions_call_wrong_fails_with_a_margin(parts, label, parameters, kind,
                                                           name, factor):
    common, planes, sphere = parts
    module, targets = ((planes, hw.PLANE_TARGETS) if kind == "plane"
                       else (sphere, hw.SPHERE_TARGETS))
    q = np.asarray(module.simulate(common.ControlParameters(*parameters), dq(targets)).q)
    crossing, short, step = measure(q, targets, kind)
    threshold = {"short": t.END_POINT_TOLERANCE, "step": t.MAX_VELOCITY_CHANGE}[name]
    value = {"short": short, "step": step}[name]
    assert value > factor * threshold, (label, value, threshold)
    if name == "step":
        # The grader's own check, on this trajectory, says so, and the
        # instructors' page quotes the number.
        passed, reason = checks.check_smooth(Recorded(kind, q))
        assert not passed and "a joint velocity changes by" in reason, reason
        assert f"{value:.3f} rad/s" in (ROOT / "book" / "instructors.md").read_text()
    if "peak" in label:
        peak = np.abs(rubric.joint_velocities(q, hw.TAU)).max()
        assert f"{peak:.2f} rad/s" in label, (label, peak)


@pytest.mark.parametrize("parameters, kind, passes", [
    ((4.0, 0.01, 20.0), "plane", False), ((6.0, 0.01, 5.0), "sphere", True)])
def test_the_settings_between_the_columns_are_judged_as_the_page_says(parts, parameters,
                                                                      kind, passes):
    common, planes, sphere = parts
    module = planes if kind == "plane" else sphere
    q = np.asarray(module.simulate(common.ControlParameters(*parameters)).q)
    value = measure(q, hw.PLANE_TARGETS if kind == "plane" else hw.SPHERE_TARGETS, kind)[2]
    assert checks.check_smooth(Recorded(kind, q))[0] == passes
    assert f"{value:.3f} rad/s" in (ROOT / "book" / "instructors.md").read_text()


def test_the_reference_passes_the_graders_smooth_check(parts):
    common, planes, sphere = parts
    for kind, module in (("plane", planes), ("sphere", sphere)):
        passed, reason = checks.check_smooth(Recorded(kind, module.simulate().q))
        assert passed, reason


def test_the_rubric_leaves_out_only_the_target_switches():
    """A jump of u where a new target takes over is not judged; the same
    jump one step earlier or later is, and so is a stop in one step."""
    tau, ends = hw.TAU, hw.SEGMENT_ENDS
    steady = np.zeros(hw.SAMPLES - 1)
    steady[ends[0]:] = 1.0                  # u jumps as segment 2 starts
    q = np.cumsum(np.r_[0.0, tau * steady])[:, None] * np.ones(6)
    assert rubric.judge_smooth(q, tau, ends, 0.3, t.SMOOTHNESS_WINDOW)[0]
    for shift in (-1, 1):
        late = np.zeros(hw.SAMPLES - 1)
        late[ends[0] + shift:] = 1.0
        q = np.cumsum(np.r_[0.0, tau * late])[:, None] * np.ones(6)
        passed, step, at, _ = rubric.judge_smooth(q, tau, ends, 0.3, 1)
        assert not passed and np.isclose(step, 1.0) and np.isclose(at, tau * (ends[0] + shift))


def test_the_window_adds_up_small_steps_and_sees_chatter():
    """Steps of 0.3 rad/s, each under the limit alone, changing sign every
    step (chatter): over the window they add up past the limit; the same
    steps spread one per window do not."""
    tau, ends, window = hw.TAU, hw.SEGMENT_ENDS, t.SMOOTHNESS_WINDOW
    limit = t.MAX_VELOCITY_CHANGE
    step = 0.9 * limit * 2 / window       # window / 2 steps of it exceed the limit
    chatter = np.zeros(hw.SAMPLES - 1)
    chatter[100:100 + window] = step * (np.arange(window) % 2)
    q = np.cumsum(np.r_[0.0, tau * chatter])[:, None] * np.ones(6)
    passed, change, _, _ = rubric.judge_smooth(q, tau, ends, limit, window)
    assert not passed and change > limit
    assert step < limit             # no one step of it is over the limit
    spread = np.zeros(hw.SAMPLES - 1)
    spread[100::2 * window] = step
    q = np.cumsum(np.r_[0.0, tau * spread])[:, None] * np.ones(6)
    assert rubric.judge_smooth(q, tau, ends, limit, window)[0]
