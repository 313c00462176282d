"""Which claims of the chapter "Going further" come from which run, for the
tests that step into their neighbourhood (test_going_further_claims.py).

Three registries, each checked against the notebook so that it cannot go
stale: a start that is renamed, a claim that is reworded or a sensitive
number whose prose no longer says so fails the test that reads it.

STARTS
    The line of each run's start, q(0), in the cell that sets it. The
    perturbed test runs the chapter again with every start moved by about
    1e-9 rad and compares everything its cells print with the committed
    outputs, digit for digit.
SENSITIVE
    The printed numbers that such a change does move (set by round-off), with
    the words of the prose that say so. The test checks both: that the
    number does move, and that the prose says it.
ENDINGS
    Every claim of the prose about how a run ends ("stops", "settles",
    "keeps", "never", "ends at"), in its own words, with the test that
    re-checks it on a run three times as long (or until settled). REPORTS
    lists the cells that report runs: every sentence there with such a word
    is one of ENDINGS, or is in NOT_ENDINGS with the reason it is not a
    claim about how a run ends.
"""

#: cell id -> the line that sets a run's start there.
STARTS = {
    "gf-ball-frames": "ball_q0 = 0.01 * np.ones(n)",
    "gf-moving-wall": "wall_q0 = 0.01 * np.ones(n)",
    "gf-conflict-setup": "conflict_q0 = (pi / 16) * np.ones(n)",
    "gf-sampled-setup": "vs050_q0 = VS050RobotDH.INITIAL_Q",
}

#: (code cell id, the number as printed) -> (prose cell id, the words that
#: call it sensitive).
SENSITIVE = {
    ("gf-sampled-runs", "6.1e-05"): ("gf-md-4-what", "is set by round-off"),
}

#: name -> (prose cell id, the claim's own words). Each name is a test,
#: test_going_further_claims.py::test_<name>, on a run three times as long.
ENDINGS = {
    "frames_stay_out_and_the_tip_reaches_the_target": (
        "gf-md-1-jacobian",
        "Every joint frame stays outside the ball, never nearer to its centre than 0.4995 m, "
        "and the tip reaches the target."),
    "no_link_enters_the_ball": ("gf-md-1-what", "No link enters the ball"),
    "the_link_run_never_reaches_the_target": (
        "gf-md-1-what", "running longer does not bring it there"),
    "a_link_comes_ever_nearer_and_never_enters": (
        "gf-md-1-what", "run longer, a link comes ever nearer to the ball's surface and never "
                        "enters it"),
    "without_the_residual_a_frame_stays_behind": (
        "gf-md-2-what", "a joint frame is behind the wall from $t = 2.19$ s on"),
    "with_the_residual_no_frame_is_ever_behind": (
        "gf-md-2-what", "its nearest joint frame is never behind the wall"),
    "slack_on_the_collision_rows_never_stops": (
        "gf-md-3-wrong", "(a) never stops, and that is its failure"),
    "the_layered_run_stops_with_its_frames_in_front": (
        "gf-md-3-wrong", "The loop detects it and stops the robot, with its nearest frame still "
                         "0.8596 m from the wall"),
    "the_wall_reaches_the_stopped_arms": (
        "gf-md-3-wrong", "This wall reaches the stopped arm of (b) at $t = 3.35$ s, and that of "
                         "(c) at $t = 3.26$ s."),
    "slack_on_the_joint_limits_keeps_the_margin_only_for_a_while": (
        "gf-md-3-must-stay-hard", "In its 4 s the QP of (d) keeps the margin, its nearest frame "
                                  "never nearer to the wall than 0.7929 m"),
    "slack_on_the_joint_limits_loses_the_margin_later": (
        "gf-md-3-must-stay-hard", "(Run longer, it cannot even do that: once the wall nears the "
                                  "base, no bending of the arm keeps the margin, and the frames go "
                                  "behind the wall.)"),
    "rho_10_ends_on_the_wall": (
        "gf-md-3-rho-what", "go on to the wall, 0.0000 m from it at 15 s"),
    "rho_1000_settles_inside_the_margin": (
        "gf-md-3-rho-what", "settle 0.4554 m from the wall, inside it"),
    "l1_settles_on_the_margin_without_slack": (
        "gf-md-3-rho-what", "uses no slack at any of the 1500 steps and settles on the margin "
                            "itself, 0.5000 m from the wall"),
    "the_first_order_vfi_stays_outside_and_nearly_settled": (
        "gf-md-4-what", "It has nearly settled, still creeping up with the tip's speed (by less "
                        "than 2 % more in a run three times as long)."),
    "the_exact_form_is_within_2_percent": (
        "gf-md-4-what", "the exact form gives 12.41 mm, within 2 % of the measured excursion"),
    "the_look_ahead_keeps_every_sample_inside": (
        "gf-md-4-what", "The look-ahead keeps every sample inside, in all 10 s."),
    "the_long_step_look_ahead_never_leaves": (
        "gf-md-4-long-what", "the look-ahead shortened 124 of its 125 steps and never left it"),
    "the_softening_scene_has_a_safe_motion": (
        "gf14-statement", "since a motion with none of these exists"),
    "every_row_hard_stops_before_the_wall_does": (
        "gf14-solution", "the wall stops where the curled arm could keep its margin, but before "
                         "it stops the margin rows ask the frames to move away faster than the "
                         "joint limits let the arm curl"),
    "no_margin_ends_on_the_wall": (
        "gf14-solution", "once the wall stands still the frames press on it"),
}

