"""Dual-quaternion arithmetic in plain numpy: a pose given as the 8
coefficients of a unit dual quaternion (as ``vec8`` gives them) and its
Jacobian, turned into what can be compared with a 4x4 matrix.

Nothing here knows the VS050 or the homework's rows; the students'
self-check carries this module as it is. The sign of a unit dual quaternion
does not matter to any of these (x and -x are the same pose).
"""
import numpy as np


def pose_matrix(v):
    """4x4 matrix of a unit dual quaternion given as its 8 coefficients."""
    w, x, y, z = v[:4]
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    # translation t = 2 d r*, as a quaternion product (its vector part)
    r_conj = np.array([w, -x, -y, -z])
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = 2 * quaternion_product(v[4:], r_conj)[1:]
    return pose


def quaternion_product(a, b):
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return np.array([a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
                     a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
                     a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
                     a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0])


def product_matrix(a, left=True):
    """The 4x4 matrix of the quaternion product by ``a``: ``a b`` (left) or
    ``b a`` (not left) is that matrix times ``b`` (for a whole Jacobian at once)."""
    w, x, y, z = a
    if left:
        return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])
    return np.array([[w, -x, -y, -z], [x, w, z, -y], [y, -z, w, x], [z, y, -x, w]])


CONJUGATE = np.diag([1.0, -1.0, -1.0, -1.0])


def pose_difference(v, expected):
    """Largest difference between a pose (8 coefficients) and a 4x4 matrix."""
    return float(np.abs(pose_matrix(v)[:3] - expected[:3]).max())


def rotation_rates(x, J):
    """The angular velocity per joint rate (3x6) of a pose given as a unit
    dual quaternion's 8 coefficients ``x`` and its Jacobian ``J`` (8x6):
    omega = 2 vec(r_dot r*), r the rotation (the sign of x does not matter)."""
    return 2.0 * (product_matrix(CONJUGATE @ x[:4], left=False) @ J[:4])[1:]


def translation_and_jacobian(x, J):
    """The translation t = 2 D(x) P(x)* of a pose (8 coefficients) and its
    Jacobian (3x6) from the pose's Jacobian J (8x6): DQ_Kinematics'
    translation_jacobian, in plain numpy (the sign of x does not matter)."""
    primary, dual = x[:4], x[4:]
    t = 2.0 * quaternion_product(dual, CONJUGATE @ primary)[1:]
    Jt = 2.0 * (product_matrix(CONJUGATE @ primary, left=False) @ J[4:]
                + product_matrix(dual) @ CONJUGATE @ J[:4])
    return t, Jt[1:]


def kinematics_problem(x, J, pose, jacobian, axes, tolerance):
    """Why the pose ``x`` (8) and pose Jacobian ``J`` (8x6) of a model are
    not the expected ``pose`` (4x4), tip translation Jacobian ``jacobian``
    (3x6) and joint axes ``axes`` (3x6, the angular velocity per joint
    rate), to ``tolerance``; or None."""
    error = pose_difference(x, pose)
    if not error <= tolerance:
        return f"fkm(q) is off the VS050's tip pose by {error:.3g} (allowed {tolerance:g})"
    error = float(np.abs(translation_and_jacobian(x, J)[1] - jacobian).max())
    if not error <= tolerance:
        return (f"pose_jacobian(q) is off: the tip's translation Jacobian it gives differs "
                f"from the VS050's by {error:.3g} m/rad (allowed {tolerance:g})")
    error = float(np.abs(rotation_rates(x, J) - axes).max())
    if not error <= tolerance:
        return (f"pose_jacobian(q) is off: the rotation it gives turns about other axes "
                f"than the VS050's joints (off by {error:.3g} rad/rad, allowed {tolerance:g})")
    return None


def frames_problem(reason, poses, frames, expected, tolerance):
    """Why a model's poses are off, from its joint frames: ``reason`` followed
    by the first joint whose frame disagrees (check that row of the DH
    table), or that the shaft (the effector) is missing or wrong.

    :param poses: (N, 8) the model's tip poses; ``frames``: (N, 6, 8) its
        joint frames; ``expected``: (N, 6) lists of the expected 4x4 frames.
    """
    for joint in range(frames.shape[1]):
        error = max(pose_difference(v[joint], frames_q[joint])
                    for v, frames_q in zip(frames, expected))
        if not error <= tolerance:
            return (f"{reason}: joint {joint + 1}'s frame (raw_fkm(q, {joint})) is off by up "
                    f"to {error:.3g}, the frames before it agree: check row {joint + 1} of "
                    f"the DH table")
    flange_error = max(pose_difference(v, frames_q[-1]) for v, frames_q in zip(poses, expected))
    if flange_error <= tolerance:
        return (f"{reason}: the joints agree but fkm(q) is the flange: the 20 cm shaft "
                f"(the effector) is missing")
    return (f"{reason}: the joints agree, so the effector is not 0.2 m along the last "
            f"joint's z axis")
