"""The lesson's claims about its own runs, and where each comes from (issue 36).

Three registries, read by tests/notebooks/test_lesson_claims.py, each run
against the notebook's real code (tests/notebook_cells.py runs its cells):

QUOTES
    Every number the prose quotes from a run: the prose cell, the number as
    the prose writes it, and how to compute it from the notebook's variables
    after a run of its cells. The test checks that it is what the run gives,
    to its printed digits, and that it holds to them when every run's start
    is perturbed by about 1e-9 rad (PERTURBATION, three seeds): it may then
    move by at most a tenth of its last digit. A number that round-off sets
    is marked ``sensitive`` with the words the prose uses to say so; the
    test checks that the prose says them and that the perturbation does
    move it.

ENDINGS
    Every claim of the prose about how a run ends ("stops", "settles",
    "keeps", "never", "ends at", "rests", "reaches"), in the claim's own
    words, with a check of it on the runs made three times as long
    (EXTENDED_TIME, 12 s instead of 4 s, the notebook's cells run with its
    final_time changed).

NOT_ENDINGS
    The words of those kinds in the cells that describe runs (RUN_PROSE)
    that are not about how a run ends, each with its reason: the test finds
    every such word and wants it in an ending or here.

The perturbation and the longer horizon go through the notebook's own
variables: the start of every run is one of STARTS, defined once in the cell
named there, and every run's length follows ``final_time`` (cell s4-06).
"""
from dataclasses import dataclass
from typing import Callable

import numpy as np
from dqrobotics import translation, vec4

from conftest import LESSON
from notebook_cells import run_cells

#: The variable that holds each run's start, by the cell that defines it:
#: the stretched arm (section 4's sweep, section 5's runs), the two-wall
#: start (section 8.1, the flipped normal's four runs too) and the entry
#: sphere's (section 8.2).
STARTS = {"s4-06": "stretched_q0", "s8-04": "wall_q0", "s8-24": "sphere_q0"}
#: The size of the perturbation of every start [rad per joint], and its seeds.
PERTURBATION = 1e-9
SEEDS = (1, 2, 3)
#: The longer horizon of the extended runs: three times the lesson's 4 s.
EXTENDED_TIME = 12.0


def nominal():
    """The lesson's cells, run once per process (shared with other tests)."""
    return run_cells(LESSON)


def perturbed(seed):
    """The lesson's cells, each run's start moved by PERTURBATION-sized
    normal offsets (its own per start), drawn with `seed`; and the offsets."""
    rng = np.random.default_rng(seed)
    offsets = {name: PERTURBATION * rng.standard_normal(7) for name in STARTS.values()}
    append = {cell: f"{name} = {name} + np.array({offsets[name].tolist()!r})"
              for cell, name in STARTS.items()}
    return run_cells(LESSON, append=append), offsets


def extended():
    """The lesson's cells with every run EXTENDED_TIME long instead of 4 s."""
    return run_cells(LESSON, append={"s4-06": (
        f"final_time = {EXTENDED_TIME}\nsteps = int(round(final_time / tau))\n"
        "times = tau * np.arange(steps + 1)")})


# --- what the quotes and the endings compute from the notebook's variables --

def to_target(ns, q, target="td", robot="robot"):
    """The tip's distance to a target of the notebook at configuration q."""
    return float(np.linalg.norm(vec4(translation(ns[robot].fkm(q)) - ns[target])))


def speed(q_run, tau=0.01):
    """The fastest joint speed of a run, over all its steps."""
    return float(np.abs(np.diff(q_run, axis=0)).max() / tau)


def closing(distance, tau=0.01):
    """How fast a distance shrinks in a run's last step [mm/s]."""
    return 1000 * float(distance[-2] - distance[-1]) / tau


def frame_ys(ns, q):
    """y of the seven joint frames at q."""
    return np.array([vec4(translation(ns["robot"].fkm(q, i)))[2] for i in range(7)])


def first_time(mask, tau=0.01):
    """The time of the first sample where mask holds, or None."""
    found = np.flatnonzero(mask)
    return tau * found[0] if found.size else None


def last_time(mask, tau=0.01):
    found = np.flatnonzero(mask)
    return tau * found[-1] if found.size else None


def by_key(runs, key):
    """runs[key] for a sweep keyed by floats such as tau * gain (0.01 * 190 is
    1.9000000000000001): the entry whose key is nearest."""
    return runs[min(runs, key=lambda k: abs(k - key))]


