"""A replay on paper: a strip of keyframes drawn from the replay's own data.

A replay (``robots.replay``) plays in a WebGL view. Where there is none (a
PDF, a printed page, a browser without WebGL) the book shows this strip
instead: four to eight frames of the same motion, at the times that matter
(the start, the moment the plotted distance first comes near its limit, its
closest approach, the end), each labelled with its time, seen from the
player's own default view, in the player's light colours. Under the frames,
the replay's plot: the run's series with the key times marked, or, for a
sweep, every run's series overlaid and labelled by its parameter value.

It reads only the replay's data, the JSON object the player reads (its
fields are the table in ``robots/replay.py``), so what it draws is what the
player draws::

    from robots.keyframes import keyframe_strip
    png_bytes = keyframe_strip(data)      # data: the replay's JSON, as a dict

Drawn with matplotlib in 2D: every point is projected with the player's
camera (orthographic or perspective, up +z), links as thick lines, joints as
dots, the tool in its own colour, the scene's targets, planes, boxes,
spheres and segments, and the tip's path up to each frame.
"""
import base64
import io
import math
import zlib

import numpy as np

#: The player's light palette (robots/viewer/replay.js, PALETTES.light).
PALETTE = {
    "background": "#ffffff", "text": "#1f2328", "link": "#30363d", "joint": "#2f6fdf",
    "tool": "#9a6700", "grid": "#d0d7de", "path": "#8c959f",
    "orange": "#e16f24", "red": "#cf222e", "green": "#1a7f37", "blue": "#0969da",
    "purple": "#8250df", "grey": "#6e7781",
}
#: How many frames a strip shows, at most and at least.
MOST_FRAMES, FEWEST_FRAMES = 6, 4
#: Print resolution of the strip [dots per inch] and its width [inch]: the
#: text width of an A4 or letter page.
DPI, WIDTH_IN = 200, 6.3


def colour(name):
    return PALETTE.get(name, name)


# ------------------------------------------------------------ the data --

def _unpack(text):
    """The uint16 codes of a packed field (base64 of zlib-deflated LE codes)."""
    if not text:
        return np.zeros(0, dtype="<u2")
    return np.frombuffer(zlib.decompress(base64.b64decode(text)), dtype="<u2")


def decode_run(data, index):
    """One run's poses (frames x poses x 7), tip path (samples x 3) and series
    (series x samples), as the player decodes them."""
    encoding, run = data["encoding"], data["runs"][index]
    codes = _unpack(run["poses"]).reshape(data["frames"], data["pose_count"], 7)
    offset = np.array(encoding["position_offset"] + [encoding["rotation_offset"]] * 4)
    step = np.array(encoding["position_step"] + [encoding["rotation_step"]] * 4)
    poses = offset + step * codes
    path = (np.array(encoding["position_offset"]) + np.array(encoding["position_step"])
            * _unpack(run["path"]).reshape(-1, 3))
    series = None
    if data["plot"] is not None:
        series = (data["plot"]["offset"] + data["plot"]["step"]
                  * _unpack(run["series"]).reshape(len(data["plot"]["series"]), -1))
    return poses, path, series


# ------------------------------------------------------- the key times --

