"""The chapter's claims, one step away from where the chapter shows them.

Perturbed: the chapter runs again with every run's start moved by about
1e-9 rad, and every number its cells print must be the committed one, digit
for digit, unless it is registered as sensitive (claims_going_further.py),
which its prose then says, and which this test checks it is.

Extended: every claim of the prose about how a run ends is re-checked, in its
own words, on a run three times as long (the registry names each, and the
words must still be in the prose); every sentence of the cells that report
runs that speaks of how a run ends is registered, or says why not.

The runs are the chapter's own functions (simulate, run_with_slack,
simulate_keep_in) called for longer; what they produce is measured here with
the planar arm's closed form (phi_i = q_1 + ... + q_i, 1 m links) or the
robot model, not with the chapter's helpers.
"""
import contextlib
import functools
import io
import re
from math import pi

import matplotlib
import nbformat
import numpy as np
import pytest
from dqrobotics import translation, vec4

from claims_going_further import (ENDING_WORDS, ENDINGS, NOT_ENDINGS, REPORTS, SENSITIVE,
                                  STARTS)
from conftest import GOING_FURTHER
from notebook_cells import SKIP_TAG, run_cells

TAU = 0.01
#: Three times the chapter's horizon of 4 s.
LONGER = 1200


def cells():
    return {cell.get("id"): cell for cell in nbformat.read(GOING_FURTHER, as_version=4).cells}


def normalized(text):
    return " ".join(text.split())


@pytest.fixture(scope="module")
def chapter():
    return run_cells(GOING_FURTHER).namespace


def planar_frames(q):
    """(x, y) of the 7 joint frames of the planar arm, from the closed form."""
    phi = np.cumsum(q)
    return np.cumsum(np.c_[np.cos(phi), np.sin(phi)], axis=0)


def segment_distance(a, b, p):
    s = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    return np.linalg.norm(p - (a + s * (b - a)))


def printed(value, digits=4):
    """value as the chapter prints it."""
    return f"{value:.{digits}f}"


# --- perturbed ----------------------------------------------------------------------

NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
#: The perturbations of every start: +-1e-9 rad on every joint, and signs drawn at random.
PERTURBATIONS = {
    "+1e-9": lambda size: np.full(size, 1e-9),
    "-1e-9": lambda size: np.full(size, -1e-9),
    "random signs": lambda size: 1e-9 * np.random.default_rng(36).choice([-1.0, 1.0], size),
}


def perturbed_run(perturbation):
    """What every code cell prints when the chapter runs with each start of
    STARTS moved by perturbation(size): {cell id: text}. The cells run here
    with exec, in a namespace of their own (the shared run of notebook_cells is
    left alone), without the install cell, the replays and the figures, which
    print nothing."""
    matplotlib.use("Agg")
    namespace = {"_perturbation": perturbation}
    texts = {}
    for cell in nbformat.read(GOING_FURTHER, as_version=4).cells:
        if (cell.cell_type != "code" or SKIP_TAG in cell.metadata.get("tags", [])
                or "%pip" in cell.source or "plt.show()" in cell.source):
            continue
        source = cell.source
        if cell.get("id") in STARTS:
            line = STARTS[cell.get("id")]
            name = line.split(" = ")[0]
            source = source.replace(line, f"{line}\n{name} = {name} + _perturbation(len({name}))")
        output = io.StringIO()
        with contextlib.redirect_stdout(output):
            exec(compile(source, cell.get("id"), "exec"), namespace)
        texts[cell.get("id")] = output.getvalue()
    return texts


def committed_text(cell):
    return "".join(output.get("text", "") for output in cell.get("outputs", []))


def test_every_start_is_where_the_registry_says():
    # A start renamed or moved would leave its run unperturbed: fail instead.
    found = cells()
    for cell_id, line in STARTS.items():
        assert found[cell_id].source.count(line) == 1, f"{cell_id} has no line {line!r}"
    # And every run starts from one of them: no other q0 is set anywhere.
    for cell_id, cell in found.items():
        if cell.cell_type == "code" and cell_id not in STARTS:
            assert not re.search(r"^\w*q0 = ", cell.source, re.M), f"{cell_id} sets a start"


@pytest.fixture(scope="module")
def perturbed():
    return {name: perturbed_run(perturbation) for name, perturbation in PERTURBATIONS.items()}


