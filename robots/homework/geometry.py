"""The homework restated, and the grader's own kinematics.

Everything here comes from the homework's statement (the lesson's section 9),
independently of the reference solution's constants and of DQ Robotics:
plain numpy DH products, the tip's translation Jacobian column by column,
and the two kinds of VFI row the homework asks for (and, for the grader's
messages, the rows of two natural mistakes: for the flange, along another
axis). The grader judges a submission with these and nothing it reports
about itself; none of it is handed to students.
Lengths in metres, angles in radians.
"""
from dataclasses import dataclass
from math import cos, pi, sin

import numpy as np

#: Standard DH rows of the VS050: theta offset, d, a, alpha.
DH_TABLE = [(-pi, 0.345, 0.0, pi / 2), (pi / 2, 0.0, 0.25, 0.0),
            (-pi / 2, 0.0, 0.01, -pi / 2), (0.0, 0.255, 0.0, pi / 2),
            (pi, 0.0, 0.0, pi / 2), (0.0, 0.07, 0.0, 0.0)]
SHAFT_LENGTH = 0.20
INITIAL_Q = np.array([0.0, pi / 3, pi / 3, 0.0, pi / 3, 0.0])
TAU = 0.01
STEPS_PER_TARGET = 400                  # 4 s at tau = 0.01 s
SEGMENT_ENDS = STEPS_PER_TARGET * np.arange(1, 5)
SAMPLES = 4 * STEPS_PER_TARGET + 1
CUBE_CENTRE = np.array([0.45, 0.0, 0.08])
CUBE_HALF_SIDE = 0.025
PLANE_TARGETS = np.array([[0.60, 0, 0.08], [0.20, 0, 0.15],
                          [0.45, 0, 0.08], [0.45, 0, 0.0]])
SPHERE_CENTRE = np.array([0.45, 0.0, 0.2])
SPHERE_RADIUS = 0.005
SPHERE_TARGETS = np.array([[0.45, 0, 0.03], [0.48, 0, 0.03],
                           [0.41, 0, 0.03], [0.40, 0, 0.01]])
#: The faces of a cube in the order of the signed distances below.
CUBE_FACE_NAMES = ["x min", "x max", "y min", "y max", "z min", "z max"]


def dh_transform(theta, d, a, alpha):
    """Standard DH: Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha); for an
    array of N angles theta, N transforms (4, 4, N)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    zero, one = np.zeros_like(ct), np.ones_like(ct)
    return np.array([[ct, -st * ca, st * sa, a * ct],
                     [st, ct * ca, -ct * sa, a * st],
                     [zero, sa * one, ca * one, d * one],
                     [zero, zero, zero, one]])


def joint_frames(q):
    """The six joint frames (4x4) at ``q``; the last is the flange."""
    return list(joint_frames_at(q)[0])


def joint_frames_at(q_samples):
    """The six joint frames at each of N samples, (N, 6, 4, 4): the DH
    products for all samples at once (a grading asks for some 35,000)."""
    q = np.asarray(q_samples, dtype=float).reshape(-1, len(DH_TABLE))
    pose = np.broadcast_to(np.eye(4), (len(q), 4, 4))
    frames = []
    for (offset, d, a, alpha), angle in zip(DH_TABLE, q.T):
        pose = pose @ np.moveaxis(dh_transform(offset + angle, d, a, alpha), -1, 0)
        frames.append(pose)
    return np.stack(frames, axis=1)


def tip_pose(q):
    """4x4 pose of the shaft's tip: the flange, then 0.2 m along its z axis."""
    return tip_state(q).pose


def shaft(q_samples):
    """(flange, tip, shaft direction) positions at each sample, (N, 3) each."""
    flanges = joint_frames_at(q_samples)[:, -1]
    direction = flanges[:, :3, 2]
    flange = flanges[:, :3, 3]
    return flange, flange + SHAFT_LENGTH * direction, direction


_ALPHAS = [(cos(alpha), sin(alpha)) for _, _, _, alpha in DH_TABLE]