def key_frames(data, series):
    """The frames a strip shows, each with why: [(frame, reason)], in order.

    The start and the end always; with a plot whose series has marks (a
    limit, a safe distance), the series' closest approach to a mark and the
    first sample near it (within a tenth of the way from the start's gap to
    the closest): the moment the constraint starts to act. Evenly spaced
    frames fill the strip to FEWEST_FRAMES or more.
    """
    frames = data["frames"]
    chosen = {0: "start", frames - 1: "end"}

    def frame_of_sample(sample):
        time = data["t0"] + sample * data["sample_ms"] / 1000
        return int(round((time - data["t0"]) * 1000 / data["interval_ms"]))

    marks = data["plot"]["marks"] if data["plot"] is not None else []
    if series is not None and marks:
        values = np.array([m["value"] for m in marks])
        gaps = np.abs(series[:, :, None] - values[None, None, :]).min(axis=2)
        which = int(np.argmin(gaps.min(axis=1)))
        gap = gaps[which]
        closest = int(np.argmin(gap))
        near = gap[0] - 0.9 * (gap[0] - gap[closest])
        first_near = int(np.argmax(gap <= near)) if gap[0] > gap[closest] else closest
        for sample, reason in ((first_near, "nearing the limit"),
                               (closest, "closest to the limit")):
            frame = min(frames - 1, max(0, frame_of_sample(sample)))
            chosen.setdefault(frame, reason)
    # Fill the strip, evenly, with frames not too close to those chosen.
    spacing = max(1, frames // (2 * MOST_FRAMES))
    for count in (MOST_FRAMES, 2 * MOST_FRAMES):
        for frame in np.linspace(0, frames - 1, count)[1:-1].round().astype(int):
            if len(chosen) < MOST_FRAMES and all(abs(int(frame) - other) > spacing
                                                 for other in chosen):
                chosen[int(frame)] = ""
    return sorted(chosen.items())


def time_of(data, frame):
    return data["t0"] + frame * data["interval_ms"] / 1000


# ------------------------------------------------------------ the view --

class Projection:
    """The player's default camera (data["view"]), up +z, onto the page."""

    def __init__(self, view):
        self.target = np.array(view["target"], float)
        position = np.array(view["position"], float)
        forward = self.target - position
        self.distance = float(np.linalg.norm(forward))
        self.forward = forward / self.distance
        right = np.cross(self.forward, [0.0, 0.0, 1.0])
        self.right = right / np.linalg.norm(right)
        self.up = np.cross(self.right, self.forward)
        self.position = position
        self.perspective = view["projection"] == "perspective"
        self.half_height = (math.tan(math.radians(view["fov"] / 2)) if self.perspective
                            else view["half_height"])

    def __call__(self, points):
        """Page coordinates (x right, y up) of points (n x 3): in metres at
        the target for an orthographic view, in units of the view's height
        for a perspective one."""
        relative = np.atleast_2d(points) - self.position
        x, y = relative @ self.right, relative @ self.up
        if self.perspective:
            depth = np.maximum(relative @ self.forward, 1e-9)
            return np.column_stack([x / depth, y / depth])
        return np.column_stack([x, y])

    def scale_at(self, point):
        """Page units per metre at a point (for radii)."""
        if not self.perspective:
            return 1.0
        return 1.0 / max(float((np.asarray(point) - self.position) @ self.forward), 1e-9)

    def limits(self):
        """The view's extent on the page, 4:3, centred on the target."""
        centre = self(self.target)[0]
        half_h = self.half_height
        return (centre[0] - half_h * 4 / 3, centre[0] + half_h * 4 / 3,
                centre[1] - half_h, centre[1] + half_h)


def _draw_scene(ax, data, project):
    from matplotlib.patches import Circle, Polygon
    for item in data["scene"]:
        kind, col = item["kind"], colour(item["color"])
        if kind == "target":
            (x, y), = project(item["at"])
            ax.plot(x, y, "o", color=col, markersize=3.5, zorder=5)
        elif kind == "segment":
            ends = project(np.array([item["start"], item["end"]]))
            ax.plot(ends[:, 0], ends[:, 1], color=col, linewidth=1.2, zorder=3)
        elif kind == "sphere":
            (x, y), = project(item["centre"])
            radius = item["radius"] * project.scale_at(item["centre"])
            ax.add_patch(Circle((x, y), radius, facecolor=col, alpha=0.22,
                                edgecolor=col, linewidth=0.8, zorder=1))
        elif kind == "plane":
            centre, u, v = (np.array(item[k], float) for k in ("centre", "u", "v"))
            a, b = item["size"][0] / 2, item["size"][1] / 2
            corners = project(np.array([centre + su * a * u + sv * b * v
                                        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))]))
            ax.add_patch(Polygon(corners, closed=True, facecolor=col, alpha=0.18,
                                 edgecolor=col, linewidth=0.9, zorder=1))
        elif kind == "box":
            centre, half = np.array(item["centre"], float), np.array(item["size"], float) / 2
            signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            corners = project(centre + signs * half)
            for i in range(8):
                for j in range(i + 1, 8):
                    if np.sum(signs[i] != signs[j]) == 1:   # an edge
                        ax.plot(corners[[i, j], 0], corners[[i, j], 1], color=col,
                                linewidth=0.8, zorder=1)


def _draw_robot(ax, data, project, pose_row, path):
    positions = project(pose_row[:, :3])
    count = data["pose_count"]
    if len(path) > 1:
        tip = project(path)
        ax.plot(tip[:, 0], tip[:, 1], color=colour("path"), linewidth=0.8, zorder=2)
    for i in range(count - 1):
        is_tool = data["tool"] and i + 2 == count
        ax.plot(positions[i:i + 2, 0], positions[i:i + 2, 1],
                color=colour("tool" if is_tool else "link"), linewidth=2.0 if is_tool else 2.6,
                solid_capstyle="round", zorder=4)
    joints = positions[data["joint_poses"]]
    ax.plot(joints[:, 0], joints[:, 1], "o", color=colour("joint"), markersize=3.2, zorder=6)