def beyond_top(ns, gain):
    """The wall sweep's nearest joint to the top wall, at every sample."""
    return ns["wall_sweep_distances"][gain]["top wall"]


def flipped_tip_y(ns, index):
    """The tip's y at every sample of the flipped normal's run `index`."""
    return np.array([vec4(translation(ns["robot"].fkm(q)))[2] for q in ns["flipped_runs"][index][0]])


def flipped_jump(ns, index=0):
    """The step at which the flipped run `index` first turns a joint faster
    than 100 rad/s."""
    q_run = ns["flipped_runs"][index][0]
    return int(np.argmax(np.abs(np.diff(q_run, axis=0)).max(axis=1) / ns["tau"] > 100))


def top_tip(ns):
    """Section 8.1's run: the tip's distance to the top wall, every sample."""
    return ns["wall_distances"]["top"][:, -1]


def slack_steps(ns):
    return np.flatnonzero(~ns["active"][:, 12])


def log_share(ns):
    """The slack steps' share of the gap to the bound, in log terms [%]."""
    tip, eta_d, tau = top_tip(ns), ns["eta_d"], ns["tau"]
    excess = np.log(tip[1:] / tip[:-1]) - np.log(1 - tau * eta_d)
    return 100 * excess[slack_steps(ns)].sum() / excess.sum()


def largest_drop(ns, wall):
    distances = ns["wall_distances"][wall]
    return 100 * (1 - (distances[1:] / distances[:-1]).min())


def first_order_miss(ns):
    """The largest one-step miss of the tip's first-order prediction (s8-16)."""
    from dqrobotics.robot_modeling import DQ_Kinematics

    robot, q, tip = ns["robot"], ns["wall_q"], top_tip(ns)
    u = np.diff(q, axis=0) / ns["tau"]
    predicted = tip[:-1] + ns["tau"] * np.array([
        DQ_Kinematics.point_to_plane_distance_jacobian(
            DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q_k), robot.fkm(q_k)),
            translation(robot.fkm(q_k)), ns["pi_top"]) @ u_k
        for q_k, u_k in zip(q[:-1], u)]).ravel()
    return float(np.abs(tip[1:] - predicted).max())


# --- the quotes -----------------------------------------------------------------

@dataclass(frozen=True)
class Quote:
    cell: str           #: the prose cell that quotes it
    text: str           #: the number as the prose writes it (sign included)
    value: Callable     #: value(namespace) -> the number, unrounded
    sensitive: str = "" #: the prose's words that call it set by round-off

    @property
    def decimals(self):
        return len(self.text.partition(".")[2])

    @property
    def unit(self):
        """The size of the number's last printed digit."""
        return 10.0 ** -self.decimals

    def printed(self, value):
        return f"{value:.{self.decimals}f}"


