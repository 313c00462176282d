"""One animation helper for every lesson: a stored robot trajectory as an
embedded JavaScript player that plays in real time.

``dqrobotics_extensions.pyplot.plot(robot, q=q)`` draws a serial manipulator
as black links between consecutive frames, a blue cylinder on every joint
frame and red/green/blue axes on every frame. Calling it for every frame
rebuilds all those artists, and a 3D axes redraws its ticks and panes, which
is what made the original lesson slow. Here the same elements, at the same
places, are created once in a plain 2D axes showing an orthographic view
(top: the x-y plane, front: the x-z plane), and each frame only moves them.

Use::

    from robots.animation import animate_robot

    animation = animate_robot(robot, times, q_samples, limits=..., title=...)
    animation          # as the last line of a cell, this shows the player
"""
import base64
import io
import re
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from dqrobotics import P, translation, vec4
from matplotlib.animation import HTMLWriter
from matplotlib.collections import LineCollection, PolyCollection
from PIL import Image

#: Orthographic views: the world axes (0 = x, 1 = y, 2 = z) drawn to the
#: right and upwards. "top" looks down the z axis, "front" along the y axis.
VIEWS = {"top": (0, 1), "front": (0, 2)}
_AXIS_NAMES = "xyz"

# The sizes dqrobotics-pyplot uses when it draws a manipulator.
PYPLOT_FRAME_LENGTH = 0.1
PYPLOT_JOINT_RADIUS = 0.02
PYPLOT_JOINT_HEIGHT = 0.07
_SIDES = 16  # polygons around each joint cylinder

# matplotlib's player draws its buttons with Font Awesome 4 icons from a CDN,
# so offline (a built book served locally, JupyterLab without internet) they
# are blank and the page makes a request outside its site. Plain glyphs that
# common fonts carry take their place.
_CDN_STYLESHEET = re.compile(r'<link rel="stylesheet"\s+href="https?://[^"]*font-awesome[^"]*">\s*')
_BUTTON_GLYPHS = {
    "fa fa-minus": "\u2212",                      # slower
    "fa fa-fast-backward": "\u21e4",              # first frame
    "fa fa-step-backward": "\u25c1",              # previous frame
    "fa fa-play fa-flip-horizontal": "\u25c0",    # play backwards
    "fa fa-pause": "\u275a\u275a",               # pause
    "fa fa-play": "\u25b6",                       # play
    "fa fa-step-forward": "\u25b7",               # next frame
    "fa fa-fast-forward": "\u21e5",               # last frame
    "fa fa-plus": "+",                           # faster
}


@dataclass
class RobotAnimation:
    """An embedded animation and the numbers that describe it.

    Displaying the object in a notebook shows the player (``_repr_html_``).
    """

    html: str
    frame_count: int
    interval_ms: float
    simulated_duration: float
    render_seconds: float

    @property
    def embedded_bytes(self):
        """Size of the embedded HTML, in bytes."""
        return len(self.html.encode("utf-8"))

    def _repr_html_(self):
        return self.html

    def __repr__(self):
        return (f"RobotAnimation({self.frame_count} frames, "
                f"{self.interval_ms:g} ms apart, "
                f"{self.simulated_duration:.2f} s simulated, "
                f"{self.embedded_bytes / 1e6:.2f} MB)")


def frame_poses(robot, q):
    """The poses drawn for ``robot`` at ``q``, in order.

    The reference frame, the frame of each joint, then the effector. Links
    join consecutive poses; joint cylinders sit on every pose but the first
    and the last. dqrobotics-pyplot takes the joint frames from
    ``fkm(q, i)``, which for the last joint already includes the effector
    (so it draws the last joint at the tool tip); the true joint frames are
    ``reference * raw_fkm(q, i)``, used here.
    """
    n = robot.get_dim_configuration_space()
    reference = robot.get_reference_frame()
    return ([reference]
            + [reference * robot.raw_fkm(q, i) for i in range(n)]
            + [robot.fkm(q)])


def rotation_matrix(x):
    """The 3x3 rotation matrix of the rotation part of a unit dual quaternion."""
    w, a, b, c = vec4(P(x))
    return np.array([
        [1 - 2 * (b * b + c * c), 2 * (a * b - w * c), 2 * (a * c + w * b)],
        [2 * (a * b + w * c), 1 - 2 * (a * a + c * c), 2 * (b * c - w * a)],
        [2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b)],
    ])


def _cylinder_faces(radius, height):
    """Faces of a closed cylinder along z centred on the origin.

    The side quads are what dqrobotics-pyplot draws; the two end caps are
    added so that a cylinder seen along its axis (every joint of a planar
    robot seen from the top) shows as a disc instead of vanishing.
    """
    angles = np.linspace(0.0, 2.0 * np.pi, _SIDES + 1)[:-1]
    ring = np.stack([radius * np.cos(angles), radius * np.sin(angles)], axis=1)
    bottom = np.column_stack([ring, np.full(_SIDES, -height / 2)])
    top = np.column_stack([ring, np.full(_SIDES, height / 2)])
    sides = [np.array([bottom[s], bottom[s - 1], top[s - 1], top[s]])
             for s in range(_SIDES)]
    return sides + [bottom, top]


