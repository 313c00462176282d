"""The animation helper: real-time frames, the drawn geometry, clear errors."""
import re

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from dqrobotics import E_, i_, translation, vec4

from robots import SevenDofPlanarRobotDH, VS050RobotDH
from robots.animation import _RobotArtists, animate_robot, frame_poses

TAU = 0.01
LIMITS = ((-1.0, 8.0), (-4.0, 5.0))


def trajectory(robot, samples=401, seed=0):
    """A smooth joint trajectory sampled every TAU."""
    n = robot.get_dim_configuration_space()
    times = TAU * np.arange(samples)
    rates = np.random.default_rng(seed).uniform(-0.3, 0.3, size=n)
    return times, np.outer(times, rates)


def embedded_frames(html):
    return re.findall(r'frames\[\d+\] = "data:image/png;base64,', html)


def test_frames_are_every_stride_th_sample_and_play_in_real_time():
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot)
    animation = animate_robot(robot, times, q, limits=LIMITS, frame_period=0.04)
    assert animation.frame_count == 101            # t = 0, 0.04, ..., 4.00
    assert animation.interval_ms == pytest.approx(40.0)
    assert animation.simulated_duration == pytest.approx(4.0)
    # The frame titled t appears t seconds after Play.
    assert (animation.frame_count - 1) * animation.interval_ms / 1000 == pytest.approx(4.0)
    assert len(embedded_frames(animation.html)) == 101
    assert re.search(r"new Animation\(frames, img_id, slider_id, 40(\.0)?,", animation.html)
    assert 'data-frames="101"' in animation.html
    assert 'data-interval-ms="40"' in animation.html
    assert 'data-duration-s="4"' in animation.html
    assert animation._repr_html_() == animation.html
    assert "101 frames" in repr(animation) and "<" not in repr(animation)


def test_the_player_needs_nothing_from_outside_the_page():
    # matplotlib's player would fetch Font Awesome 4 from a CDN for its icons.
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot, samples=21)
    html = animate_robot(robot, times, q, limits=LIMITS, frame_period=0.05).html
    assert not re.search(r"(src|href)=\"(https?:)?//", html)
    assert "font-awesome" not in html and '<i class="fa' not in html
    assert html.count("<button") == 9 and "\u25b6" in html   # Play shows a glyph


def test_the_figure_is_closed_so_no_still_image_follows():
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot, samples=21)
    before = plt.get_fignums()
    animate_robot(robot, times, q, limits=LIMITS, frame_period=0.05)
    assert plt.get_fignums() == before


def test_frames_change_as_the_robot_moves():
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot, samples=41)
    html = animate_robot(robot, times, q, limits=LIMITS, frame_period=0.2).html
    images = re.findall(r'base64,(.*?)"', html, re.S)
    assert len(images) == 3 and len(set(images)) == 3


def test_every_frame_keeps_the_scene_drawn_once():
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot, samples=11)
    drawn = []
    animate_robot(robot, times, q, limits=LIMITS, frame_period=0.05,
                  draw_scene=lambda ax: drawn.append(ax.plot([0], [7], "r*")))
    assert len(drawn) == 1


@pytest.mark.parametrize("model, view, axes", [
    (SevenDofPlanarRobotDH, "top", (0, 1)), (VS050RobotDH, "front", (0, 2))])
def test_drawn_elements_sit_on_the_robot_frames(model, view, axes):
    robot = model.kinematics()
    n = robot.get_dim_configuration_space()
    q = np.random.default_rng(3).uniform(-1, 1, size=n)
    fig, ax = plt.subplots()
    artists = _RobotArtists(ax, robot, axes, 0.1, 0.02, 0.07)
    artists.update(q)
    plt.close(fig)
    poses = frame_poses(robot, q)
    # reference, the n joint frames, the effector
    assert len(poses) == n + 2
    for i in range(n - 1):
        np.testing.assert_allclose(vec4(poses[i + 1]), vec4(robot.fkm(q, i)), atol=1e-12)
    np.testing.assert_allclose(vec4(poses[-1]), vec4(robot.fkm(q)), atol=1e-12)
    points = np.array([vec4(translation(x))[1:] for x in poses])[:, axes]
    np.testing.assert_allclose(np.column_stack(artists.links.get_data()), points)
    # one cylinder (16 sides + 2 caps) per joint, centred on its joint
    faces = artists.joints.get_paths()
    assert len(faces) == 18 * n
    centres = [np.mean([f.vertices[:-1].mean(axis=0) for f in faces[18 * j:18 * j + 18]], axis=0)
               for j in range(n)]
    np.testing.assert_allclose(centres, points[1:-1], atol=1e-9)


def test_shaft_effector_is_drawn_to_the_tool_tip():
    robot = SevenDofPlanarRobotDH.kinematics()
    robot.set_effector(1 + 0.5 * E_ * (2 * i_))
    poses = frame_poses(robot, np.zeros(7))
    np.testing.assert_allclose(vec4(translation(poses[-2])), [0, 7, 0, 0], atol=1e-12)
    np.testing.assert_allclose(vec4(translation(poses[-1])), [0, 9, 0, 0], atol=1e-12)


@pytest.mark.parametrize("change, message", [
    (dict(q_samples=np.zeros((401, 6))), "one row of 7 joint values"),
    (dict(times=np.r_[0.0, np.cumsum(np.full(400, 0.01))] ** 1.01), "evenly spaced"),
    (dict(frame_period=0.045), "whole multiple of the sampling time"),
    (dict(frame_period=0.0), "whole multiple of the sampling time"),
    (dict(view="side"), "view must be one of"),
])
def test_bad_input_is_refused_with_a_clear_message(change, message):
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot)
    arguments = dict(times=times, q_samples=q, frame_period=0.04, view="top") | change
    with pytest.raises(ValueError, match=message):
        animate_robot(robot, limits=LIMITS, **arguments)


def test_passing_the_embed_limit_fails_instead_of_dropping_frames():
    robot = SevenDofPlanarRobotDH.kinematics()
    times, q = trajectory(robot, samples=101)
    with matplotlib.rc_context({"animation.embed_limit": 0.01}):   # 10 kB
        with pytest.raises(ValueError, match="embed_limit"):
            animate_robot(robot, times, q, limits=LIMITS, frame_period=0.01)
    assert plt.get_fignums() == []