DAMPING = "damping_sweep_distance"
QUOTES = [
    # Section 4: the damping sweep (s4-09).
    Quote("s4-08", "0.0001", lambda ns: ns[DAMPING][0.001][-1]),
    Quote("s4-08", "267", lambda ns: speed(ns["damping_sweep_q"][0.001])),
    Quote("s4-08", "-4.710", lambda ns: ns["damping_sweep_q"][0.001][-1, 0]),
    Quote("s4-08", "3.3", lambda ns: speed(ns["damping_sweep_q"][10.0])),
    Quote("s4-08", "0.1208", lambda ns: ns[DAMPING][10.0][-1]),
    Quote("s4-08", "21.55", lambda ns: closing(ns[DAMPING][10.0])),
    Quote("s4-08", "0.0544", lambda ns: ns["slow_distance"][-1]),
    Quote("s4-08", "11.4", lambda ns: speed(ns["damping_sweep_q"][1.0])),
    Quote("s4-08", "0.0236", lambda ns: ns[DAMPING][1.0][-1]),
    Quote("s4-08", "5.39", lambda ns: closing(ns[DAMPING][1.0])),
    # Section 5: the joint-limit run (s5-08, s5-10, s5-14), the free run (s5-16).
    Quote("s5-09", "0.3856", lambda ns: ns["joint_limit_q"][-1, :5].min()),
    Quote("s5-09", "0.3856", lambda ns: ns["joint_limit_q"][-1, :5].max()),
    Quote("s5-13", "0.00705", lambda ns: (ns["q_plus"][:5] - ns["joint_limit_q"][-1, :5]).max()),
    Quote("s5-13", "1.5251", lambda ns: to_target(ns, ns["joint_limit_q"][-1])),
    Quote("s5-15", "1.4697", lambda ns: to_target(ns, ns["q_best"])),
    Quote("s5-15", "0.0967", lambda ns: ns["q_best"][5]),
    Quote("s5-15", "1.5251", lambda ns: to_target(ns, ns["joint_limit_q"][-1])),
    Quote("s5-15", "0.0071", lambda ns: ns["last_speed"][:5].min()),
    Quote("s5-17", "0.0236", lambda ns: float(np.linalg.norm(ns["error_free"]))),
    Quote("s5-17", "0.1525", lambda ns: ns["sigma"][1]),
    Quote("s5-17", "0.2271", lambda ns: ns["rate"]),
    # Section 5: the joint-limit sweep (s5-18, s5-20).
    Quote("s5-22", "1.4697", lambda ns: to_target(ns, by_key(ns["limit_sweep_q"], 0.1)[-1])),
    Quote("s5-22", "1.5251", lambda ns: to_target(ns, by_key(ns["limit_sweep_q"], 0.01)[-1])),
    Quote("s5-22", "0.0076", lambda ns: by_key(ns["limit_sweep_beyond"], 1.5).max()),
    Quote("s5-22", "0.0114", lambda ns: by_key(ns["limit_sweep_beyond"], 1.9).max()),
    Quote("s5-22", "39", lambda ns: (by_key(ns["limit_sweep_beyond"], 1.5) > ns["round_off"]).sum()),
    Quote("s5-22", "162", lambda ns: (by_key(ns["limit_sweep_beyond"], 1.9) > ns["round_off"]).sum()),
    # Section 8.1: the wall sweep (s8-11).
    Quote("s8-14", "0.2786", lambda ns: ns["wall_sweep_tip"][0.5][-1]),
    Quote("s8-14", "0.0381", lambda ns: ns["wall_sweep_tip"][1.0][-1]),
    Quote("s8-14", "1.54", lambda ns: first_time(ns["wall_sweep_tip"][5.0] < 1e-3)),
    Quote("s8-14", "0.44", lambda ns: first_time(ns["wall_sweep_tip"][20.0] < 1e-3)),
    Quote("s8-14", "0.25", lambda ns: first_time(ns["wall_sweep_tip"][100.0] < 1e-3)),
    Quote("s8-14", "0.1115", lambda ns: -beyond_top(ns, 150.0).min()),
    Quote("s8-14", "0.03", lambda ns: 0.01 * beyond_top(ns, 150.0).argmin()),
    Quote("s8-14", "4", lambda ns: (beyond_top(ns, 150.0) < -1e-9).sum()),
    Quote("s8-14", "0.24", lambda ns: last_time(beyond_top(ns, 150.0) < -1e-9)),
    Quote("s8-14", "1.77", lambda ns: last_time(beyond_top(ns, 190.0) < -1e-9)),
    Quote("s8-14", "88", lambda ns: (beyond_top(ns, 190.0) < -1e-9).sum()),
    Quote("s8-14", "0.1416", lambda ns: -beyond_top(ns, 190.0).min()),
    # Section 8.1: the two-wall run (s8-08, s8-16).
    Quote("s8-15", "1.18", lambda ns: largest_drop(ns, "top")),
    Quote("s8-15", "1.40", lambda ns: largest_drop(ns, "bottom")),
    Quote("s8-15", "1.7201", lambda ns: top_tip(ns)[0]),
    Quote("s8-15", "0.0315", lambda ns: top_tip(ns)[0] * np.exp(-ns["eta_d"] * 4.0)),
    Quote("s8-15", "0.0309", lambda ns: top_tip(ns)[0] * (1 - 0.01 * ns["eta_d"]) ** 400),
    Quote("s8-15", "0.0381", lambda ns: top_tip(ns)[400]),
    Quote("s8-15", "394", lambda ns: ns["active"][:400, 12].sum()),
    Quote("s8-15", "30", lambda ns: slack_steps(ns)[0]),
    Quote("s8-15", "35", lambda ns: slack_steps(ns)[-1]),
    Quote("s8-15", "24.0", lambda ns: speed(ns["wall_q"])),
    Quote("s8-15", "1.3212", lambda ns: top_tip(ns)[slack_steps(ns)[0]]),
    Quote("s8-15", "1.4183", lambda ns: top_tip(ns)[slack_steps(ns)[-1] + 1]),
    Quote("s8-15", "63", lambda ns: log_share(ns)),
    Quote("s8-15", "0.0382", first_order_miss),
    Quote("s8-17", "0.8451", lambda ns: ns["wall_distances"]["bottom"].min()),
    # Section 8.1: the flipped normal's four runs (s8-20).
    Quote("s8-22", "0.03", lambda ns: first_time(flipped_tip_y(ns, 0) > 2)),
    Quote("s8-22", "6.96", lambda ns: flipped_tip_y(ns, 0)[flipped_jump(ns)]),
    Quote("s8-22", "0.87", lambda ns: 0.01 * flipped_jump(ns)),
    Quote("s8-22", "6.4482", lambda ns: flipped_tip_y(ns, 0)[400], sensitive="set by round-off"),
    Quote("s8-22", "4.1", lambda ns: ns["flipped_runs"][0][0][400, 0] / (2 * np.pi),
          sensitive="set by round-off"),
    Quote("s8-22", "1943", lambda ns: speed(ns["flipped_runs"][0][0][:401]),
          sensitive="set by round-off"),
    # Section 8.2: the entry sphere (s8-24, s8-26).
    Quote("s8-25", "0.0253", lambda ns: ns["start_distance"]),
    Quote("s8-31", "356", lambda ns: sum(ns["sphere_active"][:400])),
]


