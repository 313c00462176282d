"""The replay helper, one run: its data (frames, poses, scene, size), its HTML,
clear errors. The data is decoded here as the table in robots/replay.py's
docstring says (16-bit codes, offset + step * code), not with the helper's code."""
import base64
import json
import re
import zlib

import numpy as np
import pytest
from dqrobotics import E_, i_, j_, k_, translation, vec4

from robots import SevenDofPlanarRobotDH, VS050RobotDH
from robots.replay import (MAX_DATA_BYTES, Box, Plane, Segment, Sphere, Target, frame_poses,
                           library_source, packed_library, replay_robot, rotation_matrix)

TAU = 0.01


def trajectory(robot, samples=401, seed=0):
    """A smooth joint trajectory sampled every TAU."""
    n = robot.get_dim_configuration_space()
    times = TAU * np.arange(samples)
    rates = np.random.default_rng(seed).uniform(-0.3, 0.3, size=n)
    return times, np.outer(times, rates)


def codes(text):
    """The table's "packed": base64 of zlib-deflated little-endian uint16 codes."""
    return np.frombuffer(zlib.decompress(base64.b64decode(text)), dtype="<u2").astype(float)


def poses_of(replay, run=0):
    """(frames, poses, 7): x, y, z, qw, qx, qy, qz, decoded."""
    data, encoding = replay.data, replay.data["encoding"]
    rows = codes(data["runs"][run]["poses"]).reshape(data["frames"], data["pose_count"], 7)
    rows[..., :3] = encoding["position_offset"] + np.multiply(encoding["position_step"], rows[..., :3])
    rows[..., 3:] = encoding["rotation_offset"] + encoding["rotation_step"] * rows[..., 3:]
    return rows


def path_of(replay, run=0):
    encoding = replay.data["encoding"]
    points = codes(replay.data["runs"][run]["path"]).reshape(-1, 3)
    return encoding["position_offset"] + np.multiply(encoding["position_step"], points)


def payload(html):
    text = re.search(r'<script type="application/json" class="dq8-replay-data">(.*?)</script>',
                     html, re.S)[1]
    return json.loads(text)


def test_frames_are_every_stride_th_sample_and_play_in_real_time():
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot)
    replay = replay_robot(robot, times, q, frame_period=0.04)
    assert replay.frame_count == 101            # t = 0, 0.04, ..., 4.00
    assert replay.interval_ms == pytest.approx(40.0)
    assert replay.simulated_duration == pytest.approx(4.0)
    # Frame k is shown k * interval after Play, and shows simulated time k * interval.
    assert (replay.frame_count - 1) * replay.interval_ms / 1000 == pytest.approx(4.0)
    assert 'data-frames="101"' in replay.html
    assert 'data-interval-ms="40"' in replay.html
    assert 'data-duration-s="4"' in replay.html
    assert payload(replay.html) == replay.data
    assert replay._repr_html_() == replay.html
    assert repr(replay) == "RobotReplay(101 frames, 40 ms apart, 4.00 s simulated)"


@pytest.mark.parametrize("model, effector", [
    (SevenDofPlanarRobotDH, None), (SevenDofPlanarRobotDH, 1 + 0.5 * E_ * (2 * i_)),
    (VS050RobotDH, None)])
def test_poses_are_the_robots_frames_at_the_shown_samples(model, effector):
    robot = model.kinematics()
    if effector is not None:
        robot.set_effector(effector)
    n = robot.get_dim_configuration_space()
    times, q = trajectory(robot, samples=41, seed=4)
    replay = replay_robot(robot, times, q, frame_period=0.05)
    poses = poses_of(replay)
    assert poses.shape == (9, n + 2, 7)
    # Half a 16-bit step on each axis; a quaternion component to 1/65535.
    position_error = np.linalg.norm(np.array(replay.data["encoding"]["position_step"]) / 2)
    assert position_error < 1e-3
    # Joint i + 1 turns about the z axis of pose i (the reference frame for joint 1).
    assert replay.data["joint_poses"] == list(range(n))
    for frame, k in enumerate(range(0, 41, 5)):
        expected = frame_poses(robot, q[k])
        # reference, the n joint frames, the effector; the last is fkm(q)
        np.testing.assert_allclose(vec4(expected[-1]), vec4(robot.fkm(q[k])), atol=1e-12)
        for i in range(n - 1):
            np.testing.assert_allclose(vec4(expected[i + 1]), vec4(robot.fkm(q[k], i)), atol=1e-12)
        for i, x in enumerate(expected):
            assert np.linalg.norm(poses[frame, i, :3] - vec4(translation(x))[1:]) <= position_error
            w, a, b, c = poses[frame, i, 3:] / np.linalg.norm(poses[frame, i, 3:])
            np.testing.assert_allclose(rotation_matrix(x), rotation_matrix_of(w, a, b, c), atol=1e-4)
    # The tip's path: every stored sample, not only the shown ones.
    path = path_of(replay)
    assert len(path) == 41
    assert np.linalg.norm(path[7] - vec4(translation(robot.fkm(q[7])))[1:]) <= position_error
    # The tool is the effector, drawn only when there is one.
    assert replay.data["tool"] == (effector is not None or model is VS050RobotDH)


def rotation_matrix_of(w, a, b, c):
    from dqrobotics import DQ
    return rotation_matrix(DQ([w, a, b, c]))


