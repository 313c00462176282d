"""Runs one part of a homework submission for the grader, in its own process
(inside the sandbox): ``python -I -B runner.py REQUEST``.

REQUEST is a JSON file from ``robots.homework.sandbox``: which run this is
(``model``, ``plane``, ``sphere``, or ``figures`` of a ``part``), where the
submission is, the limits, and the numbers of two pipes. It holds none of the grader's inputs. The
runner sets the limits (and, as root in the sandbox, becomes an unprivileged
user, so that the process limit holds), puts the submission's folder first
on the path (``-I`` keeps this file's folder off it), says it is ready, and
then answers the grader's calls, one JSON line each way:

- the grader writes ``{"id": N, "call": NAME, "args": {...}}`` on the calls
  pipe; the inputs it chose (configurations, a cube, a sphere, a gain, the
  figure run's parameters) are these arguments, and nothing else brings
  them here;
- the runner calls what the homework names (the model's ``fkm`` and
  ``pose_jacobian`` at a given q, the constraint rows ``W, w`` at a given q,
  ``DEFAULTS``, ``cube_planes()``, the script with ``--figures`` and the
  grader's ``--gain``, ``--damping``, ``--vfi-gain``) and
  writes ``{"id": N, "ok": ..., "values": ..., "error": ...}`` on the
  answers pipe.

The runner judges nothing and integrates nothing: the grader's process runs
the control loop itself and checks every answer against its own
computation before it uses it (``loop.py``). Every exception of the
submission is caught and answered; the runner ends with ``os._exit``, so
that no exit hook of the submission runs after it.

Only the standard library, numpy, dqrobotics and matplotlib: the runner is
copied into the sandbox alone, beside ``manifest.py`` (loaded by path).
"""
import errno
import importlib
import importlib.util
import json
import os
import re
import resource
import runpy
import signal
import sys
import traceback
from pathlib import Path