# --- how the runs end, on runs three times as long ----------------------------

@dataclass(frozen=True)
class Ending:
    cell: str           #: the prose cell that makes the claim
    words: str          #: the claim, in the prose's own words
    holds: Callable     #: holds(namespace of the extended runs): asserts it


def _near_then_nearer(ns, value):
    """A damping run at 12 s: nearer than at 4 s, and still closing in."""
    distance = ns[DAMPING][value]
    assert distance[-1] < distance[400], f"lambda^2 = {value}: no nearer at 12 s than at 4 s"
    assert distance[-1] == 0 or distance[-2] >= distance[-1], f"lambda^2 = {value}: moving away"


def _all_damping_runs_go_on(ns):
    for value in ns[DAMPING]:
        _near_then_nearer(ns, value)


def _within_limits(q, ns, tolerance=1e-9):
    assert np.all(q >= ns["q_minus"] - tolerance) and np.all(q <= ns["q_plus"] + tolerance)


def _approaches_the_closest_point(ns, q_run):
    """Nearer the closest point within the limits at 12 s than at 4 s, and
    within 1e-4 m of it."""
    closest = to_target(ns, ns["q_best"])
    assert to_target(ns, q_run[-1]) - closest < to_target(ns, q_run[400]) - closest
    assert abs(to_target(ns, q_run[-1]) - closest) < 1e-4


def _settled_at_the_closest_point(ns, q_run):
    assert abs(to_target(ns, q_run[-1]) - to_target(ns, ns["q_best"])) < 1e-4
    assert abs(to_target(ns, q_run[-1]) - to_target(ns, q_run[-101])) < 1e-6, "still moving"


def _joints_6_and_7_keep_adjusting(ns):
    q = ns["joint_limit_q"]
    assert np.abs(q[-1, 5:] - q[400, 5:]).max() > 0.01, "joints 6 and 7 stood still after 4 s"
    np.testing.assert_allclose(q[-1, 5:], ns["q_best"][5:], atol=1e-3)


def _walls_never_crossed(ns, q_run):
    for q in q_run:
        y = frame_ys(ns, q)
        assert np.all(y <= 2 + 1e-12) and np.all(y >= -2 - 1e-12)


def _tip_presses_under_the_target(ns):
    tip = vec4(translation(ns["robot"].fkm(ns["wall_q"][-1])))
    assert abs(tip[1]) < 1e-3 and 2 - 1e-3 < tip[2] <= 2 + 1e-12, tip
    assert ns["active"][-100:, 12].all(), "the tip's top-wall row is not active at the end"


def _rests_on_the_wall_once_there(ns, gain):
    tip = ns["wall_sweep_tip"][gain]
    reached = np.flatnonzero(tip < 1e-3)[0]
    assert np.all(tip[reached:] < 1e-3), f"eta_d = {gain}: leaves the wall after reaching it"


def _overshoots_then_rests(ns, gain):
    top = beyond_top(ns, gain)
    last = np.flatnonzero(top < -1e-9)[-1]
    assert last < 400 and np.all(top[last + 1:] > -1e-9), f"eta_d = {gain}: crosses after 4 s"
    assert ns["wall_sweep_tip"][gain][-1] < 1e-6, f"eta_d = {gain}: not on the wall at 12 s"