def test_every_printed_number_holds_when_the_starts_move_by_1e_9(perturbed):
    committed = {cell_id: committed_text(cell) for cell_id, cell in cells().items()
                 if cell.cell_type == "code"}
    moved = set()
    for name, texts in perturbed.items():
        assert texts.keys() <= committed.keys()
        for cell_id, text in texts.items():
            reference = committed[cell_id]
            # Everything but the numbers is the same text (True stays True).
            assert NUMBER.sub("#", text) == NUMBER.sub("#", reference), (name, cell_id, text)
            for got, want in zip(NUMBER.findall(text), NUMBER.findall(reference)):
                if got != want:
                    assert (cell_id, want) in SENSITIVE, (
                        f"{cell_id} prints {want} in the chapter but {got} when the starts "
                        f"move by 1e-9 ({name}): the number is set by round-off. Print what "
                        "is robust, or register it in claims_going_further.SENSITIVE and say "
                        "so in the prose")
                    moved.add((cell_id, want))
    # A number registered as sensitive is sensitive: it moved in some run.
    assert moved == set(SENSITIVE), f"registered but never moved: {set(SENSITIVE) - moved}"


def test_the_prose_calls_every_sensitive_number_sensitive():
    found = cells()
    for (code_id, number), (prose_id, words) in SENSITIVE.items():
        assert number in committed_text(found[code_id]), (code_id, number)
        prose = normalized(found[prose_id].source)
        assert number in prose and words in prose, (prose_id, number, words)


# --- extended: the registry ------------------------------------------------------------

def test_every_ending_claim_is_in_the_prose_in_its_own_words():
    found = cells()
    for name, (cell_id, words) in ENDINGS.items():
        assert words in normalized(found[cell_id].source), (
            f"{name}: {cell_id} no longer says {words!r}: reword the registry with the prose, "
            "and check that its test still checks what the prose says")
        assert f"test_{name}" in globals(), f"no test for the claim {name}"
    for (cell_id, words), _ in NOT_ENDINGS.items():
        assert words in normalized(found[cell_id].source), (cell_id, words)
    # And every test of a longer run checks a registered claim.
    extended = {name.removeprefix("test_") for name in globals() if name.startswith("test_")}
    assert extended - STRUCTURAL == set(ENDINGS), extended - STRUCTURAL ^ set(ENDINGS)


#: The tests of this module that check the registries themselves, or the
#: perturbed runs, rather than one claim on a longer run.
STRUCTURAL = {"every_start_is_where_the_registry_says",
              "every_printed_number_holds_when_the_starts_move_by_1e_9",
              "the_prose_calls_every_sensitive_number_sensitive",
              "every_ending_claim_is_in_the_prose_in_its_own_words",
              "every_sentence_on_how_a_run_ends_is_registered"}


def sentences(text):
    """The sentences of a markdown cell, without its code blocks and fences."""
    text = re.sub(r"```.*?```", " ", text, flags=re.S)
    text = re.sub(r"^:{3,}.*$", " ", text, flags=re.M)
    return re.split(r"(?<=[.!?])\s+(?=[A-Z*(])", normalized(text))


def test_every_sentence_on_how_a_run_ends_is_registered():
    found = cells()
    words = re.compile(ENDING_WORDS, re.I)
    unregistered = []
    for cell_id in REPORTS:
        phrases = [w for c, w in ENDINGS.values() if c == cell_id]
        phrases += [w for c, w in NOT_ENDINGS if c == cell_id]
        for sentence in sentences(found[cell_id].source):
            if words.search(sentence) and not any(
                    phrase in sentence or sentence in phrase for phrase in phrases):
                unregistered.append(f"{cell_id}: {sentence}")
    assert not unregistered, (
        "these sentences say how a run ends and are not in claims_going_further.ENDINGS "
        "(with a test on a longer run) nor in NOT_ENDINGS (with the reason):\n  "
        + "\n  ".join(unregistered))


# --- extended: section 1 ------------------------------------------------------------------

@functools.cache
def ball_run(constraint):
    """Section 1's run with this constraint, three times as long: 12 s."""
    chapter = run_cells(GOING_FURTHER).namespace
    return chapter["simulate"](chapter["robot"], chapter["ball_q0"], chapter["ball_target"],
                               chapter[constraint], steps=LONGER)