class _RobotArtists:
    """The robot's artists, created once and moved to a new q by ``update``."""

    def __init__(self, ax, robot, view_axes, frame_length, joint_radius,
                 joint_height):
        self.robot = robot
        self.view_axes = list(view_axes)
        self.frame_length = frame_length
        self.cylinder = _cylinder_faces(joint_radius, joint_height)
        self.joints = PolyCollection([], facecolors="b", edgecolors="none",
                                     alpha=0.8, zorder=3)
        (self.links,) = ax.plot([], [], color="k", linewidth=3, zorder=2)
        (self.origins,) = ax.plot([], [], "kx", zorder=4)
        self.frame_axes = [LineCollection([], colors=color, linewidths=1.5, zorder=5)
                           for color in ("r", "g", "b")]
        for collection in (self.joints, *self.frame_axes):
            ax.add_collection(collection)
        self.artists = [self.joints, self.links, self.origins, *self.frame_axes]

    def update(self, q):
        poses = frame_poses(self.robot, q)
        points = np.array([vec4(translation(x))[1:] for x in poses])
        rotations = [rotation_matrix(x) for x in poses]
        shown = self.view_axes
        self.links.set_data(points[:, shown[0]], points[:, shown[1]])
        self.origins.set_data(points[:, shown[0]], points[:, shown[1]])
        for axis, collection in enumerate(self.frame_axes):
            collection.set_segments([
                np.array([p, p + self.frame_length * r[:, axis]])[:, shown]
                for p, r in zip(points, rotations)])
        self.joints.set_verts([
            (face @ r.T + p)[:, shown]
            for p, r in zip(points[1:-1], rotations[1:-1])
            for face in self.cylinder])


class _BlittingWriter(HTMLWriter):
    """matplotlib's JavaScript player, fed with cheaper frames.

    ``HTMLWriter.grab_frame`` saves the whole figure for every frame: ticks,
    labels, grid and scene are laid out and drawn again each time. Here they
    are drawn once into a background; a frame restores it, draws only the
    moving artists, and stores the image as a palette PNG. A line drawing has
    few colours: 64 keep the grid and faint shading (32 lose them) at about
    a third of the bytes of a full-colour PNG.
    """

    PALETTE_COLOURS = 64

    def draw_background(self, moving):
        # Fix the layout first: a layout engine would move the axes later.
        self.fig.canvas.draw()
        self.fig.set_layout_engine("none")
        self._moving = moving
        for artist in moving:
            artist.set_animated(True)   # left out of the background
        self.fig.canvas.draw()
        self._background = self.fig.canvas.copy_from_bbox(self.fig.bbox)

    def grab_frame(self, **savefig_kwargs):
        canvas = self.fig.canvas
        canvas.restore_region(self._background)
        for artist in self._moving:
            artist.axes.draw_artist(artist)
        image = Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3])
        image = image.quantize(self.PALETTE_COLOURS,
                               method=Image.Quantize.FASTOCTREE,
                               dither=Image.Dither.NONE)
        png = io.BytesIO()
        image.save(png, format="png", optimize=True)   # 13 % smaller, 5 ms a frame
        frame = base64.encodebytes(png.getvalue()).decode("ascii")
        self._total_bytes += len(frame)
        if self._total_bytes >= self._bytes_limit:
            # HTMLWriter would drop the remaining frames with a log line.
            raise ValueError(
                f"The animation passed matplotlib's animation.embed_limit "
                f"({self._bytes_limit / 2**20:g} MB) after "
                f"{len(self._saved_frames)} frames. Use a larger frame_period "
                f"or a smaller figsize/dpi.")
        self._saved_frames.append(frame)


def _offline_player(player):
    """matplotlib's player page without its CDN stylesheet and icon font."""
    player, removed = _CDN_STYLESHEET.subn("", player)
    for icon, glyph in _BUTTON_GLYPHS.items():
        player = player.replace(f'<i class="{icon}"></i>', glyph)
    if removed != 1 or '<i class="fa' in player:
        raise RuntimeError("matplotlib's animation player markup has changed; "
                           "update _CDN_STYLESHEET and _BUTTON_GLYPHS in robots/animation.py")
    return player