@dataclass(frozen=True)
class TipState:
    """The VS050 at one configuration: what a step of the grader's loop needs."""

    frames: np.ndarray      #: (7, 4, 4): the base, then each joint's frame
    pose: np.ndarray        #: (4, 4) the shaft's tip
    tip: np.ndarray         #: (3,) its position
    direction: np.ndarray   #: (3,) the shaft's direction, the flange's z axis
    jacobian: np.ndarray    #: (3, 6) the tip's translation Jacobian
    axes: np.ndarray        #: (3, 6) the joint axes (the angular velocity per joint rate)


def tip_state(q):
    """The :class:`TipState` at one ``q``: the DH products one joint at a time.

    ``jacobian``'s column i is the joint axis z_{i-1} crossed with the arm
    from that axis to the tip.
    """
    frames = np.empty((7, 4, 4))
    frames[0] = pose = np.eye(4)
    for joint, ((offset, d, a, _), (ca, sa), angle) in enumerate(zip(DH_TABLE, _ALPHAS, q)):
        ct, st = cos(offset + angle), sin(offset + angle)
        pose = pose @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                                [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]])
        frames[joint + 1] = pose
    direction = pose[:3, 2]
    tip = pose[:3, 3] + SHAFT_LENGTH * direction
    tip_pose = pose.copy()
    tip_pose[:3, 3] = tip
    axes = frames[:-1, :3, 2].T
    jacobian = np.cross(axes.T, tip - frames[:-1, :3, 3]).T
    return TipState(frames, tip_pose, tip, direction, jacobian, axes)


def tip_jacobians(q):
    """(tip, direction, J_t, axes) at ``q`` (see :class:`TipState`)."""
    state = tip_state(q)
    return state.tip, state.direction, state.jacobian, state.axes


def plane_rows(q, planes, vfi_gain, at_flange=False, state=None):
    """The point-to-plane VFIs of the tip: one row ``-J_d qdot <= eta_d d`` per
    plane ``(normal, offset)``, d = <tip, normal> - offset. Returns (W, w).
    ``at_flange``: the same rows for the flange (the shaft forgotten), a
    mistake the grader names. ``state``: :func:`tip_state` at q, if known."""
    state = state or tip_state(q)
    tip, jacobian = state.tip, state.jacobian
    if at_flange:
        tip = tip - SHAFT_LENGTH * state.direction
        jacobian = jacobian - SHAFT_LENGTH * np.cross(state.axes.T, state.direction).T
    normals = np.array([n for n, _ in planes], dtype=float)
    offsets = np.array([offset for _, offset in planes], dtype=float)
    return -(normals @ jacobian), vfi_gain * (normals @ tip - offsets)


def sphere_row(q, centre, radius, vfi_gain, axis=2, state=None):
    """The line-to-point VFI of the shaft's line: ``J_D qdot <= eta_d (r^2 - D)``,
    D the squared distance from ``centre`` to the line. Returns (W, w), 1 row.
    ``axis``: the tip frame's axis the line runs along (2, z: the shaft; 0,
    x: the lesson's planar shaft, a mistake the grader names). ``state``:
    :func:`tip_state` at q, if known."""
    state = state or tip_state(q)
    direction = state.frames[-1][:3, axis]
    offset = np.asarray(centre) - state.tip
    v = np.cross(offset, direction)                     # |v| is the distance
    # dv/dq_i = -(dt/dq_i) x l + (p - t) x (z_i x l)
    turning = np.cross(state.axes.T, direction)         # dl/dq_i, (6, 3)
    dv = -np.cross(state.jacobian.T, direction) + np.cross(offset, turning)
    J_D = 2.0 * dv @ v
    return J_D[None, :], np.array([vfi_gain * (radius ** 2 - v @ v)])


def cube_faces(centre, half_side):
    """The six faces of an axis-aligned cube as (name, normal, offset), the
    normals pointing in: the tip is inside when every <t, n> - offset >= 0."""
    faces = []
    for axis, name in enumerate("xyz"):
        for sign, side in ((1.0, "min"), (-1.0, "max")):
            normal = sign * np.eye(3)[axis]
            point = np.asarray(centre) - half_side * normal
            faces.append((f"{name} {side}", normal, float(normal @ point)))
    return faces