def _free_run_through_the_wall(ns):
    q = ns["free_wall_q"]
    assert to_target(ns, q[-1]) < to_target(ns, q[400]) < 0.03, "not on to the target"
    assert (frame_ys(ns, q[-1]) > 2).sum() >= 5, "the arm is not through y = 2"


def _flipped_runs_feasible_and_apart(ns):
    ends = []
    for q_run, worst_row in ns["flipped_runs"]:
        assert worst_row < 1e-9, "a row broken"
        ends.append(vec4(translation(ns["robot"].fkm(q_run[-1])))[2])
    assert np.ptp(ends) > 0.01, f"the four runs end together at 12 s: {ends}"


def _flipped_rows_let_the_robot_out(ns):
    for q_run, _ in ns["flipped_runs"]:
        assert max(frame_ys(ns, q).max() for q in q_run[::10]) > 2


def _shaft_kept_in_the_sphere(ns):
    distance = ns["shaft_distance"]
    assert distance.max() <= ns["incision_safe_distance"]
    assert to_target(ns, ns["sphere_q"][-1], "sphere_target", "shaft_robot") < 1e-3


def _shaft_approaches_ever_more_slowly(ns):
    distance = ns["shaft_distance"]
    late = np.diff(distance[200:])
    assert np.all(late > -1e-12), "the shaft line moves back from the border"
    assert distance[-1] - distance[400] < distance[400] - distance[200], "not ever more slowly"


def _free_shaft_about_a_metre_away(ns):
    assert 0.9 < ns["free_shaft_distance"][-1] < 1.2
    assert ns["free_tip_error"] < 1e-3


def _third_wall_keeps_the_arm_off_it(ns):
    from dqrobotics import E_, i_

    robot, walls = ns["robot"], (ns["pi_top"], ns["pi_bottom"], i_ - 0.5 * E_)
    run = ns["sweep_run"](ns["translation_controller"](robot, 10.0, 1.0), ns["wall_q0"],
                          lambda q: ns["wall_constraint"](robot, q, walls, 1.0))
    for q in run[::5]:
        x = [vec4(translation(robot.fkm(q, i)))[1] for i in range(7)]
        assert min(x) > -0.5 - 1e-9, "the arm swings behind x = -0.5"
    assert 2 - frame_ys(ns, run[-1])[-1] < 0.05, "the arm no longer curls up under the top wall"