def ball_distances(q_samples):
    """Distances from the ball's centre to every joint frame and every link."""
    centre = np.array([1.5, 2.0])
    frames, links = [], []
    for q in q_samples:
        points = np.vstack([[0.0, 0.0], planar_frames(q)])
        frames.append(np.linalg.norm(points[1:] - centre, axis=1))
        links.append([segment_distance(points[k], points[k + 1], centre) for k in range(7)])
    return np.array(frames), np.array(links)


def tip_errors(q_samples, target=(0.0, 6.0)):
    return np.array([np.linalg.norm(planar_frames(q)[-1] - target) for q in q_samples])


def test_frames_stay_out_and_the_tip_reaches_the_target(chapter):
    q = ball_run("frame_ball_constraint")
    frames, _ = ball_distances(q)
    assert printed(frames.min()) == "0.4995", "never nearer than 0.4995 m, in 12 s too"
    assert np.all(tip_errors(q)[400:] < 1e-3), "the tip reaches the target and stays"


def test_no_link_enters_the_ball(chapter):
    _, links = ball_distances(ball_run("link_ball_constraint"))
    assert links.min() > 0.2


def test_the_link_run_never_reaches_the_target(chapter):
    errors = tip_errors(ball_run("link_ball_constraint"))
    assert printed(errors[400]) == "0.3384" and errors.min() > 0.1


def test_a_link_comes_ever_nearer_and_never_enters(chapter):
    _, links = ball_distances(ball_run("link_ball_constraint"))
    nearest = links.min(axis=1)
    assert nearest[800:].min() < nearest[:401].min() - 0.1, "nearer in the last 4 s"
    assert np.all(np.diff(nearest[800:]) < 1e-9), "and still coming nearer"
    assert nearest.min() > 0.2


# --- extended: section 2 ------------------------------------------------------------------

def wall_gaps(chapter, with_residual):
    """The descending wall's distance to the nearest joint frame, 12 s (the wall
    moves for 4 s, then stands at y = 2)."""
    q = chapter["simulate"](chapter["robot"], chapter["wall_q0"], chapter["wall_target"],
                            lambda q_, t: chapter["moving_wall_rows"](q_, t, with_residual),
                            steps=LONGER)
    wall_y = [4.0 - 0.5 * min(k * TAU, 4.0) for k in range(len(q))]
    return np.array([y - planar_frames(q_)[:, 1].max() for y, q_ in zip(wall_y, q)])


def test_without_the_residual_a_frame_stays_behind(chapter):
    gaps = wall_gaps(chapter, False)
    assert np.argmax(gaps < 0) == 219 and np.all(gaps[219:] < 0)
    assert printed(-gaps[400]) == "0.4193", "at 4 s, as the wall stops"


def test_with_the_residual_no_frame_is_ever_behind(chapter):
    gaps = wall_gaps(chapter, True)
    assert gaps.min() >= 0, "never behind the wall, in 12 s"
    assert printed(gaps[:401].min()) == "0.0716", "0.0716 m at the closest in the first 4 s"


# --- extended: section 3 ------------------------------------------------------------------

def side_gaps(q_samples, speed=1.0):
    """The side wall x = 5.5 - speed t, which never stops, to the nearest frame."""
    return np.array([5.5 - speed * k * TAU - planar_frames(q)[:, 0].max()
                     for k, q in enumerate(q_samples)])


def within_limits(q_samples):
    return bool(np.all(np.abs(q_samples) <= pi / 8 + 1e-9))


def conflict_run(chapter, rows, steps=LONGER, **options):
    return chapter["run_with_slack"](rows, steps=steps, **options)


def test_slack_on_the_collision_rows_never_stops(chapter):
    q, _, stop = conflict_run(chapter, lambda q_, t: (*chapter["side_wall_rows"](q_, t),
                                                      *chapter["joint_limit_rows"](q_)))
    assert stop is None and len(q) == LONGER + 1
    gaps = side_gaps(q)
    assert np.argmax(gaps < 0) == 344 and np.all(gaps[344:] < 0), "behind from 3.44 s on"
    assert within_limits(q)


def test_the_layered_run_stops_with_its_frames_in_front(chapter):
    q, _, stop = conflict_run(chapter, lambda q_, t: chapter["layered"](
        *chapter["side_wall_rows"](q_, t), 0.5, *chapter["joint_limit_rows"](q_)))
    assert stop == 249, "the same stop, however long the run may go"
    gaps = side_gaps(q)
    assert gaps.min() >= 0 and printed(gaps[-1]) == "0.8596" and within_limits(q)


