"""The homework's rubric: how a motion is measured, as pure functions of a
joint trajectory.

The grader (``grade.py``) calls these on the joint positions it received and
judges the result against the numbers of
``notebooks/solutions/homework_tolerances.py``; the solutions page and
``tests/homework`` call the same functions, so that "smooth" means one thing
everywhere. Nothing here knows the reference's parameters, and nothing but
numpy is imported: the module can be handed to students as it is.

A trajectory is ``q``, an (N + 1, n) array of joint positions sampled every
``tau`` seconds; ``segment_ends[s]`` is the sample at which segment s ends
(the state after its last step, before the next target takes over).
"""
import numpy as np


def joint_velocities(q, tau):
    """The joint velocities actually applied, (N, n) [rad/s]: ``u[k]`` moved
    the robot from sample k to k + 1, whatever the submission says it sent."""
    return np.diff(np.asarray(q, dtype=float), axis=0) / tau


def velocity_steps(u, segment_ends):
    """The change of the joint velocities from one step to the next, the
    largest over the joints, (N - 1,) [rad/s], with the steps where a new
    target takes over set to zero.

    At a target switch the set-point jumps, and so must the control signal,
    whatever the gains: that step says nothing about smoothness. Everywhere
    else a smooth controller changes u little per step; one slammed against
    a constraint (a VFI gain near 1/tau) or chattering changes it a lot.
    """
    steps = np.abs(np.diff(np.asarray(u, dtype=float), axis=0)).max(axis=1)
    # steps[k] is u[k + 1] - u[k]; u[end] is the first command of a new target.
    switches = np.asarray(segment_ends)[:-1] - 1
    steps[switches] = 0.0
    return steps


def largest_velocity_step(u, segment_ends):
    """The largest entry of :func:`velocity_steps` [rad/s]."""
    return float(velocity_steps(u, segment_ends).max())


def judge_smooth(q, tau, segment_ends, limit):
    """Whether the motion ``q`` is smooth: no joint velocity changes by more
    than ``limit`` [rad/s] in one step, target switches left out.

    :returns: (passed, largest step [rad/s], time of the largest step [s],
        peak joint speed [rad/s]); the peak is reported, not judged: a fast
        but steady motion is not penalized.
    """
    u = joint_velocities(q, tau)
    steps = velocity_steps(u, segment_ends)
    k = int(np.argmax(steps))
    step = float(steps[k])
    # steps[k] compares u[k] and u[k + 1]; the new command starts at sample k + 1.
    return step <= limit, step, tau * (k + 1), float(np.abs(u).max())