def _check_inputs(robot, times, q_samples, frame_period, view):
    if view not in VIEWS:
        raise ValueError(f"view must be one of {sorted(VIEWS)}; got {view!r}.")
    times = np.asarray(times, dtype=float)
    q_samples = np.asarray(q_samples, dtype=float)
    n = robot.get_dim_configuration_space()
    if times.ndim != 1 or len(times) < 2:
        raise ValueError(
            f"times must be a 1-D sequence of at least two sample times; got "
            f"shape {times.shape}. Pass the times you stored in the control loop.")
    if q_samples.shape != (len(times), n):
        raise ValueError(
            f"q_samples must have one row of {n} joint values per sample time, "
            f"shape ({len(times)}, {n}); got shape {q_samples.shape}. Store q "
            f"at every iteration, next to its time.")
    steps = np.diff(times)
    tau = steps[0]
    if tau <= 0 or not np.allclose(steps, tau, rtol=1e-6, atol=1e-9):
        raise ValueError(
            "times must be increasing and evenly spaced (a fixed sampling time): "
            f"the steps range from {steps.min():g} s to {steps.max():g} s.")
    stride = frame_period / tau
    if round(stride) < 1 or abs(stride - round(stride)) > 1e-6:
        raise ValueError(
            f"frame_period ({frame_period:g} s) must be a whole multiple of the "
            f"sampling time ({tau:g} s), so that each frame shows a stored "
            f"sample and playback is in real time; for example "
            f"{max(1, round(stride)) * tau:g} s.")
    return times, q_samples, int(round(stride))


def animate_robot(robot, times, q_samples, *, limits, title="", view="top",
                  draw_scene=None, frame_period=0.04, figsize=(4.5, 4.5),
                  dpi=72, frame_length=PYPLOT_FRAME_LENGTH,
                  joint_radius=PYPLOT_JOINT_RADIUS,
                  joint_height=PYPLOT_JOINT_HEIGHT):
    """Animate a stored joint trajectory as an embedded JavaScript player.

    :param robot: the ``DQ_SerialManipulator`` that produced the trajectory
        (with the same effector).
    :param times: the sample times [s], evenly spaced by the sampling time.
    :param q_samples: one joint vector per sample time, shape (samples, n).
    :param limits: ((min, max), (min, max)) of the two shown axes [m].
    :param title: text put before the simulated time in each frame's title.
    :param view: ``"top"`` (the x-y plane seen from +z) or ``"front"`` (the
        x-z plane seen from -y), both orthographic.
    :param draw_scene: optional function ``draw_scene(ax)`` that draws, once,
        what does not move (targets, walls, spheres) in the 2D axes.
    :param frame_period: simulated time between frames [s], a whole multiple
        of the sampling time. Frames are shown this far apart, so the frame
        titled t appears t seconds after Play: real time. 0.04 s is 25
        frames per second.
    :param figsize: figure size [in]; with ``dpi`` it sets the frame size.
    :param frame_length: length of each frame's axes [m].
    :param joint_radius: radius of each joint cylinder [m].
    :param joint_height: height of each joint cylinder [m]. The three sizes
        default to dqrobotics-pyplot's.
    :returns: a :class:`RobotAnimation`. Its figure is already closed, so no
        still image is left behind the player.
    """
    times, q_samples, stride = _check_inputs(robot, times, q_samples,
                                             frame_period, view)
    started = time.perf_counter()
    fig, ax = plt.subplots(figsize=figsize, dpi=dpi, layout="constrained")
    try:
        horizontal, vertical = VIEWS[view]
        ax.set(xlim=limits[0], ylim=limits[1], aspect="equal",
               xlabel=f"{_AXIS_NAMES[horizontal]} [m]",
               ylabel=f"{_AXIS_NAMES[vertical]} [m]")
        ax.grid(True, linewidth=0.5, alpha=0.5)
        if draw_scene is not None:
            draw_scene(ax)
        robot_artists = _RobotArtists(ax, robot, (horizontal, vertical),
                                      frame_length, joint_radius, joint_height)
        caption = ax.set_title(f"{title}  t = {times[-1]:.2f} s".strip())

        frames = range(0, len(times), stride)
        interval_ms = 1000.0 * stride * (times[1] - times[0])
        writer = _BlittingWriter(fps=1000.0 / interval_ms, embed_frames=True,
                                 default_mode="loop")
        with tempfile.TemporaryDirectory() as folder:
            page = Path(folder, "animation.html")
            with writer.saving(fig, page, dpi=dpi):
                writer.draw_background(moving=[*robot_artists.artists, caption])
                for k in frames:
                    robot_artists.update(q_samples[k])
                    caption.set_text(f"{title}  t = {times[k]:.2f} s".strip())
                    writer.grab_frame()
            player = _offline_player(page.read_text())
    finally:
        plt.close(fig)   # also on failure: no figure is left behind
    duration = float(times[frames[-1]] - times[0])
    # The caption states what the player must do; the browser tests hold
    # the player to it (frame count, real-time playback).
    html = (f'<div class="robot-animation" data-frames="{len(frames)}" '
            f'data-interval-ms="{interval_ms:g}" data-duration-s="{duration:g}">\n'
            f'{player}\n<p class="robot-animation-caption">{len(frames)} frames, '
            f'{interval_ms:g} ms apart: {duration:g} s of simulated time, '
            f'played in real time.</p>\n</div>')
    return RobotAnimation(
        html=html,
        frame_count=len(frames),
        interval_ms=interval_ms,
        simulated_duration=duration,
        render_seconds=time.perf_counter() - started,
    )
