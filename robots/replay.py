"""One replay helper for every lesson: a stored robot motion shown in 3D.

``replay_robot`` turns the joint values a control loop stored into an
interactive WebGL replay: the whole arm (links, joint cylinders, the frame
of every joint), the tool, the tip's path and a scene of targets, planes,
boxes, spheres and segments. It plays in real time, and the reader turns,
zooms and pans it with the mouse or the keyboard::

    from robots.replay import Plane, Plot, Target, replay_robot, replay_sweep

    replay_robot(robot, times, q_samples, scene=[Target(td)], camera="top")

A replay can carry time series (a :class:`Plot`): the player draws them in a
small plot under the 3D view, with a cursor at the current time and the
limits marked. ``replay_sweep`` puts several runs of the same scene, one for
each value of a parameter, into one replay with a labelled slider that
switches the run and keeps the time::

    replay_sweep("η_d", {eta: replay_robot(robot, times, runs[eta], scene=walls,
                                           plot=Plot("distance [m]", {"top": d[eta]}))
                         for eta in runs}, unit="1/s", initial=1.0)

How it works: ``build_run`` computes one run's poses (the kinematics),
``encode`` turns one or more runs into the replay's data (the table below),
and ``write_html`` writes the HTML that shows it. The player
(``robots/viewer/replay.js``) draws with three.js
(``robots/viewer/three-bundle.min.js``, the parts of three.js 0.187.0 it
uses, built by ``make viewer``). A cell's output carries both inline, so it
plays in JupyterLab without a kernel or a network; the book's Sphinx
extension ``book/_ext/replay_assets.py`` serves them from ``_static``
instead, once for every page.

Why a player of our own: meshcat (last release 2021) and k3d and plotly
(2.56 MB and 4.8 MB of script) were measured against the course's budgets;
see the book's Performance page.

The replay's data
-----------------
Each replay embeds one JSON object, ``<script class="dq8-replay-data">``,
which ``robots/viewer/replay.js`` reads. Its fields, every one of them (the
tests build replays and compare their keys with this table; a field marked
"or null" is null when the replay has no such part)::

    | field                   | type        | meaning |
    |-------------------------|-------------|---------|
    | version                 | int         | 2, this table |
    | title                   | str         | shown in the view's corner ("" for none) |
    | alt                     | str         | the text alternative: robot, duration, runs, scene, plot |
    | camera                  | str         | "top", "front" or "oblique": the view it opens with |
    | frames                  | int         | frames of every run |
    | interval_ms             | float       | simulated time between frames, and real time between them when played |
    | t0                      | float       | simulated time of the first frame and sample [s] |
    | samples                 | int         | stored samples of every run (the tip's path and the series) |
    | sample_ms               | float       | simulated time between stored samples |
    | pose_count              | int         | poses drawn at each frame: the reference frame, each joint frame, the effector |
    | joint_poses             | [int]       | the poses that carry a joint cylinder (joint i + 1 on pose i) |
    | tool                    | bool        | the last link is a tool (the effector), drawn in its own colour |
    | sizes.joint_radius      | float       | [m], and the four sizes below |
    | sizes.joint_height      | float       | |
    | sizes.link_radius       | float       | |
    | sizes.tool_radius       | float       | |
    | sizes.frame_length      | float       | length of each frame's axes |
    | sizes.marker            | float       | radius of a target's dot |
    | bounds                  | [[3], [3]]  | a box around every run and the scene |
    | grid.step               | float       | the floor grid's spacing [m] |
    | grid.min                | [2]         | its corner (x, y) |
    | grid.max                | [2]         | its other corner |
    | grid.z                  | float       | its height |
    | view.projection         | str         | "orthographic" or "perspective" |
    | view.target             | [3]         | the point looked at |
    | view.position           | [3]         | the camera's position (its up is +z) |
    | view.half_height        | float       | orthographic: half the view's height [m], or null |
    | view.fov                | float       | perspective: vertical field of view [deg], or null |
    | view.near               | float       | clipping planes |
    | view.far                | float       | |
    | encoding.position_offset| [3]         | a position is offset + step * code, per axis (codes: uint16, see runs) |
    | encoding.position_step  | [3]         | |
    | encoding.rotation_offset| float       | a quaternion component is offset + step * code |
    | encoding.rotation_step  | float       | |
    | encoding.max_error_m    | float       | the largest error the codes make in anything drawn [m] |
    | scene                   | [item]      | what does not move; an item's fields: the second table |
    | parameter               | obj or null | the swept parameter (a sweep only) |
    | parameter.name          | str         | its name; "_x" is drawn as a subscript |
    | parameter.unit          | str         | its unit ("" for none) |
    | parameter.values        | [float]     | one value for each run, increasing |
    | parameter.labels        | [str]       | the values as shown |
    | parameter.initial       | int         | the run shown first |
    | plot                    | obj or null | the time series under the view |
    | plot.label              | str         | the y axis, with its unit |
    | plot.series             | [str]       | the series' names |
    | plot.colors             | [str]       | their colours (palette names) |
    | plot.marks              | [mark]      | horizontal lines, each {label, value} |
    | plot.marks[].label      | str         | |
    | plot.marks[].value      | float       | |
    | plot.range              | [2]         | the y axis' range shown |
    | plot.offset             | float       | a series value is offset + step * code |
    | plot.step               | float       | |
    | runs                    | [run]       | one run, or one for each parameter value |
    | runs[].poses            | packed      | codes: frames x pose_count x (x, y, z, qw, qx, qy, qz) |
    | runs[].path             | packed      | codes: samples x (x, y, z), the tip at every stored sample |
    | runs[].series           | packed      | codes: series x samples ("" without a plot) |
    | runs[].description      | str         | what this run shows ("" for none) |

Scene items, by ``kind`` (one scene type each: :class:`Target`,
:class:`Plane`, :class:`Box`, :class:`Sphere`, :class:`Segment`); every item
also has ``label`` (drawn at ``label_at``, "" for none) and ``color``::

    | kind    | fields                                          |
    |---------|-------------------------------------------------|
    | target  | at                                              |
    | plane   | centre, normal, u, v, size, normal_length       |
    | box     | centre, size                                    |
    | sphere  | centre, radius                                  |
    | segment | start, end                                      |

"packed" is base64 of the codes (uint16, little-endian) deflated with zlib
(level 9); the player inflates them with the browser's DecompressionStream.

Precision: positions and quaternions are stored as 16-bit codes (a per-replay
offset and step for each axis), so a drawn point is off by at most
``encoding.max_error_m``: half a step on each axis, plus the rotation's
error (at most 4/65535 rad) times the farthest point a pose carries. On the
lesson's robot (7 m) that is about 0.1 mm, below a hundredth of a pixel at
the default view (``RobotReplay.pixel_m``). Series are stored the same way,
to half a step of ``plot.step``.
"""
import base64
import json
import math
import sys
import time
import zlib
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from numbers import Real
from pathlib import Path
from typing import ClassVar

