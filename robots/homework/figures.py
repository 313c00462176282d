"""The figures a part's script writes, judged: does each saved figure show,
curve for curve, what the grader's own run shows?

What a script saved comes from its run (``runner.run_script``): the PNG
files it wrote and, for every ``savefig``, the y values of every curve of
every axes. The signals to compare them with come from the caller: the
grader computes them from its own run of the task with the parameters the
script was given (``criteria.py``), the self-check from the runs of the
grader's loop that ``make starter`` stored; both through :func:`signals`.
Plain numpy; the students' self-check carries this module as it is.
"""
import numpy as np

#: A curve may be drawn in metres or in millimetres.
UNITS = (1.0, 1e3)


def signals(tips, targets, steps_per_target, faces=None, shaft_distance=None, radius=None):
    """What a part's figures must show for one run: {what a figure shows:
    [(name, signal per sample)]}, from the run's own signals.

    :param tips: (N, 3) the tool tip at each sample [m].
    :param targets: (S, 3) the targets, each tracked for ``steps_per_target``
        samples, the last to the end.
    :param faces: part 1: [(face name, the tip's signed distance to it per sample)].
    :param shaft_distance: part 2: the shaft line's distance to the sphere's
        centre per sample, and ``radius`` the sphere's [m].
    """
    tracked = np.minimum(np.arange(len(tips)) // steps_per_target, len(targets) - 1)
    error = np.asarray(tips) - np.asarray(targets)[tracked]
    found = {"task error": [(f"the task error's {axis} component", error[:, n])
                            for n, axis in enumerate("xyz")]
             + [("the task error's norm", np.linalg.norm(error, axis=1))]}
    if faces is not None:
        found["faces"] = [(f"face {name}", distance) for name, distance in faces]
    if shaft_distance is not None:
        found["shaft distance"] = [("the shaft's distance to the centre", shaft_distance),
                                   ("the shaft's distance to the sphere",
                                    shaft_distance - radius)]
    return found


def shows(curve, signal, points, tolerance):
    """Whether ``curve`` (y values, None for a gap) draws ``signal`` (one
    value per sample; a curve of one fewer point is compared to its start):
    at least ``points`` points, within ``tolerance`` of the signal's largest
    magnitude at every point, in m or mm."""
    try:
        y = np.array([np.nan if v is None else v for v in curve], dtype=float)
    except (TypeError, ValueError, OverflowError):
        return False
    if (y.ndim != 1 or len(y) < points or len(y) not in (len(signal), len(signal) - 1)
            or not np.isfinite(y).all()):
        return False
    for unit in UNITS:
        expected = unit * signal[:len(y)]
        allowed = tolerance * max(np.abs(expected).max(), 1e-6 * unit)
        if np.abs(y - expected).max() <= allowed:
            return True
    return False


def curves_shown(axes, wanted, points, tolerance):
    """Per axes that draws any, the names of the signals of ``wanted``
    ([(name, signal)]) that one of its curves draws."""
    matched = []
    for curves in axes:
        if not isinstance(curves, list):
            continue
        found = {name for name, signal in wanted
                 if any(isinstance(curve, list) and shows(curve, signal, points, tolerance)
                        for curve in curves)}
        if found:
            matched.append(found)
    return matched


def judge_figure(figure, axes, signals, points, tolerance):
    """(passed, text) for one figure: its plots against ``signals``
    ({what it shows: [(name, signal)]})."""
    wanted = signals[figure.shows]
    matched = curves_shown(axes, wanted, points, tolerance)
    shown = set().union(*matched) if matched else set()
    needs_all = figure.shows == "faces"
    if len(matched) >= figure.curves and (not needs_all or len(shown) == len(wanted)):
        return True, f"{figure.name} ({len(matched)} plot(s) showing {figure.what})"
    what = (f"{len(matched)} plot(s) draw {figure.what} as the grader's own run computes it "
            f"with the parameters your script was given, it needs {figure.curves}")
    if needs_all and len(shown) < len(wanted):
        what += " (one per face; not shown: " + ", ".join(
            name for name, _ in wanted if name not in shown) + ")"
    return False, (f"{figure.name}: {what} (a curve of one point per sample, within "
                   f"{tolerance:.0%} of its largest value, in m or mm; lines, steps or "
                   f"scatter points)")


def saved_axes(saved, files, name):
    """The axes saved for the file ``name``: matched by the name savefig was
    given, else by the file's bytes (a figure saved into a file object or a
    BytesIO and then written)."""
    if not isinstance(saved, dict):
        return None
    axes = saved.get(name)
    if axes is None and isinstance(files.get(name), dict):
        axes = saved.get(f"sha256:{files[name].get('sha256')}")
    return axes if isinstance(axes, list) else None


def judge_part(part, values, signals, points, tolerance, parameters, other=None):
    """(passed, text) for the figures of one part's script.

    :param values: what its run answered: {"saved": ..., "files": ...}.
    :param signals: what the figures must show, from the grader's run with
        ``parameters`` (the --gain, --damping, --vfi-gain the script got).
    :param other: the same for another run (the submission's own DEFAULTS),
        to name the mistake of a script that ignores its command line.
    """
    saved = values.get("saved", {}) if isinstance(values, dict) else {}
    files = values.get("files", {}) if isinstance(values, dict) else {}
    files = files if isinstance(files, dict) else {}
    problems, written = [], []
    for figure in part.figures:
        found = files.get(figure.name)
        if not isinstance(found, dict) or not found.get("size"):
            problems.append(f"{figure.name} was not written")
            continue
        if not found.get("png"):
            problems.append(f"{figure.name} is not a PNG image")
            continue
        axes = saved_axes(saved, files, figure.name)
        if axes is None:
            problems.append(f"{figure.name} was not written by matplotlib's savefig")
            continue
        passed, text = judge_figure(figure, axes, signals, points, tolerance)
        if passed:
            written.append(text)
            continue
        if other is not None and judge_figure(figure, axes, other, points, tolerance)[0]:
            text = (f"{figure.name} shows the run with your DEFAULTS, not with the "
                    f"parameters the script was given on its command line ({parameters}): "
                    f"make the script simulate with --gain, --damping and --vfi-gain")
        problems.append(text)
    if problems:
        return False, "; ".join(problems)
    return True, "wrote " + ", ".join(written) + f" (run with {parameters})"