class Channel:
    """The answers: one JSON line per call, written as soon as it is known."""

    def __init__(self, fd):
        self.fd = fd

    def send(self, number, values=None, error=None):
        line = json.dumps({"id": number, "ok": error is None, "values": values,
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
    # No POSIX message queue: it would outlive the run, out of every folder.
    resource.setrlimit(resource.RLIMIT_MSGQUEUE, (0, 0))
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
    if isinstance(error, OSError) and error.errno in (errno.ENOSPC, errno.EDQUOT):
        return "disk"        # the sandbox's /tmp is the disk budget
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
    """The VS050 built from the homework's DH table, for the row checks."""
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


def named_planes(planes):
    """[(name, normal, offset)] as the homework's [(name, n + E_ d)]."""
    from dqrobotics import E_

    return [(name, point(normal) + E_ * offset) for name, normal, offset in planes]


class Session:
    """What the grader may call, by name; ``state`` keeps what a call built
    (the module, the student's robot, the constraint of the loop)."""

    def __init__(self, submission, part, figures):
        self.submission, self.part, self.figures = submission, part, figures
        self.module = self.robot = self.constraint = None

    def call_import(self):
        robots = import_own_robots(self.submission)
        if self.part is None:
            self.module = robots
        else:
            self.module = importlib.import_module(self.part["module"])

    def call_kinematics(self):
        """The student's model (``robots.VS050RobotDH.kinematics()``): its dimension."""
        robots = sys.modules["robots"]
        self.robot = robots.VS050RobotDH.kinematics()
        return int(self.robot.get_dim_configuration_space())

    def call_fkm(self, configurations):
        return floats([vec8(self.robot.fkm(q)) for q in configurations])

    def call_jacobians(self, configurations):
        return floats([self.robot.pose_jacobian(q) for q in configurations])

    def call_frames(self, configurations):
        return floats([[vec8(self.robot.raw_fkm(q, i)) for i in range(6)]
                       for q in configurations])

    def call_parameters(self):
        p = sys.modules["vs050_common"].DEFAULTS
        return [float(p.gain), float(p.damping), float(p.vfi_gain)]

    def call_planes(self):
        found = list(self.module.cube_planes())
        pairs = [item if isinstance(item, tuple) else (f"plane {n + 1}", item)
                 for n, item in enumerate(found)]
        return {"names": [str(name) for name, _ in pairs],
                "planes": floats([vec8(plane) for _, plane in pairs])}

    def build(self, robot, vfi_gain, planes=None, centre=None, radius=None):
        if self.part["key"] == "plane":
            return self.module.plane_constraint(robot, named_planes(planes), vfi_gain)
        return self.module.sphere_constraint(robot, vfi_gain, point(centre), radius)

    def call_rows(self, robot, configurations, **shape):
        """The student's rows (W, w) for the grader's robot and shape, at
        the grader's configurations."""
        import numpy as np

        constraint = self.build(grader_robot(robot), **shape)
        found = []
        for q in configurations:
            W, w = constraint(np.array(q))[:2]
            found.append({"W": floats(W), "w": floats(w)})
        return found

    def call_loop(self, **shape):
        """The student's robot and constraint for the grader's control loop."""
        robots = sys.modules["robots"]
        self.robot = robots.VS050RobotDH.kinematics()
        self.constraint = self.build(self.robot, **shape)

    def call_step(self, q):
        """What one step of the grader's loop needs from the student's code
        at q: the pose and its Jacobian, and the constraint's rows."""
        import numpy as np

        q = np.array(q, dtype=float)
        W, w = self.constraint(q)[:2]
        return {"x": floats(vec8(self.robot.fkm(q))),
                "J": floats(self.robot.pose_jacobian(q)),
                "W": floats(W), "w": floats(w)}

    def call_steps(self, configurations):
        """:meth:`call_step` at each configuration (the grader's runs that go
        side by side), each answer on its own: {"values": ...} or {"error": ...}."""
        answers = []
        for q in configurations:
            try:
                answers.append({"values": self.call_step(q)})
            except BaseException as error:  # noqa: BLE001 - a submission may raise anything
                answers.append({"error": describe(error, self.submission)})
        return answers

    def call_figures(self, gain, damping, vfi_gain):
        """The part's script with --figures and the grader's parameters."""
        arguments = ["--gain", repr(float(gain)), "--damping", repr(float(damping)),
                     "--vfi-gain", repr(float(vfi_gain))]
        return run_script(self.submission, self.part, self.figures, arguments)


def serve(calls, channel, session):
    """Answer the grader's calls until it says ``end`` (or its pipe closes)."""
    for line in calls:
        message = json.loads(line)
        if message["call"] == "end":
            return
        function = getattr(session, "call_" + message["call"])
        try:
            values = function(**message.get("args", {}))
        except BaseException as error:  # noqa: BLE001 - a submission may raise anything
            channel.send(message["id"], error=describe(error, session.submission))
            continue
        channel.send(message["id"], values=values)


def curves_of(ax):
    """Every curve of an axes, whatever drew it: lines (plot, step),
    scatter points (their offsets) and stairs, each as its y values."""
    import numpy as np
    from matplotlib.collections import PathCollection
    from matplotlib.patches import StepPatch

    found = []
    for line in ax.get_lines():
        found.append(np.asarray(line.get_ydata(), dtype=float).ravel())
    for collection in ax.collections:
        if isinstance(collection, PathCollection):
            offsets = np.asarray(collection.get_offsets(), dtype=float)
            if offsets.ndim == 2 and offsets.shape[1] == 2:
                found.append(offsets[:, 1])
    for patch in ax.patches:
        if isinstance(patch, StepPatch):
            found.append(np.asarray(patch.get_data().values, dtype=float).ravel())
    # NaN becomes None: JSON has no NaN.
    return [[None if not np.isfinite(v) else float(v) for v in y] for y in found]


def saved_name(fname):
    """The file name a figure was saved under, whatever ``savefig`` was
    given: a path, a PathLike, a file object (by its name, or the file its
    descriptor is open on), or None (a BytesIO: then the bytes tell)."""
    if isinstance(fname, (str, os.PathLike)):
        return Path(fname).name
    try:
        fname.flush()
        return Path(os.readlink(f"/proc/self/fd/{fname.fileno()}")).name
    except (AttributeError, OSError, ValueError, TypeError):
        pass
    name = getattr(fname, "name", None)
    return Path(name).name if isinstance(name, str) else None


def saved_bytes(fname):
    """What a savefig into a BytesIO (or any buffer with getvalue) wrote."""
    try:
        value = fname.getvalue()
    except (AttributeError, ValueError, TypeError):
        return None
    return value if isinstance(value, (bytes, bytearray)) else None


def sha256(data):
    import hashlib

    return hashlib.sha256(data).hexdigest()


def run_script(submission, part, folder, arguments=()):
    """``python SCRIPT --figures FOLDER ARGUMENTS``, as __main__, recording
    what each saved figure shows: for each axes, the y values of each curve,
    under the file name it was saved as (or, for a buffer, the hash of its
    bytes: a figure saved into a BytesIO and then written to the file)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    saved, original = {}, Figure.savefig

    def savefig(figure, fname, *args, **kwargs):
        result = original(figure, fname, *args, **kwargs)
        curves = [curves_of(ax) for ax in figure.axes]
        name = saved_name(fname)
        if name is not None:
            saved[name] = curves
        data = saved_bytes(fname)
        if data is not None:
            saved[f"sha256:{sha256(bytes(data))}"] = curves
        return result

    Figure.savefig = savefig
    script = submission / part["script"]
    sys.argv = [str(script), "--figures", folder, *arguments]
    try:
        runpy.run_path(str(script), run_name="__main__")
    except SystemExit as end:
        if end.code not in (None, 0):
            raise
    files = {}
    for name in part["figures"]:
        path = Path(folder) / name
        if path.is_file():
            data = path.read_bytes()
            files[name] = {"size": len(data), "png": data[:8] == b"\x89PNG\r\n\x1a\n",
                           "sha256": sha256(data)}
    return {"saved": saved, "files": files}


def load_manifest():
    path = Path(__file__).with_name("manifest.py")
    spec = importlib.util.spec_from_file_location("dq8_homework_manifest", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main():
    request = json.loads(Path(sys.argv[1]).read_text())
    channel = Channel(request["answers_fd"])
    try:
        run(request, channel)
    except BaseException:  # noqa: BLE001 - the runner's own failure, not the submission's
        channel.send(-1, error={"error": traceback.format_exc(limit=-3),
                                "where": None, "limit": None})
        os._exit(70)


#: matplotlib's font list in its MPLCONFIGDIR (its name holds its version).
FONT_LIST = re.compile(r"fontlist-v[0-9.]+\.json")


def built_font_list():
    """The font list matplotlib builds on its first import, as
    {"name", "text"}: a run of kind "fonts" answers only this."""
    import matplotlib.font_manager  # noqa: F401 - building the list is its import
    folder = os.environ["MPLCONFIGDIR"]
    names = [name for name in os.listdir(folder) if FONT_LIST.fullmatch(name)]
    if len(names) != 1:
        return None
    return {"name": names[0], "text": (Path(folder) / names[0]).read_text()}


def seed_font_list(found):
    """Give matplotlib the grader's font list, so that this run does not scan
    the machine's fonts again (4.5 s here, for 284 fonts); a list that does
    not fit is rebuilt by matplotlib, as without one."""
    if not isinstance(found, dict) or not FONT_LIST.fullmatch(str(found.get("name"))):
        return
    folder = Path(os.environ["MPLCONFIGDIR"])
    folder.mkdir(parents=True, exist_ok=True)
    (folder / found["name"]).write_text(str(found.get("text", "")))


def run(request, channel):
    apply_limits(request["limits"])
    if request.get("uid") is not None:
        drop_privileges(request["uid"])
    os.makedirs(request["figures"], exist_ok=True)
    os.chdir(request["workdir"])
    if request["kind"] == "fonts":
        channel.send(0, values=built_font_list())
        os._exit(0)
    seed_font_list(request.get("font_list"))
    manifest = load_manifest()
    submission = Path(request["submission"]).resolve()
    sys.path.insert(0, str(submission))
    part = None
    if request["kind"] != "model":
        found = manifest.PARTS[request.get("part") or request["kind"]]
        part = {"key": found.key, "module": found.module, "script": found.script,
                "figures": [figure.name for figure in found.figures]}
    calls = os.fdopen(request["calls_fd"], "rb")
    channel.send(0, values="ready")
    serve(calls, channel, Session(submission, part, request["figures"]))
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except BaseException:  # noqa: BLE001 - output past its limit, or replaced
            pass
    os._exit(0)


if __name__ == "__main__":
    main()