import numpy as np
from dqrobotics import DQ, D, P, translation, vec4

VIEWER = Path(__file__).with_name("viewer")
#: The files the player needs, in the order a page loads them.
LIBRARY_FILES = ("three-bundle.min.js", "replay-scene.js", "replay-input.js", "replay-plot.js",
                 "replay-sweep.js", "replay.js")
#: Cameras a replay opens with: orthographic from the top (+z, looking at the
#: x-y plane) or the front (-y, the x-z plane), or an oblique perspective view.
CAMERAS = ("top", "front", "oblique")
#: The course's budgets for a replay's own data (poses, path, series, scene).
MAX_DATA_BYTES = 150_000
MAX_SWEEP_BYTES = 300_000       # a sweep, all its runs included
LIBRARY_MARKER = "dq8-replay-library"
DATA_VERSION = 2
#: The player's widest view, in CSS pixels (it is 4:3): what "a pixel at the
#: default view" means for the precision of the stored poses.
VIEW_WIDTH_PX = 720
#: 16-bit codes: 0 ... CODES.
CODES = 65535
#: Colours the series of a plot get, in order (names of the player's palette).
PLOT_COLOURS = ("red", "blue", "green", "orange", "purple", "grey")
# The views the cameras open with (the player applies them as they are).
_DIRECTIONS = {"top": (0.0, -1e-4, 1.0), "front": (0.0, -1.0, 1e-4), "oblique": (1.1, -1.7, 1.0)}
_FOV_DEG = 35.0


# ------------------------------------------------------------------ scene --

def _point(value, what):
    """A 3-vector from a pure quaternion (DQ) or three coordinates."""
    if isinstance(value, DQ):
        coefficients = vec4(value)
        if abs(coefficients[0]) > 1e-12 or np.any(np.abs(vec4(D(value))) > 1e-12):
            raise ValueError(f"{what} must be a point: a pure quaternion such as "
                             f"1*i_ + 2*j_, or three coordinates; got {value}.")
        return coefficients[1:].astype(float)
    point = np.asarray(value, dtype=float)
    if point.shape != (3,):
        raise ValueError(f"{what} must be a point: a pure quaternion such as 1*i_ + 2*j_, "
                         f"or three coordinates [x, y, z]; got shape {point.shape}.")
    return point


def _rounded(vector, digits=6):
    return [round(float(x), digits) for x in vector]


@dataclass
class Target:
    """A desired position, drawn as a dot with a label."""
    position: object
    label: str = "target"
    color: str = "orange"
    kind: ClassVar[str] = "target"

    def to_data(self):
        at = _point(self.position, "Target.position")
        return {"kind": self.kind, "at": _rounded(at), "label": self.label,
                "label_at": _rounded(at), "color": self.color}, [at]

    def describe(self):
        name = f"target {self.label}" if self.label.isdigit() else self.label
        return f"{name} at {_coordinates(_point(self.position, 'Target.position'))}"


