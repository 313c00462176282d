"""The homework's rubric: how a motion is judged, as pure functions of its
signals (joint positions, tip positions, distances), with the verdict in
words.

The grader (``criteria.py``) computes the signals of its own runs with its
own kinematics and calls these; the students' self-check calls the same
functions on the signals of their own runs, and the solutions page and
``tests/homework`` call them too, so that "smooth" or "reached" means one
thing everywhere. Nothing here knows the reference's parameters or how a
VFI row is computed, and nothing but numpy is imported.

A trajectory is ``q``, an (N + 1, n) array of joint positions sampled every
``tau`` seconds; ``segment_ends[s]`` is the sample at which segment s ends
(the state after its last step, before the next target takes over).
Every comparison below is written so that NaN fails it.
"""
import numpy as np


def finite_problem(values, what):
    """Why ``values`` cannot be judged (NaN, infinite, not numbers), or None."""
    try:
        values = np.asarray(values, dtype=float)
    except (TypeError, ValueError, OverflowError, RecursionError):
        return f"{what} is not an array of numbers"
    bad = ~np.isfinite(values)
    if bad.any():
        return f"{what} holds NaN or infinite values ({int(bad.sum())} of {bad.size})"
    return None


def joint_velocities(q, tau):
    """The joint velocities actually applied, (N, n) [rad/s]: ``u[k]`` moved
    the robot from sample k to k + 1, whatever the submission says it sent."""
    return np.diff(np.asarray(q, dtype=float), axis=0) / tau


def velocity_steps(u, segment_ends):
    """How much each joint velocity changes from one step to the next, (N - 1, n)
    [rad/s], with the steps where a new target takes over set to zero.

    At a target switch the set-point jumps, and so must the control signal,
    whatever the gains: that step says nothing about smoothness.
    """
    steps = np.abs(np.diff(np.asarray(u, dtype=float), axis=0))
    # steps[k] is u[k + 1] - u[k]; u[end] is the first command of a new target.
    steps[np.asarray(segment_ends)[:-1] - 1] = 0.0
    return steps


def velocity_changes(u, segment_ends, window):
    """How much a joint velocity changes within ``window`` consecutive steps,
    summed step by step (its total variation there), the largest over the
    joints: entry k covers the steps k to k + window - 1, (N - window,) [rad/s].

    A smooth controller changes u little in any short while. One that
    slams a joint against a constraint, chatters along a border or sweeps
    so fast that it must brake hard changes it a lot, in one step or over
    a few: the window sees both.
    """
    steps = velocity_steps(u, segment_ends)
    total = np.vstack([np.zeros((1, steps.shape[1])), np.cumsum(steps, axis=0)])
    return (total[window:] - total[:-window]).max(axis=1)


def judge_smooth(q, tau, segment_ends, limit, window):
    """Whether the motion ``q`` is smooth: no joint velocity changes by more
    than ``limit`` [rad/s] within any ``window`` steps, target switches left
    out.

    :returns: (passed, largest change [rad/s], time it starts [s], peak joint
        speed [rad/s]); the peak is reported, not judged.
    """
    u = joint_velocities(q, tau)
    changes = velocity_changes(u, segment_ends, window)
    k = int(np.argmax(changes))
    change = float(changes[k])
    # changes[k] starts with the change from u[k] to u[k + 1], at sample k + 1.
    return bool(change <= limit), change, tau * (k + 1), float(np.abs(u).max())


def approach_problem(tips, ends, segment_ends, end_tolerance, fraction):
    """Why the tip positions ``tips`` (one per sample) do not approach where
    each segment should end (``ends``, one per segment), or None: a segment
    approaches when it ends within ``end_tolerance`` of its point, or at most
    ``fraction`` as far from it as it started."""
    starts = np.r_[0, np.asarray(segment_ends)[:-1]]
    for segment, (start, end, point) in enumerate(zip(starts, segment_ends, ends)):
        before = float(np.linalg.norm(tips[start] - point))
        after = float(np.linalg.norm(tips[end] - point))
        if not (after <= end_tolerance or after <= fraction * before):
            return (f"the tip does not approach its targets (segment {segment + 1} starts "
                    f"{1e3 * before:.1f} mm and ends {1e3 * after:.1f} mm from where it "
                    f"should end), so nothing about its motion is judged")
    return None


def judge_end_points(tips, ends, segment_ends, tolerance, what):
    """(passed, text): each segment ends with the tip within ``tolerance`` of
    its point of ``ends``."""
    errors = np.linalg.norm(tips[np.asarray(segment_ends)] - ends, axis=1)
    text = ", ".join(f"{1e3 * e:.3f}" for e in errors)
    verdict = (f"tip to {what} at the end of segments 1-4: {text} mm "
               f"(allowed {1e3 * tolerance:g} mm)")
    late = [str(s + 1) for s, e in enumerate(errors) if not e <= tolerance]
    if len(late) == 1:
        return False, f"segment {late[0]} misses: {verdict}"
    if late:
        return False, f"segments {', '.join(late)} miss: {verdict}"
    return True, verdict


