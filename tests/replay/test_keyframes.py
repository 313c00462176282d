"""The strip of keyframes (robots/keyframes.py) reads the replay's own data:
it decodes what the player decodes, picks the frames that matter, and draws
the same strip every time."""
import io

import numpy as np
import pytest
from dqrobotics import E_, j_
from PIL import Image

from robots import SevenDofPlanarRobotDH
from robots.keyframes import DPI, WIDTH_IN, decode_run, key_frames, keyframe_strip, time_of
from robots.replay import Plane, Plot, frame_poses, replay_robot, replay_sweep

TAU = 0.01


@pytest.fixture(scope="module")
def robot():
    return SevenDofPlanarRobotDH.kinematics()


def run(robot, scale=1.0):
    times = TAU * np.arange(401)
    q = np.outer(times, np.linspace(0.05, 0.35, 7)) * scale
    # A distance that comes closest to its mark (0) at t = 2.5 s.
    distance = 0.2 + (times - 2.5) ** 2 * scale
    wall = Plane(j_ + E_ * 2.0, size=(6.0, 1.0), centre=(3.0, 2.0, 0.0))
    return times, q, replay_robot(robot, times, q, scene=[wall], camera="top",
                                  plot=Plot("distance [m]", {"tip": distance},
                                            marks={"limit": 0.0}))


def test_decoding_gives_the_poses_the_replay_was_built_from(robot):
    times, q, replay = run(robot)
    poses, path, series = decode_run(replay.data, 0)
    frames = replay.data["frames"]
    stride = round(replay.interval_ms / 1000 / TAU)
    error = replay.data["encoding"]["max_error_m"]
    for frame in (0, frames // 2, frames - 1):
        expected = np.array([p[:3] for p in frame_poses_xyz(robot, q[frame * stride])])
        assert np.abs(poses[frame, :, :3] - expected).max() <= error + 1e-9
    assert series.shape == (1, len(times))
    assert np.abs(series[0] - (0.2 + (times - 2.5) ** 2)).max() <= replay.data["plot"]["step"]


def frame_poses_xyz(robot, q):
    from dqrobotics import translation, vec4
    return [vec4(translation(pose))[1:] for pose in frame_poses(robot, q)]


def test_the_strip_shows_the_start_the_approach_the_closest_and_the_end(robot):
    _, _, replay = run(robot)
    data = replay.data
    _, _, series = decode_run(data, 0)
    chosen = key_frames(data, series)
    frames = [frame for frame, _ in chosen]
    reasons = dict(chosen)
    assert 4 <= len(chosen) <= 8
    assert frames == sorted(frames) and frames[0] == 0 and frames[-1] == data["frames"] - 1
    closest = [f for f, why in chosen if why == "closest to the limit"]
    assert closest and time_of(data, closest[0]) == pytest.approx(2.5, abs=0.04)
    nearing = [f for f, why in chosen if why == "nearing the limit"]
    assert nearing and nearing[0] < closest[0]
    assert reasons[0] == "start" and reasons[data["frames"] - 1] == "end"


def test_without_a_plot_the_strip_is_spaced_evenly(robot):
    times = TAU * np.arange(401)
    q = np.outer(times, np.full(7, 0.1))
    data = replay_robot(robot, times, q).data
    chosen = key_frames(data, None)
    frames = np.array([f for f, _ in chosen])
    assert len(frames) >= 4 and frames[0] == 0 and frames[-1] == data["frames"] - 1
    assert np.diff(frames).min() > data["frames"] // 12


def test_the_strip_is_a_print_resolution_png_drawn_the_same_every_time(robot):
    _, _, replay = run(robot)
    first, second = keyframe_strip(replay.data), keyframe_strip(replay.data)
    assert first == second, "the strip must be deterministic (the build caches it)"
    image = Image.open(io.BytesIO(first))
    assert image.format == "PNG" and image.width == round(DPI * WIDTH_IN)


def test_a_sweeps_strip_overlays_every_run(robot):
    runs = {scale: run(robot, scale)[2] for scale in (0.5, 1.0)}
    sweep = replay_sweep("η_d", runs, unit="1/s", initial=1.0)
    image = keyframe_strip(sweep.data)
    single = keyframe_strip(runs[1.0].data)
    # The same frames (the initial run's), but the plot carries both runs.
    assert image != single
    assert Image.open(io.BytesIO(image)).size == Image.open(io.BytesIO(single)).size