@dataclass
class Plane:
    """A plane as a translucent rectangle: a dual quaternion ``n + E_ d``.

    ``size`` is (width, height) of the drawn rectangle and ``centre`` a point
    near which it is drawn (its foot on the plane is the rectangle's centre).
    ``normal_length`` draws the normal, from the centre, that long.
    """
    plane: DQ
    size: tuple = (1.0, 1.0)
    centre: object = (0.0, 0.0, 0.0)
    label: str = ""
    color: str = "red"
    normal_length: float = 0.0
    kind: ClassVar[str] = "plane"

    def _geometry(self):
        if not isinstance(self.plane, DQ):
            raise ValueError(f"Plane.plane must be a plane dual quaternion n + E_*d "
                             f"(such as -j_ - 2*E_); got {self.plane!r}.")
        normal = vec4(P(self.plane))[1:]
        if abs(np.linalg.norm(normal) - 1) > 1e-9 or abs(vec4(P(self.plane))[0]) > 1e-9:
            raise ValueError(f"Plane.plane must have a unit pure normal as primary part; "
                             f"got {self.plane}.")
        d = vec4(D(self.plane))[0]
        hint = _point(self.centre, "Plane.centre")
        centre = hint - (hint @ normal - d) * normal
        helper = np.array([0.0, 0.0, 1.0]) if abs(normal[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
        u = np.cross(normal, helper)
        u /= np.linalg.norm(u)
        v = np.cross(normal, u)
        return normal, centre, u, v

    def to_data(self):
        normal, centre, u, v = self._geometry()
        width, height = self.size
        corners = [centre + a * width / 2 * u + b * height / 2 * v
                   for a in (-1, 1) for b in (-1, 1)]
        return {"kind": self.kind, "centre": _rounded(centre), "normal": _rounded(normal),
                "u": _rounded(u), "v": _rounded(v), "size": [float(width), float(height)],
                "normal_length": float(self.normal_length), "label": self.label,
                "label_at": _rounded(corners[-1]), "color": self.color}, corners

    def describe(self):
        normal, centre, _, _ = self._geometry()
        name = self.label or "a plane"
        return f"{name} through {_coordinates(centre)} with normal {_coordinates(normal)}"


@dataclass
class Box:
    """An axis-aligned box (such as a cube the tip must stay in), translucent."""
    centre: object
    half_sides: object
    label: str = ""
    color: str = "green"
    kind: ClassVar[str] = "box"

    def _half(self):
        return np.broadcast_to(np.asarray(self.half_sides, dtype=float), (3,))

    def to_data(self):
        centre = _point(self.centre, "Box.centre")
        half = self._half()
        if np.any(half <= 0):
            raise ValueError(f"Box.half_sides must be positive; got {self.half_sides}.")
        corners = [centre + np.array([a, b, c]) * half
                   for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]
        return {"kind": self.kind, "centre": _rounded(centre), "size": _rounded(2 * half),
                "label": self.label, "label_at": _rounded(corners[-1]),
                "color": self.color}, corners

    def describe(self):
        half = self._half()
        return (f"{self.label or 'a box'} centred at "
                f"{_coordinates(_point(self.centre, 'Box.centre'))}, "
                f"{' by '.join(f'{2 * h:g}' for h in half)} m")


@dataclass
class Sphere:
    """A sphere (such as an entry sphere), translucent, with its centre; the
    label names the centre."""
    centre: object
    radius: float
    label: str = ""
    color: str = "green"
    kind: ClassVar[str] = "sphere"

    def to_data(self):
        centre = _point(self.centre, "Sphere.centre")
        if not self.radius > 0:
            raise ValueError(f"Sphere.radius must be positive; got {self.radius}.")
        r = float(self.radius)
        return {"kind": self.kind, "centre": _rounded(centre), "radius": r,
                "label": self.label, "label_at": _rounded(centre + [r, 0, 0]),
                "color": self.color}, [centre - r, centre + r]

    def describe(self):
        around = f"around {self.label} at" if self.label else "centred at"
        return (f"a sphere of radius {self.radius:g} m {around} "
                f"{_coordinates(_point(self.centre, 'Sphere.centre'))}")


@dataclass
class Segment:
    """A straight line segment between two points."""
    start: object
    end: object
    label: str = ""
    color: str = "purple"
    kind: ClassVar[str] = "segment"

    def to_data(self):
        a, b = _point(self.start, "Segment.start"), _point(self.end, "Segment.end")
        return {"kind": self.kind, "start": _rounded(a), "end": _rounded(b),
                "label": self.label, "label_at": _rounded(b), "color": self.color}, [a, b]

    def describe(self):
        return (f"{self.label or 'a segment'} from "
                f"{_coordinates(_point(self.start, 'Segment.start'))} to "
                f"{_coordinates(_point(self.end, 'Segment.end'))}")


#: The scene types; the player has one builder for each ``kind``.
SCENE_TYPES = (Target, Plane, Box, Sphere, Segment)


def _coordinates(point):
    return "(" + ", ".join(f"{x + 0.0:.3g}" for x in np.round(point, 12)) + ") m"


# ------------------------------------------------------------------ plot --

@dataclass
class Plot:
    """Time series drawn in a small plot under the 3D view, against the
    simulated time, with a cursor at the frame shown.

    :param label: the y axis, with its unit, such as ``"distance to the wall [m]"``.
    :param series: ``{name: values}``, one value at every stored sample (as
        many as the replay's times), such as the distance to each wall.
    :param marks: ``{label: value}``: horizontal lines, such as a limit or a
        safe distance.
    :param y_range: ``(low, high)`` shown; by default every value and mark.
        Values outside are cut off at the plot's edge (they are stored whole).
    :param colors: ``{name: colour}`` for some series; the others take
        ``PLOT_COLOURS`` in order.
    """
    label: str
    series: dict
    marks: dict = field(default_factory=dict)
    y_range: tuple = None
    colors: dict = field(default_factory=dict)

    def _checked(self, samples):
        """(shape shared by every run of a sweep, values as an array)."""
        if not isinstance(self.label, str) or not self.label.strip():
            raise ValueError("Plot.label must name the plotted quantity and its unit, "
                             "such as 'distance to the wall [m]'.")
        if not isinstance(self.series, dict) or not self.series:
            raise ValueError("Plot.series must be a dict {name: values} with at least "
                             "one series, such as {'top wall': distances}.")
        values = []
        for name, series in self.series.items():
            array = np.asarray(series, dtype=float)
            if array.shape != (samples,):
                raise ValueError(
                    f"Plot series {name!r} must have one value per stored sample, "
                    f"{samples} values; got shape {array.shape}. Compute it at every "
                    f"sample time, next to q.")
            if not np.all(np.isfinite(array)):
                raise ValueError(f"Plot series {name!r} holds NaN or infinite values.")
            values.append(array)
        marks = [{"label": str(label), "value": float(value)} for label, value in self.marks.items()]
        if not all(math.isfinite(mark["value"]) for mark in marks):
            raise ValueError(f"Plot.marks must be finite numbers; got {self.marks}.")
        if self.y_range is not None:
            low, high = (float(x) for x in self.y_range)
            if not low < high:
                raise ValueError(f"Plot.y_range must be (low, high) with low < high; "
                                 f"got {self.y_range}.")
        unknown = set(self.colors) - set(self.series)
        if unknown:
            raise ValueError(f"Plot.colors names series that are not in Plot.series: "
                             f"{sorted(unknown)}.")
        palette = iter(c for c in PLOT_COLOURS if c not in self.colors.values())
        colours = [self.colors.get(name) or next(palette, "grey") for name in self.series]
        shape = {"label": self.label, "series": [str(name) for name in self.series],
                 "colors": colours, "marks": marks,
                 "y_range": None if self.y_range is None else [float(x) for x in self.y_range]}
        return shape, np.array(values)


# ----------------------------------------------------------------- robot --

def frame_poses(robot, q):
    """The poses drawn for ``robot`` at ``q``, in order.

    The reference frame, the frame of each joint, then the effector. Links
    join consecutive poses; joint cylinders sit on the reference frame and
    on each joint frame but the last (the axis of joint i + 1 is the z axis
    of pose i). The true joint frames are ``reference * raw_fkm(q, i)``: the
    last ``fkm(q, i)`` already includes the effector.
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


def pose_rows(poses):
    """(x, y, z, qw, qx, qy, qz) of each pose: position and rotation."""
    return np.array([np.concatenate((vec4(translation(x))[1:], vec4(P(x)))) for x in poses])


def _check_inputs(robot, times, q_samples, frame_period, camera, scene):
    if camera not in CAMERAS:
        raise ValueError(f"camera must be one of {list(CAMERAS)}; got {camera!r}.")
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
    if not np.all(np.isfinite(q_samples)):
        raise ValueError("q_samples holds NaN or infinite values: the simulation diverged.")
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
    for item in scene:
        if not isinstance(item, SCENE_TYPES):
            names = ", ".join(t.__name__ for t in SCENE_TYPES)
            raise TypeError(f"scene must be a list of {names} from robots.replay; "
                            f"got {item!r}.")
    return times, q_samples, int(round(stride))


def _marker_radius(scene, joint_radius):
    """Dots of targets: half a joint's radius, and small enough that the
    nearest two points of the scene (targets, centres) stay apart."""
    points = [_point(item.position, "Target.position") for item in scene if isinstance(item, Target)]
    points += [_point(item.centre, "Sphere.centre") for item in scene if isinstance(item, Sphere)]
    gaps = [np.linalg.norm(a - b) for k, a in enumerate(points) for b in points[k + 1:]]
    gaps = [g for g in gaps if g > 1e-9]
    return float(min([0.5 * joint_radius] + [0.25 * g for g in gaps]))


def _nice_step(length):
    """A round grid spacing (1, 2 or 5 times a power of ten) near length / 8."""
    raw = max(length, 1e-6) / 8
    power = 10 ** np.floor(np.log10(raw))
    return float(min((m * power for m in (1, 2, 5, 10)), key=lambda s: abs(s - raw)))


@lru_cache(maxsize=1)
def library_source():
    """three.js and the player, as one script (what a page loads once).

    The player's parts (``LIBRARY_FILES`` after the bundle) share one
    function's scope. Run twice on one page (two outputs in JupyterLab), the
    first run is kept.
    """
    three, *parts = ((VIEWER / name).read_text(encoding="utf-8") for name in LIBRARY_FILES)
    body = "\n".join(parts)
    return (f"if (!window.DQ8_THREE) {{\n{three}\n}}\n"
            f"(function () {{\n\"use strict\";\nif (window.DQ8Replay) return;\n"
            f"const T = window.DQ8_THREE;\n{body}\n}})();\n")


@lru_cache(maxsize=1)
def packed_library():
    """The library deflated and in base64 (a third of its size), as a cell
    output carries it: the browser inflates it (DecompressionStream) and runs it."""
    return base64.b64encode(zlib.compress(library_source().encode("utf-8"), 9)).decode("ascii")


def _library_script():
    return (f'<script class="{LIBRARY_MARKER}">(function () {{\n'
            f'if (window.DQ8Replay || window.DQ8ReplayLoading || typeof DecompressionStream === "undefined") return;\n'
            f'window.DQ8ReplayLoading = true;\n'
            f'const bytes = Uint8Array.from(atob("{packed_library()}"), (c) => c.charCodeAt(0));\n'
            f'new Response(new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate")))'
            f'.text().then((source) => (0, eval)(source));\n'
            f'}})();</script>\n')


# A notebook carries the player once: in the first replay a kernel shows, and
# again when that cell runs again (its output replaced). Other replays wait
# for it (window.DQ8ReplayWaiting) and, if it never comes (that output
# cleared), say what to do. Colab shows each output in a page of its own, so
# there every replay carries it.
_carrier = None          # (cell id, execution count) of the replay that carried it


def _notebook_cell():
    """(cell id or None, execution count) of the running cell; None outside IPython."""
    try:
        from IPython import get_ipython
    except ImportError:
        return None
    shell = get_ipython()
    if shell is None:
        return None
    kernel = getattr(shell, "kernel", None)
    parent = {}
    if kernel is not None and hasattr(kernel, "get_parent"):
        parent = kernel.get_parent() or {}
    elif hasattr(shell, "parent_header"):
        parent = shell.parent_header or {}
    cell = (parent.get("metadata") or {}).get("cellId")
    return (cell, shell.execution_count)


def _carries_library():
    global _carrier
    current = _notebook_cell()
    if current is None or "google.colab" in sys.modules:
        return True
    carries = (_carrier is None
               or (current[0] is not None and current[0] == _carrier[0] and current[1] != _carrier[1]))
    if carries:
        _carrier = current
    return carries


# ------------------------------------------------------- one run's poses --

@dataclass
class Run:
    """One run, built: its poses and what every run of a sweep must share.

    ``rows`` holds (x, y, z, qw, qx, qy, qz) of every drawn pose at every
    shown frame, ``tip`` the tip's position at every stored sample,
    ``series`` the plot's values (series x samples) or None. ``shared`` is
    everything else the data says about it; runs can share one replay only
    when their ``shared`` are equal.
    """
    rows: np.ndarray
    tip: np.ndarray
    series: object
    description: str
    shared: dict
    extent: tuple          # (low, high): every drawn point of the run and the scene
    alt_parts: dict        # what the text alternative says


#: What a difference in ``Run.shared`` means, for the error a sweep gives.
_SHARED_MEANING = {
    "frames": "another length (frames)", "samples": "another length (stored samples)",
    "t0": "another start time", "interval_ms": "another frame period",
    "sample_ms": "another sampling time", "pose_count": "another robot",
    "joint_poses": "another robot", "tool": "another robot (tool)",
    "sizes": "another robot (link lengths)", "scene": "another scene",
    "camera": "another camera", "title": "another title", "plot": "another plot",
}


def build_run(robot, times, q_samples, *, scene=(), camera="top", title="",
              frame_period=0.04, description="", frame_length=None,
              joint_radius=None, plot=None):
    """One stored trajectory, checked and turned into drawn poses (a :class:`Run`).

    The arguments are those of :func:`replay_robot`.
    """
    scene = list(scene)
    times, q_samples, stride = _check_inputs(robot, times, q_samples, frame_period,
                                             camera, scene)
    if plot is not None and not isinstance(plot, Plot):
        raise TypeError(f"plot must be a robots.replay.Plot; got {plot!r}.")
    shape, series = plot._checked(len(times)) if plot is not None else (None, None)
    shown = range(0, len(times), stride)
    rows = np.array([pose_rows(frame_poses(robot, q_samples[k])) for k in shown])
    frames, pose_count, _ = rows.shape
    n = robot.get_dim_configuration_space()
    tip = np.array([vec4(translation(robot.fkm(q)))[1:] for q in q_samples])

    origins = rows[:, :, :3]
    arm_length = float(np.linalg.norm(np.diff(origins[0], axis=0), axis=1).sum())
    joint_radius = joint_radius or 0.017 * arm_length
    frame_length = frame_length or 0.06 * arm_length
    has_tool = bool(np.linalg.norm(origins[0, -1] - origins[0, -2]) > 1e-9)
    scene_data, scene_points = [], []
    for item in scene:
        data, points = item.to_data()
        scene_data.append(data)
        scene_points += list(points)
    everything = np.vstack([origins.reshape(-1, 3), tip, *(np.atleast_2d(p) for p in scene_points)])
    tau = float(times[1] - times[0])
    shared = {
        "title": title, "camera": camera, "frames": frames,
        "interval_ms": 1000.0 * stride * tau, "t0": float(times[0]), "samples": len(times),
        "sample_ms": 1000.0 * tau, "pose_count": pose_count, "joint_poses": list(range(n)),
        "tool": has_tool,
        "sizes": {"joint_radius": joint_radius, "joint_height": 2.5 * joint_radius,
                  "link_radius": 0.3 * joint_radius, "tool_radius": 0.45 * joint_radius,
                  "frame_length": frame_length, "marker": _marker_radius(scene, joint_radius)},
        "scene": scene_data, "plot": shape,
    }
    alt_parts = {"joints": n, "duration": float(times[shown[-1]] - times[0]),
                 "description": description.strip().rstrip("."),
                 "scene": "; ".join(item.describe() for item in scene)}
    return Run(rows=rows, tip=tip, series=series, description=description.strip(),
               shared=shared, extent=(everything.min(axis=0), everything.max(axis=0)),
               alt_parts=alt_parts)


# ------------------------------------------------------- runs to the data --

def _codes(values, offset, step):
    """uint16 codes of values = offset + step * code (where step is 0, all
    values equal offset: code 0)."""
    scaled = (values - offset) / np.where(np.asarray(step) > 0, step, 1.0)
    return np.clip(np.rint(scaled), 0, CODES).astype("<u2")


def _packed(codes):
    """uint16 codes, little-endian, deflated (zlib, level 9), in base64."""
    raw = np.ascontiguousarray(codes, dtype="<u2").tobytes()
    return base64.b64encode(zlib.compress(raw, 9)).decode("ascii")


def _view(camera, low, high):
    """The default view: where the camera is and how much it shows."""
    centre, extent = (low + high) / 2, high - low
    radius = max(1e-3, float(np.linalg.norm(extent)) / 2)
    direction = np.array(_DIRECTIONS[camera]) / np.linalg.norm(_DIRECTIONS[camera])
    if camera == "oblique":
        distance = radius / math.sin(math.radians(_FOV_DEG / 2)) * 1.02
        return {"projection": "perspective", "target": _rounded(centre),
                "position": _rounded(centre + distance * direction),
                "half_height": None, "fov": _FOV_DEG,
                "near": round(radius / 100, 6), "far": round(radius * 100, 6)}
    across = (extent[0], extent[1]) if camera == "top" else (extent[0], extent[2])
    return {"projection": "orthographic", "target": _rounded(centre),
            "position": _rounded(centre + 4 * radius * direction),
            "half_height": round(0.55 * max(across[1], across[0] * 3 / 4), 6), "fov": None,
            "near": round(-radius * 50, 6), "far": round(radius * 50, 6)}


def _pixel_m(view):
    """Metres per CSS pixel at the default view, VIEW_WIDTH_PX wide (4:3), at
    the nearest point of the scene for a perspective view."""
    height_px = VIEW_WIDTH_PX * 3 / 4
    if view["projection"] == "orthographic":
        return 2 * view["half_height"] / height_px
    target, position = np.array(view["target"]), np.array(view["position"])
    distance = float(np.linalg.norm(position - target))
    radius = distance * math.sin(math.radians(view["fov"] / 2)) / 1.02
    return 2 * (distance - radius) * math.tan(math.radians(view["fov"] / 2)) / height_px


def encode(runs, parameter=None):
    """The replay's data (the module's table) for one run or a sweep's runs.

    :param runs: :class:`Run` objects whose ``shared`` are equal.
    :param parameter: None, or the sweep's {name, unit, values, labels, initial}.
    """
    shared = runs[0].shared
    sizes = shared["sizes"]
    low = np.min([run.extent[0] for run in runs], axis=0)
    high = np.max([run.extent[1] for run in runs], axis=0)
    margin = 0.05 * float(np.max(high - low)) + sizes["joint_radius"]
    low, high = low - margin, high + margin
    step = _nice_step(float(np.max((high - low)[:2])))
    grid_low = np.floor(low[:2] / step) * step
    grid_high = np.ceil(high[:2] / step) * step

    # One offset and step per axis for the whole replay, so that switching
    # runs never moves what stands still.
    positions = np.vstack([np.vstack([run.rows[:, :, :3].reshape(-1, 3), run.tip]) for run in runs])
    position_offset = positions.min(axis=0)
    position_step = (positions.max(axis=0) - position_offset) / CODES
    rotation_offset, rotation_step = -1.0, 2.0 / CODES
    # Half a step on each axis, and the rotation's error (at most four half
    # steps, in radians) times the farthest point a pose carries.
    reach = max(sizes["frame_length"], math.hypot(sizes["joint_radius"], sizes["joint_height"] / 2))
    max_error = float(np.linalg.norm(position_step / 2) + reach * 4 * (rotation_step / 2))

    plot = None
    if shared["plot"] is not None:
        values = np.concatenate([run.series.ravel() for run in runs])
        marks = [mark["value"] for mark in shared["plot"]["marks"]]
        series_offset = float(values.min())
        series_step = float(values.max() - series_offset) / CODES
        y_range = shared["plot"]["y_range"]
        if y_range is None:
            shown = np.r_[values, marks]
            pad = 0.05 * (shown.max() - shown.min()) or 1.0
            y_range = [float(shown.min() - pad), float(shown.max() + pad)]
        plot = {key: shared["plot"][key] for key in ("label", "series", "colors", "marks")}
        plot |= {"range": y_range, "offset": series_offset, "step": series_step}

    def encoded(run):
        poses = np.concatenate([_codes(run.rows[:, :, :3], position_offset, position_step),
                                _codes(run.rows[:, :, 3:], rotation_offset, rotation_step)],
                               axis=2)
        series = "" if plot is None else _packed(_codes(run.series, plot["offset"], plot["step"]))
        return {"poses": _packed(poses), "path": _packed(_codes(run.tip, position_offset, position_step)),
                "series": series, "description": run.description}

    view = _view(shared["camera"], low, high)
    return {
        "version": DATA_VERSION, "title": shared["title"], "alt": _alt(runs[0], parameter),
        "camera": shared["camera"], "frames": shared["frames"],
        "interval_ms": shared["interval_ms"], "t0": shared["t0"],
        "samples": shared["samples"], "sample_ms": shared["sample_ms"],
        "pose_count": shared["pose_count"], "joint_poses": shared["joint_poses"],
        "tool": shared["tool"], "sizes": sizes,
        "bounds": [_rounded(low), _rounded(high)],
        "grid": {"step": step, "min": _rounded(grid_low), "max": _rounded(grid_high),
                 "z": round(float(min(low[2] + margin, 0.0)), 6)},
        "view": view,
        "encoding": {"position_offset": [float(x) for x in position_offset],
                     "position_step": [float(x) for x in position_step],
                     "rotation_offset": rotation_offset, "rotation_step": rotation_step,
                     "max_error_m": max_error},
        "scene": shared["scene"], "parameter": parameter, "plot": plot,
        "runs": [encoded(run) for run in runs],
    }


def _alt(run, parameter):
    parts, shared = run.alt_parts, run.shared
    title = shared["title"]
    text = (f"{title + ': ' if title else ''}3D replay of a {parts['joints']}-joint robot arm"
            f"{' with its tool' if shared['tool'] else ''}, "
            f"{parts['duration']:g} s of simulated motion")
    if parameter is not None:
        values = _and(parameter["labels"])
        unit = f" {parameter['unit']}" if parameter["unit"] else ""
        name = _spoken(parameter["name"])
        text += (f", in {len(parameter['labels'])} runs, one for each value of {name}: "
                 f"{values}{unit}; the slider {name} picks the run")
    elif parts["description"]:
        text += f". {parts['description']}"
    text += f". The tip's path is drawn{'; the scene: ' + parts['scene'] if parts['scene'] else ''}."
    if shared["plot"] is not None:
        plot = shared["plot"]
        marks = _and([f"{m['label']} at {m['value']:g}" for m in plot["marks"]])
        text += (f" Under the view, a plot of {plot['label']} against the simulated time: "
                 f"{_and(plot['series'])}{'; marked: ' + marks if marks else ''}.")
    return text


def _and(words):
    words = list(words)
    return ", ".join(words[:-1]) + " and " + words[-1] if len(words) > 1 else "".join(words)


def _spoken(name):
    """A parameter's name as read aloud: no subscript underscore."""
    return name.replace("_", "")


def write_html(data, library=True):
    """The HTML output of a replay: the player (inline, packed; without it
    when ``library`` is false: another output of the page carries it), its
    description, its keys, its data, and the call that starts it."""
    frames, interval_ms = data["frames"], data["interval_ms"]
    duration = (frames - 1) * interval_ms / 1000
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    runs = len(data["runs"])
    keys = ("With the view focused: arrow keys turn it, Shift and the arrow keys pan, "
            "+ and &minus; zoom, 0 resets it, Space plays or pauses, comma and period step. "
            "With the mouse: drag to turn, right-drag to pan, Ctrl+scroll (or click the view, then "
            "scroll) to zoom; scrolling alone scrolls the page. On a touch screen: two fingers "
            "turn and zoom the view, one scrolls the page.")
    shown = ""
    if data["parameter"] is not None:
        parameter = data["parameter"]
        name = _escape(_spoken(parameter["name"]))
        keys += f" The slider {name} picks the run; the time is kept."
        shown = (f' <span class="dq8-replay-run" aria-live="polite">'
                 f'{_escape(_run_sentence(data, parameter["initial"]))}</span>')
    return (
        f'<div class="dq8-replay" data-frames="{frames}" data-interval-ms="{interval_ms:g}" '
        f'data-duration-s="{duration:g}" data-camera="{data["camera"]}" data-runs="{runs}">\n'
        f'{_library_script() if library else ""}'
        f'<p class="dq8-replay-description" id="{_description_id(data)}">{_escape(data["alt"])} '
        f'{frames} frames, {interval_ms:g} ms apart, played in real time.{shown}</p>\n'
        f'<p class="dq8-replay-keys">{keys}</p>\n'
        f'<script type="application/json" class="dq8-replay-data">{payload}</script>\n'
        f'<p class="dq8-replay-waiting" hidden>This replay\'s player comes with the first replay '
        f'of this notebook, whose output is not on the page. Run that cell again (or the whole '
        f'notebook) to draw this one.</p>\n'
        f'<script>{MOUNT}</script>\n'
        f'</div>')


# Starts the replay whose last element it is, now or once the player has come.
MOUNT = ("(function (root) { if (window.DQ8Replay) { DQ8Replay.mount(root); return; } "
         "(window.DQ8ReplayWaiting = window.DQ8ReplayWaiting || []).push(root); "
         "setTimeout(() => { const waiting = root.querySelector('.dq8-replay-waiting'); "
         "if (waiting && !root.dq8Started) waiting.hidden = false; }, 5000); "
         "})(document.currentScript.parentElement);")


def _run_sentence(data, index):
    """"Shown: name = value unit. The run's description." (the player writes
    the same sentence when the slider moves)."""
    parameter = data["parameter"]
    unit = f" {parameter['unit']}" if parameter["unit"] else ""
    sentence = f"Shown: {_spoken(parameter['name'])} = {parameter['labels'][index]}{unit}."
    description = data["runs"][index]["description"]
    return f"{sentence} {description}" if description else sentence


def _description_id(data):
    # Deterministic, and different for different replays on one page.
    text = "".join(run["poses"] for run in data["runs"]) + data["title"]
    return f"dq8-replay-{zlib.crc32(text.encode('ascii', 'replace')):08x}"


def _escape(text):
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


# ---------------------------------------------------------------- replay --

class RobotReplay:
    """An interactive 3D replay and the numbers that describe it.

    Displaying the object in a notebook shows the player (``_repr_html_``).
    """

    def __init__(self, runs, parameter=None, build_seconds=0.0):
        self.runs = list(runs)
        self.parameter = parameter
        self.data = encode(self.runs, parameter)
        self.frame_count = self.data["frames"]
        self.interval_ms = self.data["interval_ms"]
        self.simulated_duration = runs[0].alt_parts["duration"]
        self.build_seconds = build_seconds

    @cached_property
    def html(self):
        return write_html(self.data)

    @property
    def data_bytes(self):
        """Size of the replay's own data (poses, path, series, scene), in bytes."""
        return len(json.dumps(self.data, separators=(",", ":")).encode("utf-8"))

    @property
    def embedded_bytes(self):
        """Size of the whole HTML output, the player library included."""
        return len(self.html.encode("utf-8"))

    @property
    def pixel_m(self):
        """Metres per pixel at the default view (the player VIEW_WIDTH_PX wide)."""
        return _pixel_m(self.data["view"])

    def _repr_html_(self):
        # In a notebook, the first replay carries the player (_carries_library).
        return self.html if _carries_library() else write_html(self.data, library=False)

    def __repr__(self):
        runs = "" if self.parameter is None else \
            f"{len(self.runs)} runs of {self.parameter['name']}, "
        return (f"RobotReplay({runs}{self.frame_count} frames, "
                f"{self.interval_ms:g} ms apart, "
                f"{self.simulated_duration:.2f} s simulated)")


def _check_size(replay, limit, advice):
    if replay.data_bytes > limit:
        raise ValueError(
            f"The replay's data is {replay.data_bytes / 1000:.0f} kB, over "
            f"{limit / 1000:g} kB ({len(replay.runs)} run(s) of {replay.frame_count} frames "
            f"of {replay.data['pose_count']} poses). {advice}")
    return replay


def replay_robot(robot, times, q_samples, *, scene=(), camera="top", title="",
                 frame_period=0.04, description="", frame_length=None,
                 joint_radius=None, plot=None, max_data_bytes=MAX_DATA_BYTES):
    """A stored joint trajectory as an interactive 3D replay.

    :param robot: the ``DQ_SerialManipulator`` that produced the trajectory
        (with the same effector: a non-identity effector is drawn as the tool).
    :param times: the sample times [s], evenly spaced by the sampling time.
    :param q_samples: one joint vector per sample time, shape (samples, n).
    :param scene: what does not move: :class:`Target`, :class:`Plane`,
        :class:`Box`, :class:`Sphere`, :class:`Segment`. The tip's path is
        always drawn.
    :param camera: the view it opens with: ``"top"`` or ``"front"``
        (orthographic), or ``"oblique"`` (perspective, arm and scene in view).
    :param title: shown in the view's corner.
    :param frame_period: simulated time between frames [s], a whole multiple
        of the sampling time. The frame at simulated time t is shown t
        seconds after Play: real time.
    :param description: a sentence for the text alternative (what the motion
        shows); the robot, the duration and the scene are added to it. In a
        sweep, the sentence of the run shown.
    :param frame_length: length of each frame's axes [m]; ``joint_radius``
        the radius of each joint cylinder [m]. Both default to a fraction of
        the arm's length.
    :param plot: a :class:`Plot` of time series drawn under the view.
    :param max_data_bytes: the replay's data may not be larger.
    :returns: a :class:`RobotReplay`.
    """
    started = time.perf_counter()
    run = build_run(robot, times, q_samples, scene=scene, camera=camera, title=title,
                    frame_period=frame_period, description=description,
                    frame_length=frame_length, joint_radius=joint_radius, plot=plot)
    replay = RobotReplay([run])
    replay.build_seconds = time.perf_counter() - started
    return _check_size(replay, max_data_bytes, "Use a larger frame_period.")


def replay_sweep(parameter, runs, *, unit="", initial=None, max_data_bytes=MAX_SWEEP_BYTES):
    """Several runs of one scene, one for each value of a parameter, as one
    replay with a slider that picks the run (and keeps the time shown).

    :param parameter: the parameter's name, as the slider's label shows it
        (``"η_d"``; ``_`` starts a subscript).
    :param runs: ``{value: replay}``: for each value, the replay of its run
        (from :func:`replay_robot`, each with the same robot, times, scene,
        camera, title and plot, and its own ``description``).
    :param unit: the parameter's unit, such as ``"1/s"``.
    :param initial: the value shown first; by default the smallest.
    :param max_data_bytes: the sweep's data, all runs included, may not be larger.
    :returns: a :class:`RobotReplay`.
    """
    started = time.perf_counter()
    if not isinstance(parameter, str) or not parameter.strip():
        raise ValueError(f"parameter must name the swept parameter, such as 'η_d'; "
                         f"got {parameter!r}.")
    if not isinstance(runs, dict) or len(runs) < 2:
        raise ValueError("runs must be a dict {value: replay_robot(...)} with at least two "
                         "runs, one for each value of the parameter.")
    for value in runs:
        if not isinstance(value, Real) or isinstance(value, bool) or not math.isfinite(value):
            raise ValueError(f"the runs' keys must be the parameter's values, finite "
                             f"numbers; got {value!r}.")
    for value, replay in runs.items():
        if not isinstance(replay, RobotReplay) or len(replay.runs) != 1:
            raise TypeError(f"the run for {parameter} = {value:g} must be one replay from "
                            f"replay_robot(...); got {replay!r}.")
    values = sorted(runs)
    labels = [f"{value:g}" for value in values]
    if len(set(labels)) < len(labels):
        raise ValueError(f"two values of {parameter} read the same: {labels}.")
    if initial is None:
        initial = values[0]
    if initial not in runs:
        raise ValueError(f"initial must be one of the values of {parameter}, {labels}; "
                         f"got {initial!r}.")
    built = [runs[value].runs[0] for value in values]
    reference = built[0].shared
    for value, run in zip(values, built):
        different = [key for key in reference if run.shared[key] != reference[key]]
        if different:
            what = "; ".join(dict.fromkeys(_SHARED_MEANING[key] for key in different))
            details = ", ".join(f"{key} {run.shared[key]!r} instead of {reference[key]!r}"
                                for key in different if key in ("frames", "samples", "camera",
                                                                 "title", "interval_ms"))
            raise ValueError(
                f"the run for {parameter} = {value:g} has {what} than the run for "
                f"{parameter} = {values[0]:g}{': ' + details if details else ''}. A sweep "
                f"switches between runs of the same robot and scene, sampled at the same "
                f"times: build every run with the same arguments but its q_samples, "
                f"plot values and description.")
    swept = {"name": parameter, "unit": unit, "values": [float(v) for v in values],
             "labels": labels, "initial": values.index(initial)}
    replay = RobotReplay(built, swept)
    replay.build_seconds = sum(runs[v].build_seconds for v in values) + time.perf_counter() - started
    return _check_size(replay, max_data_bytes,
                       "Use fewer runs or a larger frame_period.")