def test_the_wall_reaches_the_stopped_arms(chapter):
    for name, at in (("layered_q", 3.35), ("hard_q", 3.26)):
        stopped = np.asarray(chapter[name])
        stop = len(stopped) - 1
        held = np.repeat(stopped[-1:], LONGER - stop, axis=0)    # the arm held still, 12 s
        gaps = np.array([5.5 - (stop + k) * TAU - planar_frames(q)[:, 0].max()
                         for k, q in enumerate(held)])
        reached = (stop + np.argmax(gaps <= 0)) * TAU
        assert gaps[0] > 0 and abs(reached - at) < 0.015, (name, reached)
        assert reached < 3.49


@functools.cache
def limits_soft_run():
    """(d), the joint limits soft and the wall's rows hard, for 12 s."""
    chapter = run_cells(GOING_FURTHER).namespace
    return chapter["run_with_slack"](lambda q_, t: (*chapter["joint_limit_rows"](q_),
                                                    *chapter["side_wall_rows"](q_, t)),
                                     steps=LONGER)


def test_slack_on_the_joint_limits_keeps_the_margin_only_for_a_while():
    q, _, stop = limits_soft_run()
    assert stop is None, "the run never stops (its printed claim), in 12 s either"
    gaps = side_gaps(q)
    assert gaps[:401].min() >= 0.5 - 1e-9 and printed(gaps[:401].min()) == "0.7929"
    beyond = np.maximum(q - pi / 8, -pi / 8 - q).max(axis=1)
    assert np.argmax(beyond > 1e-6) == 110 and printed(beyond[:401].max()) == "0.5738"


def test_slack_on_the_joint_limits_loses_the_margin_later():
    q, _, _ = limits_soft_run()
    gaps = side_gaps(q)
    lost = np.argmax(gaps < 0.5 - 1e-6)
    assert lost > 400 and gaps.min() < 0, "the margin lost after 4 s, then the wall crossed"
    # When the wall nears the base: frame 1, 1 m from it, can keep the margin
    # only while the wall is more than 0.5 m beyond x = -1.
    assert 5.5 - lost * TAU < -1 + 0.5 + 0.05


@functools.cache
def rest_run(penalty, rho):
    """The rho runs of the chapter, three times as long: 45 s."""
    chapter = run_cells(GOING_FURTHER).namespace
    q, slacks, stop = chapter["run_with_slack"](
        lambda q_, t: chapter["layered"](*chapter["rest_wall_rows"](q_), 0.5), rho=rho,
        penalty=penalty, q0=chapter["wall_q0"], target=chapter["wall_target"],
        steps=3 * chapter["rest_steps"])
    assert stop is None
    nearest = np.array([3.0 - planar_frames(q_)[:, 1].max() for q_ in q])
    return nearest, slacks


def test_rho_10_ends_on_the_wall(chapter):
    nearest, _ = rest_run("quadratic", 10.0)
    assert printed(nearest[1500]) == printed(nearest[-1]) == "0.0000"
    assert nearest.min() >= -1e-9, "on the wall, never behind it"


def test_rho_1000_settles_inside_the_margin(chapter):
    nearest, slacks = rest_run("quadratic", 1000.0)
    assert printed(nearest[1500]) == printed(nearest[-1]) == "0.4554"
    assert np.ptp(nearest[1500:]) < 5e-6, "settled: the last 30 s move it by less than 5e-6 m"
    assert printed(slacks[-1].max()) == "0.0446"


def test_l1_settles_on_the_margin_without_slack(chapter):
    nearest, slacks = rest_run("l1", 100.0)
    assert np.abs(slacks).max() < 1e-9, "no slack at any of the 4500 steps"
    assert printed(nearest[1500]) == printed(nearest[-1]) == "0.5000"


# --- extended: section 4 ------------------------------------------------------------------

def sphere_excursion(chapter, q_samples):
    vs050, centre = chapter["vs050"], vec4(chapter["keep_in_centre"])[1:]
    tips = np.array([vec4(translation(vs050.fkm(q)))[1:] for q in q_samples])
    return np.linalg.norm(tips - centre, axis=1) - chapter["keep_in_radius"]


