"""Runs one part of a homework submission for the grader, in its own process
(inside the sandbox): ``python -I -B runner.py REQUEST``.

REQUEST is a JSON file from ``robots.homework.grade``: the part (``model``,
``plane`` or ``sphere``), where the submission is, the limits, and the
inputs the grader chose (configurations, targets, a cube and a sphere of its
own). The runner first sets the limits (and, as root in the sandbox, becomes
an unprivileged user, so that the process limit holds), then imports the
submission's files (its folder first on the path; ``-I`` keeps this file's
folder off it) and calls what the homework names, one step at a time.

Each step's result (the values, or the exception and where the submission
raised it) is written to the record channel, a file descriptor the grader
opened before the run (its number is in the request), the moment
it is obtained, one JSON line per step; the runner ends with ``os._exit``,
so that no exit hook of the submission runs after it. It judges nothing:
the grader does, with its own kinematics, and a record written twice for a
step is refused as tampered with. Every exception of the submission is
caught and recorded, so a traceback in the output is one the submission
printed itself.

Only the standard library, numpy, dqrobotics and matplotlib: the runner is
copied into the sandbox alone, beside ``manifest.py`` (loaded by path).
"""
import errno
import importlib
import importlib.util
import json
import os
import resource
import runpy
import signal
import sys
import traceback
from pathlib import Path

class Channel:
    """The record: one JSON line per step, written as soon as it is known."""

    def __init__(self, fd):
        self.fd = fd

    def send(self, step, values=None, error=None):
        line = json.dumps({"step": step, "ok": error is None, "values": values,
                           "error": error}) + "\n"
        data = line.encode()
        while data:
            data = data[os.write(self.fd, data):]


def apply_limits(limits):
    """The limits of this process and of everything it starts."""
    resource.setrlimit(resource.RLIMIT_AS, (limits["memory"], limits["memory"]))
    resource.setrlimit(resource.RLIMIT_CPU, (limits["cpu"], limits["cpu"] + 5))
    resource.setrlimit(resource.RLIMIT_FSIZE, (limits["file_size"], limits["file_size"]))
    resource.setrlimit(resource.RLIMIT_NPROC, (limits["processes"], limits["processes"]))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    # No set-uid program may raise a privilege again (bwrap sets this too;
    # as an unprivileged user without bwrap only this does): a root process
    # started from the run would outlive the kill of the run's uid.
    import ctypes

    PR_SET_NO_NEW_PRIVS = 38
    if ctypes.CDLL(None, use_errno=True).prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_NO_NEW_PRIVS) failed")
    # A write past the file-size limit then fails with EFBIG, which the
    # record names, instead of killing the process without a word.
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)


def drop_privileges(uid):
    """Become ``uid`` (no groups): root's processes escape RLIMIT_NPROC."""
    os.setgroups([])
    os.setgid(uid)
    os.setuid(uid)


def limit_of(error):
    """Which limit an exception means, if any."""
    if isinstance(error, MemoryError):
        return "memory"
    if isinstance(error, OSError) and error.errno == errno.EFBIG:
        return "file_size"
    if isinstance(error, OSError) and error.errno == errno.EAGAIN:
        return "processes"
    return None


def describe(error, submission):
    """``{"error": "Type: message", "where": "file:line in function", "limit": ...}``."""
    if isinstance(error, SystemExit):
        text = (f"it stopped with: {error.code}" if isinstance(error.code, str)
                else f"it called sys.exit({error.code!r})")
    else:
        text = f"{type(error).__name__}: {error}"
    where = None
    for frame in reversed(traceback.extract_tb(error.__traceback__)):
        path = Path(frame.filename).resolve()
        if path.is_relative_to(submission):
            where = f"{path.relative_to(submission)}:{frame.lineno} in {frame.name}"
            break
    return {"error": text, "where": where, "limit": limit_of(error)}


class Steps:
    """Runs the steps of a part and records each one."""

    def __init__(self, channel, submission):
        self.channel, self.submission = channel, submission

    def __call__(self, name, function, convert=lambda value: value):
        """``function()``, recorded under ``name`` (``convert``-ed to JSON);
        None if it failed, with the failure recorded instead."""
        try:
            value = function()
            values = convert(value)
        except BaseException as error:  # noqa: BLE001 - a submission may raise anything
            self.channel.send(name, error=describe(error, self.submission))
            return None
        self.channel.send(name, values=values)
        return value


def floats(value):
    import numpy as np

    return np.asarray(value, dtype=float).tolist()


def vec8(x):
    from dqrobotics import vec8 as dq_vec8

    return dq_vec8(x)


def import_own_robots(submission):
    """The submission's ``robots`` package, never another."""
    import robots

    location = Path(getattr(robots, "__file__", None) or "").resolve()
    if not location.is_relative_to(submission):
        raise ImportError("`from robots import VS050RobotDH` found a robots package "
                          "that is not the submission's (the course's model): keep "
                          "the starter's robots folder")
    return robots


def grader_robot(spec):
    """The VS050 built from the homework's DH table, for the constraint checks."""
    import numpy as np
    from dqrobotics import E_, k_
    from dqrobotics.robot_modeling import DQ_SerialManipulatorDH

    rows = np.array(spec["dh"], dtype=float).T           # theta, d, a, alpha
    robot = DQ_SerialManipulatorDH(np.vstack([rows, np.zeros(6)]))
    robot.set_effector(1 + 0.5 * E_ * spec["shaft"] * k_)
    return robot