def test_the_frames_change_as_the_robot_moves():
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot, samples=41)
    poses = poses_of(replay_robot(robot, times, q, frame_period=0.2))
    assert len({p.tobytes() for p in poses}) == 3


def test_scene_primitives_reach_the_player():
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot, samples=21)
    wall = -j_ - 2 * E_                     # y = 2, normal -j
    scene = [Target(7 * j_), Plane(wall, size=(10, 1), centre=(3, 0, 0), label="y = 2",
                                   normal_length=0.5),
             Box(0.45 * i_ + 0.08 * k_, 0.025, label="cube"), Sphere(5 * j_, 0.25, label="entry"),
             Segment((0, 0, 0), (1, 1, 0), label="line")]
    replay = replay_robot(robot, times, q, scene=scene, frame_period=0.05)
    items = {item["kind"]: item for item in replay.data["scene"]}
    assert list(items) == ["target", "plane", "box", "sphere", "segment"]
    assert items["target"]["at"] == [0, 7, 0] and items["target"]["label"] == "target"
    plane = items["plane"]
    assert plane["centre"] == [3, 2, 0] and plane["normal"] == [0, -1, 0]
    assert abs(np.dot(plane["u"], plane["normal"])) < 1e-9 and plane["size"] == [10, 1]
    assert items["box"]["size"] == [0.05, 0.05, 0.05]
    assert items["sphere"]["centre"] == [0, 5, 0] and items["sphere"]["radius"] == 0.25
    # The view's bounds hold the robot and the whole scene.
    low, high = replay.data["bounds"]
    assert low[1] < 0 and high[1] > 7 and high[0] > 7
    # The text alternative says what is there.
    for words in ("7-joint robot arm", "target at (0, 7, 0) m", "y = 2 through (3, 2, 0) m",
                  "cube centred at (0.45, 0, 0.08) m", "a sphere of radius 0.25 m around entry at (0, 5, 0) m"):
        assert words in replay.data["alt"], words
    assert replay.data["alt"] in replay.html


def test_the_html_carries_the_player_and_only_its_data_is_counted():
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot)
    replay = replay_robot(robot, times, q, scene=[Target(7 * j_)])
    # Plays in JupyterLab with no network: the player packed (deflated, base64).
    assert packed_library() in replay.html
    assert zlib.decompress(base64.b64decode(packed_library())).decode() == library_source()
    assert "window.DQ8_THREE" in library_source() and "DQ8Replay" in library_source()
    assert not re.search(r"(src|href)=[\"'](https?:)?//", replay.html)
    assert replay.embedded_bytes > len(packed_library()) + replay.data_bytes
    assert len(packed_library()) < 0.4 * len(library_source())
    # 101 frames of 9 poses of 7 16-bit codes and a 401-sample path of 3 would
    # take 20 kB in base64; deflated, a smooth motion takes far less.
    codes_bytes = 4 / 3 * 2 * (101 * 9 * 7 + 401 * 3)
    assert replay.data_bytes < 0.7 * codes_bytes
    assert replay.html.count("dq8-replay-library") == 1
    assert replay.data["parameter"] is None and replay.data["plot"] is None


def test_two_runs_give_the_same_html():
    robot = VS050RobotDH.kinematics()
    times, q = trajectory(robot, samples=81)
    first = replay_robot(robot, times, q, camera="oblique", frame_period=0.08).html
    assert replay_robot(robot, times, q, camera="oblique", frame_period=0.08).html == first


def test_homework_sized_replay_fits_the_budget():
    # 16 s of the VS050 sampled every 10 ms, shown every 80 ms.
    robot = VS050RobotDH.kinematics()
    times, q = trajectory(robot, samples=1601)
    replay = replay_robot(robot, times, q, camera="oblique", frame_period=0.08)
    assert replay.frame_count == 201
    assert replay.data_bytes <= MAX_DATA_BYTES / 3
    # Every sample shown would not fit: refused, with the way out.
    with pytest.raises(ValueError, match="over 150 kB.*larger frame_period"):
        replay_robot(robot, times, q, camera="oblique", frame_period=0.01)


@pytest.mark.parametrize("change, error, message", [
    (dict(q_samples=np.zeros((401, 6))), ValueError, "one row of 7 joint values"),
    (dict(times=np.r_[0.0, np.cumsum(np.full(400, 0.01))] ** 1.01), ValueError, "evenly spaced"),
    (dict(times=np.zeros(1), q_samples=np.zeros((1, 7))), ValueError, "at least two"),
    (dict(frame_period=0.045), ValueError, "whole multiple of the sampling time"),
    (dict(frame_period=0.0), ValueError, "whole multiple of the sampling time"),
    (dict(camera="side"), ValueError, "camera must be one of"),
    (dict(q_samples=np.full((401, 7), np.nan)), ValueError, "NaN"),
    (dict(scene=["target"]), TypeError, "scene must be a list of Target, Plane"),
    (dict(scene=[Target((1, 2))]), ValueError, "Target.position must be a point"),
    (dict(scene=[Target(1 + i_)]), ValueError, "Target.position must be a point"),
    (dict(scene=[Plane(2 * j_)]), ValueError, "unit pure normal"),
    (dict(scene=[Sphere(j_, -1.0)]), ValueError, "radius must be positive"),
])
def test_bad_input_is_refused_with_a_clear_message(change, error, message):
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot)
    arguments = dict(times=times, q_samples=q, frame_period=0.04) | change
    with pytest.raises(error, match=message):
        replay_robot(robot, **arguments)
