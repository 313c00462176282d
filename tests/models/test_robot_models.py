"""The robot models against forward kinematics computed independently here,
with plain homogeneous DH matrices, at many random configurations."""
from math import pi

import numpy as np
import pytest
from dqrobotics import DQ, rotation, translation, vec4
from dqrobotics.robot_modeling import DQ_SerialManipulatorDH

from robots import SevenDofPlanarRobotDH, VS050RobotDH
from robots.replay import rotation_matrix

# Each row: theta offset, d, a, alpha (standard DH), written out from the
# lesson's specification, not read from the package.
SEVEN_DOF_DH = [(0.0, 0.0, 1.0, 0.0)] * 7
VS050_DH = [
    (-pi, 0.345, 0.0, pi / 2),
    (pi / 2, 0.0, 0.25, 0.0),
    (-pi / 2, 0.0, 0.01, -pi / 2),
    (0.0, 0.255, 0.0, pi / 2),
    (pi, 0.0, 0.0, pi / 2),
    (0.0, 0.07, 0.0, 0.0),
]
VS050_SHAFT = 0.20


def dh_transform(theta, d, a, alpha):
    """Standard DH: Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0.0, sa, ca, d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def numpy_fkm(table, q, tool=np.eye(4)):
    pose = np.eye(4)
    for (offset, d, a, alpha), qi in zip(table, q):
        pose = pose @ dh_transform(offset + qi, d, a, alpha)
    return pose @ tool


def as_matrix(x):
    """Homogeneous matrix of a unit dual quaternion pose."""
    pose = np.eye(4)
    pose[:3, :3] = rotation_matrix(x)
    pose[:3, 3] = vec4(translation(x))[1:]
    return pose


def random_configurations(n, count=200, seed=8):
    return np.random.default_rng(seed).uniform(-pi, pi, size=(count, n))


def test_rotation_matrix_matches_a_quaternion_rotating_a_vector():
    # The helper the comparison relies on, checked on its own.
    rng = np.random.default_rng(1)
    for _ in range(20):
        r = rng.normal(size=4)
        r = DQ(r / np.linalg.norm(r))
        v = rng.normal(size=3)
        rotated = vec4(r * DQ(np.r_[0.0, v]) * r.conj())[1:]
        np.testing.assert_allclose(rotation_matrix(r) @ v, rotated, atol=1e-12)


@pytest.mark.parametrize("model, table, tool", [
    (SevenDofPlanarRobotDH, SEVEN_DOF_DH, np.eye(4)),
    (VS050RobotDH, VS050_DH, dh_transform(0.0, VS050_SHAFT, 0.0, 0.0)),
])
def test_forward_kinematics_matches_independent_dh(model, table, tool):
    robot = model.kinematics()
    assert isinstance(robot, DQ_SerialManipulatorDH)
    assert robot.get_dim_configuration_space() == len(table)
    for q in random_configurations(len(table)):
        expected = numpy_fkm(table, q, tool)
        actual = as_matrix(robot.fkm(q))
        np.testing.assert_allclose(actual[:3, 3], expected[:3, 3], atol=1e-9)  # position
        np.testing.assert_allclose(actual[:3, :3], expected[:3, :3], atol=1e-9)  # orientation


@pytest.mark.parametrize("model, table", [
    (SevenDofPlanarRobotDH, SEVEN_DOF_DH), (VS050RobotDH, VS050_DH)])
def test_intermediate_joint_frames_match(model, table):
    robot = model.kinematics()
    n = len(table)
    for q in random_configurations(n, count=20):
        for i in range(n):
            expected = numpy_fkm(table[: i + 1], q[: i + 1])
            # fkm(q, n-1) includes the effector; raw_fkm never does.
            np.testing.assert_allclose(as_matrix(robot.raw_fkm(q, i)), expected, atol=1e-9)
            if i < n - 1:
                np.testing.assert_allclose(as_matrix(robot.fkm(q, i)), expected, atol=1e-9)


def test_planar_robot_moves_in_the_xy_plane_and_starts_stretched_along_x():
    robot = SevenDofPlanarRobotDH.kinematics()
    np.testing.assert_allclose(vec4(translation(robot.fkm(np.zeros(7)))), [0, 7, 0, 0], atol=1e-12)
    for q in random_configurations(7, count=20):
        assert abs(vec4(translation(robot.fkm(q)))[3]) < 1e-12
        np.testing.assert_allclose(abs(vec4(rotation(robot.fkm(q)))[[1, 2]]), 0, atol=1e-12)


def test_vs050_shaft_is_set_in_kinematics_along_the_flange_z_axis():
    robot = VS050RobotDH.kinematics()
    q = VS050RobotDH.INITIAL_Q
    flange = as_matrix(robot.raw_fkm(q, 5))
    tip = as_matrix(robot.fkm(q))
    np.testing.assert_allclose(tip[:3, 3], flange[:3, 3] + VS050_SHAFT * flange[:3, 2], atol=1e-12)
    np.testing.assert_allclose(VS050RobotDH.INITIAL_Q, [0, pi / 3, pi / 3, 0, pi / 3, 0])


def test_kinematics_returns_independent_objects():
    from dqrobotics import E_, i_
    a, b = SevenDofPlanarRobotDH.kinematics(), SevenDofPlanarRobotDH.kinematics()
    a.set_effector(1 + 0.5 * E_ * 2 * i_)
    np.testing.assert_allclose(vec4(translation(b.fkm(np.zeros(7)))), [0, 7, 0, 0], atol=1e-12)


@pytest.mark.parametrize("model", [SevenDofPlanarRobotDH, VS050RobotDH])
def test_docstrings_document_the_model(model):
    assert "DH" in model.__doc__ and model.kinematics.__doc__


def test_the_graders_shaft_for_many_samples_is_the_vs050s_tool():
    """The grader's own kinematics (robots/homework/geometry.py), computed
    for all samples at once, against DQ Robotics' VS050 with its shaft."""
    from robots.homework import geometry as hw

    robot = VS050RobotDH.kinematics()
    q = np.array(random_configurations(6, count=50))
    flange, tip, direction = hw.shaft(q)
    assert flange.shape == tip.shape == direction.shape == (50, 3)
    frames = hw.joint_frames_at(q)
    for k, qk in enumerate(q):
        pose = as_matrix(robot.fkm(qk))
        np.testing.assert_allclose(tip[k], pose[:3, 3], atol=1e-9)
        np.testing.assert_allclose(direction[k], pose[:3, 2], atol=1e-9)
        np.testing.assert_allclose(flange[k], as_matrix(robot.raw_fkm(qk, 5))[:3, 3], atol=1e-9)
        for i in range(6):
            np.testing.assert_allclose(frames[k, i], as_matrix(robot.raw_fkm(qk, i)), atol=1e-9)