ENDINGS = [
    Ending("s4-08", "joint 1 ends at $-4.710$ rad",
           lambda ns: np.testing.assert_allclose(ns["damping_sweep_q"][0.001][-1, 0], -4.710,
                                                 atol=2e-3)),
    Ending("s4-08", "it has not stopped, it is still closing in at 21.55 mm/s",
           lambda ns: _near_then_nearer(ns, 10.0)),
    Ending("s4-08", "No run of the sweep has stopped at 4 s", _all_damping_runs_go_on),
    Ending("s4-08", "more than where it is when we stop looking", _all_damping_runs_go_on),
    Ending("s5-13", "**every joint stays within its limits**",
           lambda ns: _within_limits(ns["joint_limit_q"], ns)),
    Ending("s5-13", "But at 4 s the robot has **not stopped**",
           lambda ns: _approaches_the_closest_point(ns, ns["joint_limit_q"])),
    Ending("s5-13", "Joints 6 and 7, strictly inside their limits, keep adjusting to them",
           _joints_6_and_7_keep_adjusting),
    Ending("s5-13", "four different starts end at the same point",
           lambda ns: np.testing.assert_allclose(ns["q_best"], ns["closest_within_limits"](
               ns["joint_limit_q"][-1])[0], atol=1e-6)),
    Ending("s5-15", "Every start ends at the same configuration, 1.4697 m from the target",
           lambda ns: np.testing.assert_allclose(to_target(ns, ns["q_best"]), 1.4697, atol=5e-5)),
    Ending("s5-15", "the end effector nearly reaches the target, but only by turning joint 1 far "
                    "beyond $\\pi/8$",
           lambda ns: (np.testing.assert_array_less(to_target(ns, ns["free_q"]), 0.0236),
                       np.testing.assert_array_less(3 * np.pi / 8, ns["free_q"][0]))),
    Ending("s5-19", "with $\\tau\\eta_{JL} = 0.01$ it never leaves them",
           lambda ns: _within_limits(by_key(ns["limit_sweep_q"], 0.01), ns)),
    Ending("s5-22", "Up to $\\tau\\eta_{JL} = 1$ the curve never rises above the line",
           lambda ns: [_within_limits(by_key(ns["limit_sweep_q"], p), ns) for p in (0.01, 0.1, 0.5, 1.0)]),
    Ending("s5-22", "from 0.1 on it reaches the line within the first second, and the run ends "
                    "1.4697 m from the target",
           lambda ns: [_settled_at_the_closest_point(ns, by_key(ns["limit_sweep_q"], p))
                       for p in (0.1, 0.5, 1.0)]),
    Ending("s8-13", "the rest of the arm climbs back up until the end effector presses against "
                    "the top wall, just below $y = 2$ and right under the target",
           _tip_presses_under_the_target),
    Ending("s8-13", "No joint ever crosses either wall",
           lambda ns: _walls_never_crossed(ns, ns["wall_q"])),
    Ending("s8-13", "it comes close to zero at the top wall, where the end effector presses on "
                    "it, and never goes below zero",
           lambda ns: (_walls_never_crossed(ns, ns["wall_q"]), _tip_presses_under_the_target(ns))),
    Ending("s8-14", "The larger $\\eta_d$, the sooner the tip rests on the wall",
           lambda ns: [_rests_on_the_wall_once_there(ns, g) for g in (1.0, 5.0, 20.0, 100.0)]),
    Ending("s8-14", "Up to $\\tau\\eta_d = 1$ ($\\eta_d = 100$) no joint crosses either wall",
           lambda ns: [_walls_never_crossed(ns, ns["wall_sweep_q"][g][::3])
                       for g in (0.5, 1.0, 5.0, 20.0, 100.0)]),
    Ending("s8-14", "Both then rest on the wall",
           lambda ns: [_overshoots_then_rests(ns, g) for g in (150.0, 190.0)]),
    Ending("s8-17", "nothing stops the arm going straight through $y = 2$ to the target",
           _free_run_through_the_wall),
    Ending("s8-22", "The QP stays feasible in every run", _flipped_runs_feasible_and_apart),
    Ending("s8-22", "end at 4 s in different places", _flipped_runs_feasible_and_apart),
    Ending("s8-22", "feasible rows that no longer keep the robot out", _flipped_rows_let_the_robot_out),
    Ending("ex9-solution", "stops that", _third_wall_keeps_the_arm_off_it),
    Ending("s8-31", "The tip travels to the target and reaches it", _shaft_kept_in_the_sphere),
    Ending("s8-31", "the shaft keeps passing through the entry sphere", _shaft_kept_in_the_sphere),
    Ending("s8-31", "approaches it ever more slowly, as the vector-field inequality prescribes, "
                    "and never exceeds it", _shaft_approaches_ever_more_slowly),
    Ending("s8-32", "the tip still reaches the target", _free_shaft_about_a_metre_away),
    Ending("s8-32", "ends about a metre from the incision point", _free_shaft_about_a_metre_away),
]

#: The prose cells that describe how the lesson's runs go.
RUN_PROSE = ("s4-08", "s5-13", "s5-15", "s5-17", "s5-19", "s5-22", "s8-13", "s8-14", "s8-15",
             "s8-17", "s8-22", "s8-27", "s8-31", "s8-32", "ex9-solution")

#: Words of an ending's kind in RUN_PROSE that are not about how a run ends.
NOT_ENDINGS = {
    ("s5-17", "only the stretched arm reaches it"): "geometry: which configuration reaches 7j",
    ("s5-17", "The damping that keeps the command bounded"): "what damping does to a command",
    ("s5-19", "The gap is no longer guaranteed to stay positive"): "the discrete-time argument",
    ("s5-22", "the time stays where it is"): "what the replay's slider does",
    ("s8-13", "It reaches towards a target"): "where the target is",
    ("s8-14", "the time stays where it is"): "what the replay's slider does",
    ("s8-22", "their rows keep demanding a speed"): "why the speeds jump (the jump is a quote)",
    ("s8-22", "itself ends with the tip at"): "a quote set by round-off (QUOTES, sensitive)",
    ("s5-17", "(to 0.1525 at the end)"): "the singular value at the run's last sample (QUOTES)",
}

#: Decimal numbers of the prose that a cell prints but that no run makes.
NOT_FROM_A_RUN = {
    ("s5-09", "0.3927"): "pi/8, the limits (s5-06 prints them)",
    ("s5-19", "1.9"): "tau eta_JL of the sweep, a parameter (s5-20 prints it)",
    ("s5-22", "1.9"): "tau eta_JL of the sweep, a parameter (s5-20 prints it)",
    ("s7-20", "6.1"): "the cube root of the machine epsilon (s7-22 prints it)",
}