def judge_inside_cube(distances, face_names, tau, tolerance):
    """(passed, text): the signed distances to the faces (inside positive,
    one column per face) never below ``-tolerance``."""
    worst = float(distances.min())
    if worst >= -tolerance:
        return True, (f"smallest signed distance to a face {1e3 * worst:+.4f} mm "
                      f"(allowed >= -{1e3 * tolerance:g} mm)")
    sample, face = np.unravel_index(np.argmin(distances), distances.shape)
    return False, (f"the tip leaves the cube through face {face_names[face]} by up to "
                   f"{-1e3 * worst:.3f} mm (at t = {tau * sample:.2f} s; allowed "
                   f"{1e3 * tolerance:g} mm)")


def judge_through_sphere(distance, along, radius, shaft_length, tau, tolerance):
    """(passed, text): the shaft's line comes within ``radius`` of the centre
    and, once in, never passes more than ``tolerance`` beyond it, and the
    line's point nearest the centre lies on the physical shaft (``along``:
    its distance from the flange towards the tip, 0 to ``shaft_length``)."""
    inside = np.flatnonzero(distance <= radius)
    if not len(inside):
        return False, (f"the shaft's line never comes within {1e3 * radius:g} mm of p2 "
                       f"(closest {1e3 * distance.min():.3f} mm)")
    entry = int(inside[0])
    beyond = float(distance[entry:].max() - radius)
    if not beyond <= tolerance:
        at = entry + int(np.argmax(distance[entry:]))
        return False, (f"inside from t = {tau * entry:.2f} s, but the line then passes "
                       f"{1e3 * beyond:.3f} mm beyond {1e3 * radius:g} mm of p2 (at t = "
                       f"{tau * at:.2f} s; allowed {1e3 * tolerance:g} mm)")
    along = along[entry:]
    off = np.flatnonzero(~((along >= 0) & (along <= shaft_length)))
    if len(off):
        at = entry + int(off[0])
        side = "beyond the tip" if along[off[0]] > shaft_length else "behind the flange"
        return False, (f"the line stays within {1e3 * radius:g} mm of p2, but at t = "
                       f"{tau * at:.2f} s the point of it nearest p2 is {side} "
                       f"({1e3 * along[off[0]]:.1f} mm from the flange; the shaft is "
                       f"0-{1e3 * shaft_length:.0f} mm): the physical shaft is not through "
                       f"the incision")
    return True, (f"inside from t = {tau * entry:.2f} s on, largest distance after that "
                  f"{1e3 * radius:g} mm {1e3 * beyond:+.4f} mm (allowed "
                  f"+{1e3 * tolerance:g} mm); from then on the point nearest p2 stays "
                  f"{1e3 * along.min():.0f}-{1e3 * along.max():.0f} mm from the flange, "
                  f"on the shaft")


def shaft_signals(flange, tip, direction, centre):
    """(distance of the shaft's line to ``centre``, where along the shaft from
    the flange its point nearest ``centre`` is) at each sample [m], from the
    flange, the tip and the shaft's unit direction (flange to tip), (N, 3) each."""
    centre = np.asarray(centre, dtype=float)
    distance = np.linalg.norm(np.cross(centre - tip, direction), axis=1)
    along = np.einsum("ij,ij->i", centre - flange, direction)
    return distance, along


def cube_distances(tips, centre, half_side):
    """Signed distance of each tip to the faces of an axis-aligned cube, one
    column per face (x min, x max, y min, y max, z min, z max), inside positive."""
    low, high = np.asarray(centre) - half_side, np.asarray(centre) + half_side
    return np.column_stack([column for axis in range(3) for column in
                            (tips[:, axis] - low[axis], high[axis] - tips[:, axis])])


def judge_planes(names, planes, centre, half_side, tolerance):
    """(passed, text): ``planes`` (6x8, each n + E_ d as vec8 gives it) are the
    six faces of the cube, each normal pointing in."""
    if planes.ndim != 2 or len(planes) != 6 or planes.shape[1] != 8:
        return False, f"cube_planes() must give 6 planes, it gave {len(planes)}"
    why = finite_problem(planes, "cube_planes()")
    if why:
        return False, why
    faces, problems = set(), []
    for number, (plane, name) in enumerate(zip(planes, names)):
        label = f"plane {number + 1} ({name})"
        normal, offset = plane[1:4], plane[4]
        if (abs(np.linalg.norm(normal) - 1) > tolerance
                or np.abs(plane[[0, 5, 6, 7]]).max() > tolerance):
            problems.append(f"{label} is not a plane n + E_ d with a unit normal")
            continue
        inside = float(normal @ centre - offset)
        axis = int(np.argmax(np.abs(normal)))
        off = abs(abs(inside) - half_side)
        if np.abs(np.abs(normal) - np.eye(3)[axis]).max() > tolerance or off > tolerance:
            problems.append(f"{label} is not a face of the cube (the centre is "
                            f"{1e3 * inside:+.3f} mm from it, a face is at {1e3 * half_side:g} "
                            f"mm)")
            continue
        face = (axis, float(np.sign(normal[axis]) * np.sign(inside)))
        if face in faces:
            problems.append(f"{label} repeats a face")
        faces.add(face)
        if inside < 0:
            problems.append(f"{label}: its normal points out of the cube (the cube's "
                            f"centre is at {1e3 * inside:+.1f} mm from it, inside is "
                            f"positive)")
    if problems:
        return False, "; ".join(problems)
    if len(faces) != 6:
        return False, "the six planes do not cover the cube's six faces"
    return True, (f"six faces of the cube, every normal inward (the centre is "
                  f"+{1e3 * half_side:.1f} mm from each)")