@functools.cache
def keep_in_run(tau, look_ahead):
    """The section's runs, three times as long: 30 s."""
    chapter = run_cells(GOING_FURTHER).namespace
    return chapter["simulate_keep_in"](tau, look_ahead=look_ahead, duration=30.0)


def test_the_first_order_vfi_stays_outside_and_nearly_settled(chapter):
    q, _, _ = keep_in_run(TAU, False)
    out = sphere_excursion(chapter, q)
    assert np.all(out[int(1.6 / TAU):] > 0), "outside from 1.60 s on"
    at_10 = out[800:1001].max()
    last, before = out[-200:].max(), out[-400:-200].max()
    assert printed(1000 * at_10, 2) == "12.54"
    assert at_10 <= last < 1.02 * at_10, "creeping up, by less than 2 %"
    assert abs(last - before) < 0.01 * last, "and settled by 30 s"


def test_the_exact_form_is_within_2_percent(chapter):
    for tau in (TAU, TAU / 2):
        q, speed, _ = keep_in_run(tau, False)
        last = sphere_excursion(chapter, q)[-int(round(2 / tau)):].max()
        V = speed[-int(round(2 / tau)):].mean()
        exact = np.sqrt(0.05**2 + tau * V**2) - 0.05
        assert abs(exact - last) < 0.02 * last, (tau, exact, last)


def test_the_look_ahead_keeps_every_sample_inside(chapter):
    q, _, alpha = keep_in_run(TAU, True)
    assert sphere_excursion(chapter, q).max() <= 0 and np.any(alpha < 1)


def test_the_long_step_look_ahead_never_leaves(chapter):
    q, _, alpha = keep_in_run(0.08, True)
    assert len(alpha) == 375, "every step ended"
    assert sphere_excursion(chapter, q).max() <= 0 and np.sum(alpha[:125] < 1) == 124


# --- extended: exercise 14's scene -----------------------------------------------------

@pytest.fixture
def longer_softening_scene(monkeypatch):
    """Exercise 14's check, judging runs three times as long (24 s)."""
    from robots.exercises import going_further
    monkeypatch.setitem(going_further.SOFTEN_SCENE, "duration",
                        3 * going_further.SOFTEN_SCENE["duration"])
    return going_further.diagnose_softened_constraint


def chapters_rows(chapter, soft, hard):
    """Rows of exercise 14's scene from the chapter's own gf14_ functions:
    soft and hard name the kinds ("margin", "contact", "limits")."""
    def kinds(q, t, names):
        rows = {"margin": lambda: chapter["gf14_wall_rows"](q, t, 0.5),
                "contact": lambda: chapter["gf14_wall_rows"](q, t, 0.0),
                "limits": lambda: chapter["gf14_joint_limits"](q)}
        parts = [rows[name]() for name in names] or [(np.zeros((0, 7)), np.zeros(0))]
        return np.vstack([W for W, _ in parts]), np.concatenate([w for _, w in parts])
    return lambda q, t: (*kinds(q, t, soft), *kinds(q, t, hard))


def test_the_softening_scene_has_a_safe_motion(chapter, longer_softening_scene):
    correct, message = longer_softening_scene(
        chapters_rows(chapter, ["margin"], ["contact", "limits"]))
    assert correct, message
    kept = float(re.search(r"the frames ended (\d\.\d+) m from the wall", message).group(1))
    assert kept > 0.4, "most of the margin kept, 18 s after the wall stopped"


def test_every_row_hard_stops_before_the_wall_does(chapter, longer_softening_scene):
    correct, message = longer_softening_scene(
        chapters_rows(chapter, [], ["margin", "contact", "limits"]))
    stop = float(re.search(r"at t = (\d+\.\d+) s your hard rows conflict", message).group(1))
    assert not correct and stop < 5.8, message
    # Positions do not conflict: curled to its limits, every frame is more than
    # the margin from where the wall stops.
    assert 2.6 - planar_frames(np.full(7, pi / 8))[:, 0].max() > 0.5


def test_no_margin_ends_on_the_wall(chapter, longer_softening_scene):
    correct, message = longer_softening_scene(chapters_rows(chapter, [], ["contact", "limits"]))
    assert not correct and "your rows keep no margin at all" in message
    assert "joint frame is 0.0000 m from the wall" in message