#: The cells that report runs: each sentence there with a word of
#: ENDING_WORDS is one of ENDINGS or in NOT_ENDINGS.
REPORTS = ("gf-md-1-jacobian", "gf-md-1-what", "gf-md-2-what", "gf-md-3-wrong",
           "gf-md-3-must-stay-hard", "gf-md-3-rho-what", "gf-md-4-what", "gf-md-4-long-what",
           "gf14-statement", "gf14-solution")
ENDING_WORDS = r"\b(stops?|stopped|stopping|settles?|settled|keeps?|kept|never|ends?|ended)\b"

#: (cell id, words of the sentence) -> why it is not a claim about how a run
#: ends (or where the claim it makes is checked instead).
NOT_ENDINGS = {
    ("gf-md-1-jacobian", "the frames at the two ends of link 3 straddle it"):
        "the ends of a link, not of a run",
    ("gf-md-1-jacobian", "The first term is zero in every case"):
        "the end of a segment (s0 beyond it), in the derivation",
    ("gf-md-1-jacobian", "of the two ends (padded to $n$ columns"):
        "the ends of a link, in the derivation",
    ("gf-md-1-jacobian", "In the three cases it is a Jacobian you know"):
        "the ends of a link, in the derivation",
    ("gf-md-4-long-what", "Shortening the step cannot fail to end"):
        "the end of the look-ahead's search at one step (alpha = 0 is tried last), not of a "
        "run: test_the_look_ahead_ends_at_every_step_with_a_long_tau in tests/going_further",
    ("gf-md-1-jacobian", "The VFIs did nothing wrong; they keep points out"):
        "what a VFI does, not how a run ends",
    ("gf-md-1-what", "A VFI forbids; it does not plan a way around"):
        "what a VFI is; the run's end is the_link_run_never_reaches_the_target",
    ("gf-md-2-what", "at 4 s, as the wall stops, the deepest is 0.4193 m"):
        "the scene (the wall stops at 4 s), and a number at 4 s: the perturbed test",
    ("gf-md-3-wrong", "the slack is first used at $t = 1.99$ s, where (c) stopped"):
        "an event within the run (c) (its stop: test_the_hard_constraints_become_infeasible_"
        "while_the_wall_is_far in tests/going_further)",
    ("gf-md-3-wrong", "It let the margin give way while that could be given up, and stopped "
                      "before any hard row was broken"):
        "the stops of (b) and (c), checked with the_layered_run_stops_with_its_frames_in_front "
        "and in tests/going_further",
    ("gf-md-3-wrong", "A stop is not safety against a wall that never stops."):
        "the heading of the_wall_reaches_the_stopped_arms",
    ("gf-md-3-wrong", "within its limits the arm cannot pull frame 3 back"):
        "geometry within the joint limits, no run: test_within_the_limits_frame_three_cannot_"
        "keep_the_margin in tests/going_further",
    ("gf-md-3-wrong", "What a controller owes is to keep its hard rows"):
        "advice, not a run",
    ("gf-md-3-must-stay-hard", "Relax a constraint only when breaking it a little costs a little"):
        "advice, not a run",
    ("gf-md-3-must-stay-hard", "Keep it hard when breaking it is impossible"):
        "advice, not a run",
    ("gf-md-3-must-stay-hard", "And a slack never reconciles two hard constraints"):
        "a property of the QP (no solution of the hard rows, none with slack)",
    ("gf-md-3-must-stay-hard", "the relaxation goes on the performance objective, never on"):
        "a statement about control barrier functions, cited",
    ("gf-md-3-rho-what", "With $\\rho = 1000$ the margin holds longer, but not to the end"):
        "the lead of rho_1000_settles_inside_the_margin, in the same sentence",
    ("gf-md-3-rho-what", "So the quadratic form gives way, at rest"):
        "advice; the stopped run it warns of is the 2-s run of the chapter before",
    ("gf-md-4-what", "**A long step.** The look-ahead ends at every step whatever $\\tau$ is."):
        "test_the_look_ahead_ends_at_every_step_with_a_long_tau in tests/going_further, up to "
        "tau = 1 s",
    ("gf14-statement", "and stops at $x = 2.6$, at $t = 5.8$ s"):
        "the scene's wall, not a run",
    ("gf14-statement", "would like the frames to keep"):
        "the scene's margin, not a run",
    ("gf14-statement", "and a protective stop if the hard rows conflict"):
        "what the check does",
    ("gf14-statement", "the margin kept where it can be"):
        "what the check judges: no_margin_ends_on_the_wall and "
        "the_softening_scene_has_a_safe_motion check it on longer runs",
    ("gf14-solution", "keeps most of its margin"):
        "the layered run's end, the_softening_scene_has_a_safe_motion",
}