# ----------------------------------------------------------- the strip --

def strip_frames(data):
    """The frames and times the strip of data shows: [(frame, time, reason)]."""
    index = data["parameter"]["initial"] if data["parameter"] else 0
    _, _, series = decode_run(data, index)
    return [(frame, time_of(data, frame), reason) for frame, reason in key_frames(data, series)]


def keyframe_strip(data, caption_width=None):
    """The PNG bytes of the strip of one replay's data (a dict)."""
    import matplotlib
    from matplotlib.figure import Figure
    matplotlib.rcParams["svg.hashsalt"] = "dq8"   # deterministic output

    index = data["parameter"]["initial"] if data["parameter"] else 0
    poses, path, series = decode_run(data, index)
    chosen = key_frames(data, series)
    columns = min(len(chosen), 3 if len(chosen) > 4 else len(chosen))
    rows = math.ceil(len(chosen) / columns)
    panel_w = WIDTH_IN / columns
    plot_h = 1.8 if data["plot"] is not None else 0.0
    figure = Figure(figsize=(WIDTH_IN, rows * panel_w * 3 / 4 + plot_h + 0.1), dpi=DPI)
    figure.patch.set_facecolor(PALETTE["background"])
    project = Projection(data["view"])
    x0, x1, y0, y1 = project.limits()
    total_h = rows * panel_w * 3 / 4 + plot_h + 0.1
    samples_per_frame = data["interval_ms"] / data["sample_ms"]
    for k, (frame, reason) in enumerate(chosen):
        r, c = divmod(k, columns)
        bottom = (total_h - (r + 1) * panel_w * 3 / 4) / total_h
        ax = figure.add_axes([c / columns, bottom, 1 / columns, panel_w * 3 / 4 / total_h])
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xticks([])
        ax.set_yticks([])
        for side in ax.spines.values():
            side.set_color(PALETTE["grid"])
        _draw_scene(ax, data, project)
        shown = path[: int(round(frame * samples_per_frame)) + 1]
        _draw_robot(ax, data, project, poses[frame], shown)
        label = f"t = {time_of(data, frame):.2f} s" + (f"\n{reason}" if reason else "")
        ax.text(0.03, 0.97, label, transform=ax.transAxes, va="top", ha="left",
                fontsize=7, color=PALETTE["text"])
    if data["plot"] is not None:
        _draw_plot(figure, data, chosen, plot_h / total_h, index)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI, facecolor=PALETTE["background"],
                   metadata={"Software": None})
    return buffer.getvalue()


def _draw_plot(figure, data, chosen, height, shown_index):
    spec = data["plot"]
    total_h = figure.get_figheight()
    bottom, top = 0.38 / total_h, 0.08 / total_h     # room for the time axis' label
    ax = figure.add_axes([0.09, bottom, 0.88, height - bottom - top])
    times = data["t0"] + np.arange(data["samples"]) * data["sample_ms"] / 1000
    if data["parameter"] is None:
        _, _, series = decode_run(data, 0)
        for values, name, col in zip(series, spec["series"], spec["colors"]):
            ax.plot(times, values, color=colour(col), linewidth=1.1, label=name)
    else:
        parameter = data["parameter"]
        greys = np.linspace(0.15, 0.7, len(data["runs"]))
        styles = ["-", "--", ":", "-."]
        for index, label in enumerate(parameter["labels"]):
            _, _, series = decode_run(data, index)
            unit = f" {parameter['unit']}" if parameter["unit"] else ""
            name = parameter["name"].replace("_", "")
            for values in series[:1]:
                ax.plot(times, values, linewidth=1.6 if index == shown_index else 0.9,
                        linestyle=styles[index % len(styles)],
                        color=colour(spec["colors"][0]) if index == shown_index
                        else str(greys[index]), label=f"{name} = {label}{unit}")
    for mark in spec["marks"]:
        ax.axhline(mark["value"], color=PALETTE["grey"], linestyle="--", linewidth=0.8)
    for frame, _ in chosen:
        ax.axvline(time_of(data, frame), color=PALETTE["grid"], linewidth=0.8, zorder=0)
    ax.set_ylim(*spec["range"])
    ax.set_xlim(times[0], times[-1])
    ax.set_ylabel(spec["label"], fontsize=7)
    ax.set_xlabel("time [s]", fontsize=7, labelpad=1)
    ax.tick_params(labelsize=6.5)
    labelled = [line for line in ax.lines if not line.get_label().startswith("_")]
    ax.legend(fontsize=6, ncol=min(4, len(labelled)), loc="best", frameon=False)