def point(p):
    from dqrobotics import i_, j_, k_

    return p[0] * i_ + p[1] * j_ + p[2] * k_


def run_model(request, step, submission):
    robots = step("import", lambda: import_own_robots(submission), lambda _: None)
    if robots is None:
        return
    robot = step("kinematics", lambda: robots.VS050RobotDH.kinematics(), lambda _: None)
    if robot is None:
        return
    step("dimension", lambda: int(robot.get_dim_configuration_space()))
    configurations = request["configurations"]
    step("fkm", lambda: [vec8(robot.fkm(q)) for q in configurations], floats)
    step("frames", lambda: [[vec8(robot.raw_fkm(q, i)) for i in range(6)]
                            for q in configurations], floats)


def simulated_q(simulation):
    if not hasattr(simulation, "q"):
        raise TypeError(f"simulate() returned a {type(simulation).__name__} without a "
                        f"q attribute (the joint positions)")
    return simulation.q


def run_part(request, step, submission, part):
    def load():
        import_own_robots(submission)
        return importlib.import_module(part["module"])

    module = step("import", load, lambda _: None)
    if module is None:
        return
    step("parameters", lambda: sys.modules["vs050_common"].DEFAULTS,
         lambda p: [float(p.gain), float(p.damping), float(p.vfi_gain)])
    robot = grader_robot(request["robot"])
    checks = request["rows"]
    if part["key"] == "plane":
        def planes():
            found = list(module.cube_planes())
            pairs = [item if isinstance(item, tuple) else (f"plane {n + 1}", item)
                     for n, item in enumerate(found)]
            return [str(name) for name, _ in pairs], [vec8(plane) for _, plane in pairs]
        step("planes", planes, lambda pair: {"names": pair[0], "planes": floats(pair[1])})
        from dqrobotics import E_
        given = [(name, point(normal) + E_ * offset) for name, normal, offset in checks["planes"]]
        builder = lambda: module.plane_constraint(robot, given, checks["vfi_gain"])  # noqa: E731
    else:
        builder = lambda: module.sphere_constraint(  # noqa: E731
            robot, checks["vfi_gain"], point(checks["centre"]), checks["radius"])

    def rows():
        import numpy as np

        constraint = builder()
        found = []
        for q in checks["configurations"]:
            W, w = constraint(np.array(q))[:2]
            found.append({"W": floats(W), "w": floats(w)})
        return found
    step("rows", rows)
    step("simulate", lambda: simulated_q(module.simulate()), floats)
    targets = [point(t) for t in request["targets"]]
    step("hidden", lambda: simulated_q(module.simulate(targets=targets)), floats)
    step("figures", lambda: run_script(submission, part, request["figures"]))


def run_script(submission, part, folder):
    """``python SCRIPT --figures FOLDER``, as __main__, recording what each
    saved figure shows: for each axes, the length of each line's data."""
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np
    from matplotlib.figure import Figure

    saved, original = {}, Figure.savefig

    def savefig(figure, fname, *args, **kwargs):
        result = original(figure, fname, *args, **kwargs)
        if isinstance(fname, (str, os.PathLike)):
            axes = []
            for ax in figure.axes:
                lines = []
                for line in ax.get_lines():
                    y = np.asarray(line.get_ydata(), dtype=float).ravel()
                    finite = y[np.isfinite(y)]
                    lines.append([int(y.size), int(finite.size),
                                  float(np.ptp(finite)) if finite.size else 0.0])
                axes.append(lines)
            saved[Path(fname).name] = axes
        return result

    Figure.savefig = savefig
    script = submission / part["script"]
    sys.argv = [str(script), "--figures", folder]
    try:
        runpy.run_path(str(script), run_name="__main__")
    except SystemExit as end:
        if end.code not in (None, 0):
            raise
    files = {}
    for name in part["figures"]:
        path = Path(folder) / name
        if path.is_file():
            with open(path, "rb") as handle:
                head = handle.read(8)
            files[name] = {"size": path.stat().st_size,
                           "png": head == b"\x89PNG\r\n\x1a\n"}
    return {"saved": saved, "files": files}


def load_manifest():
    path = Path(__file__).with_name("manifest.py")
    spec = importlib.util.spec_from_file_location("dq8_homework_manifest", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main():
    request = json.loads(Path(sys.argv[1]).read_text())
    channel = Channel(request["record_fd"])
    try:
        run(request, channel)
    except BaseException:  # noqa: BLE001 - the runner's own failure, not the submission's
        channel.send("runner", error={"error": traceback.format_exc(limit=-3),
                                      "where": None, "limit": None})
        os._exit(70)


def run(request, channel):
    apply_limits(request["limits"])
    if request.get("uid") is not None:
        drop_privileges(request["uid"])
    manifest = load_manifest()
    submission = Path(request["submission"]).resolve()
    step = Steps(channel, submission)
    os.makedirs(request["figures"], exist_ok=True)
    os.chdir(request["workdir"])
    sys.path.insert(0, str(submission))
    if request["kind"] == "model":
        run_model(request, step, submission)
    else:
        part = manifest.PARTS[request["kind"]]
        run_part(request, step, submission, {
            "key": part.key, "module": part.module, "script": part.script,
            "figures": [figure.name for figure in part.figures]})
    channel.send("done")
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except BaseException:  # noqa: BLE001 - output past its limit, or replaced
            pass
    os._exit(0)


if __name__ == "__main__":
    main()
