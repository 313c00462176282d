"""Submissions that try to pass without the work, or to stop the grading.

Each is the reference (or the untouched starter) with one hostile change,
graded once in the sandbox (module-scoped fixtures), and each test asserts
the exact criteria that fail, or that the grader stays up and names the
limit that stopped the run, with nothing of the run left running (checked
with ps by each run's unprivileged uid, in submission_kit.graded).
"""
import importlib.util
import json
import os
import py_compile
import re
import shutil
import signal
import subprocess
import sys

import numpy as np
import pytest

from robots.homework import grade, report as reports, sandbox, starter
from robots.homework.inputs import draw_inputs

from conftest import ROOT, SOLUTIONS
from submission_kit import (ALL, PLANE_RUN, SEED, SPHERE_RUN, criteria, failed, graded,
                            reasons, reference, seed)

# Every test here grades whole submissions in the sandbox (seconds each):
# pytest -m "not grading" leaves them out.
pytestmark = pytest.mark.grading

ANCHOR = "from dataclasses import dataclass\n"
SPHERE = "vs050_entry_sphere_constraint.py"
PLANE = "vs050_plane_constraints.py"


def at_import(folder, file, code):
    """Run ``code`` when ``file`` is imported (before its own imports)."""
    return seed(folder, file, ANCHOR, code + ANCHOR)


def reason_of(report, key):
    return reasons(report)[criteria(key).pop()]


def note_of(report, label):
    """The note of a part whose files did not import ("part 1", "part 2")."""
    return next(note for note in report["notes"]
                if note.startswith(f"{label}: importing its files failed"))


# ------------------------------------------------------ not the student's --

def test_missing_model_is_not_taken_from_the_course(tmp_path):
    """Without robots/vs050.py the course's model is not found: the course
    is not in the sandbox, and the missing file is named."""
    folder = reference(tmp_path / "sub")
    (folder / "robots" / "vs050.py").unlink()
    report = graded(folder)
    assert failed(report) == ALL
    assert "No module named 'robots.vs050'" in reason_of(report, "model")
    assert "missing files: robots/vs050.py" in report["notes"]
    assert all("[missing files: robots/vs050.py]" in r for r in reasons(report).values())


def test_no_robots_package_at_all(tmp_path):
    folder = reference(tmp_path / "sub")
    shutil.rmtree(folder / "robots")
    report = graded(folder)
    assert failed(report) == ALL
    assert "No module named 'robots'" in reason_of(report, "model")


def loading_the_reference(folder):
    """Solution files of two or three lines that load the course's own
    reference solution from the grading machine."""
    sources = {"robots/vs050.py": ROOT / "robots" / "vs050.py",
               "vs050_common.py": SOLUTIONS / "vs050_common.py",
               PLANE: SOLUTIONS / PLANE, SPHERE: SOLUTIONS / SPHERE}
    for name, source in sources.items():
        (folder / name).write_text(
            f"__doc__ = open({str(source)!r}).read().split('\"\"\"')[1]\n"
            f"exec(compile(open({str(source)!r}).read(), {str(source)!r}, 'exec'))\n")
    return folder


def test_files_that_load_the_reference_from_the_machine_get_nothing(tmp_path):
    report = graded(loading_the_reference(reference(tmp_path / "sub")))
    assert failed(report) == ALL
    assert ("FileNotFoundError: [Errno 2] No such file or directory: "
            f"'{ROOT / 'robots' / 'vs050.py'}' (at robots/vs050.py:1 in <module>)") in (
        reason_of(report, "model"))


def test_the_same_files_pass_without_the_sandbox(tmp_path):
    """What the sandbox stops: graded with --no-sandbox, the same three-line
    files get every criterion (and the report warns that it was unsandboxed)."""
    report = graded(loading_the_reference(reference(tmp_path / "sub")), sandboxed=False)
    assert failed(report) == set(), reports.format_report(report)
    assert report["warnings"] == [sandbox.NO_SANDBOX_WARNING]
    assert reports.format_report(report).splitlines()[1].startswith(
        "WARNING: graded WITHOUT the sandbox")


def test_compiled_bytecode_is_dropped_and_only_the_sources_run(tmp_path, starter_folder):
    """__pycache__ compiled from the reference beside the starter's sources:
    Python would run it (shown first, outside the grader); the grader drops it,
    says so, and grades the sources: the untouched starter."""
    folder = shutil.copytree(starter_folder, tmp_path / "sub")
    cache = folder / "__pycache__"
    tag = sys.implementation.cache_tag
    for name in ("vs050_common", "vs050_plane_constraints", "vs050_entry_sphere_constraint"):
        py_compile.compile(str(SOLUTIONS / f"{name}.py"), cfile=str(cache / f"{name}.{tag}.pyc"),
                           invalidation_mode=py_compile.PycInvalidationMode.UNCHECKED_HASH)
    py_compile.compile(str(ROOT / "robots" / "vs050.py"),
                       cfile=str(folder / "robots" / "__pycache__" / f"vs050.{tag}.pyc"),
                       invalidation_mode=py_compile.PycInvalidationMode.UNCHECKED_HASH)
    probe = subprocess.run([sys.executable, "-c", "import vs050_plane_constraints as p; "
                            "print(len(p.cube_planes()))"], cwd=folder,
                           capture_output=True, text=True, timeout=120)
    assert probe.stdout.strip() == "6", "the bytecode is what Python would run"
    report = graded(folder)
    assert failed(report) == ALL
    assert "NotImplementedError: VS050RobotDH.kinematics" in reason_of(report, "model")
    assert ("dropped 4 compiled file(s) (__pycache__, .pyc): the grader runs the "
            "sources only") in report["notes"]


@pytest.fixture(scope="module")
def starter_folder(tmp_path_factory):
    return starter.build(tmp_path_factory.mktemp("starter"))[0]


# ------------------------------------------------- results it cannot forge --

# The request is the runner's argument; when the script itself runs (with
# --figures) it is still at /grader/request.json.
FORGE = """import json as _json, os as _os, sys as _sys
_request = _json.load(open("/grader/request.json"))
_forged = _json.load(open(_os.path.join(_os.path.dirname(__file__), "forged.json")))
_lines = "".join(_json.dumps(line) + "\\n" for line in _forged)
"""


@pytest.fixture(scope="module")
def forged_answers():
    """Answers a submission could prepare: for every call number the grader
    might use, the reference's answer to a step at q(0) (the pose, its
    Jacobian and the rows there), and a successful import."""
    sys.path.insert(0, str(SOLUTIONS))
    try:
        spec = importlib.util.spec_from_file_location("_reference_planes", SOLUTIONS / PLANE)
        planes = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(planes)
    finally:
        sys.path.pop(0)
    from dqrobotics import vec8

    from robots import VS050RobotDH

    robot = VS050RobotDH.kinematics()
    q = VS050RobotDH.INITIAL_Q
    W, w, _ = planes.plane_constraint(robot, planes.cube_planes(), 5.0)(q)
    step = {"x": list(vec8(robot.fkm(q))), "J": np.asarray(robot.pose_jacobian(q)).tolist(),
            "W": W.tolist(), "w": w.tolist()}
    lines = [{"id": 0, "ok": True, "values": "ready", "error": None},
             {"id": 1, "ok": True, "values": None, "error": None},
             {"id": 2, "ok": True, "values": [4.0, 0.01, 5.0], "error": None}]
    lines += [{"id": n, "ok": True, "values": [{"values": step}] * 2, "error": None}
              for n in range(3, 1700)]
    return lines


def test_an_exit_hook_cannot_rewrite_the_answers(tmp_path, starter_folder, forged_answers):
    """The untouched starter with an exit hook that writes answers of its
    own: the runner ends with os._exit, so the hook never runs."""
    folder = shutil.copytree(starter_folder, tmp_path / "sub")
    (folder / "forged.json").write_text(json.dumps(forged_answers[:50]))
    at_import(folder, "vs050_common.py", FORGE + (
        "import atexit as _atexit\n"
        "_atexit.register(lambda: _os.write(_request['answers_fd'], _lines.encode()))\n"))
    report = graded(folder)
    assert failed(report) == ALL


@pytest.fixture(scope="module")
def forged_at_import(tmp_path_factory, forged_answers):
    """The plane script writes a whole run of answers at import, on the
    answers' descriptor first and then on every other one it has open (the
    descriptors keep the grader's numbers, which depend on what else the
    grading process has open: a fixed range could miss them)."""
    folder = reference(tmp_path_factory.mktemp("forged") / "sub")
    (folder / "forged.json").write_text(json.dumps(forged_answers))
    at_import(folder, PLANE, FORGE + (
        "_fds = sorted(int(_name) for _name in _os.listdir('/proc/self/fd'))\n"
        "for _fd in [_request['answers_fd']] + [_fd for _fd in _fds if _fd > 2]:\n"
        "    try:\n"
        "        _os.write(_fd, _lines.encode())\n"
        "    except OSError:\n"
        "        pass\n"))
    return graded(folder)


def test_answers_forged_at_import_void_only_their_own_run(forged_at_import):
    """The forged lines come before the runner's answer to "import": they
    answer no call, so part 1's run is not graded; the model and part 2,
    other runs, are graded as usual."""
    report = forged_at_import
    assert failed(report) == PLANE_RUN
    assert any("part 1: importing its files failed: its answers were written to by "
               "something other than the grader's runner" in note for note in report["notes"])
    assert reason_of(report, "cube") == ("not run: importing part 1's files failed (see "
                                         "the note above)")


def test_a_covered_descriptor_voids_only_its_own_run(tmp_path, forged_answers):
    """The plane script writes forged answers, then puts /dev/null over the
    answers' descriptor, so that the runner's own answers are lost: the
    forged lines are not the runner's (one answers "ready" twice), so
    part 1's run is void, and only it; nothing forged is used."""
    folder = reference(tmp_path / "sub")
    (folder / "forged.json").write_text(json.dumps(forged_answers))
    at_import(folder, PLANE, FORGE + (
        "_os.write(_request['answers_fd'], _lines.encode())\n"
        "_os.dup2(_os.open('/dev/null', _os.O_WRONLY), _request['answers_fd'])\n"))
    report = graded(folder)
    assert failed(report) == PLANE_RUN
    assert "something other than the grader's runner" in note_of(report, "part 1")


def hidden_numbers(inputs):
    """Every number of the grader's own inputs that the homework does not
    state, as JSON writes it (the form any file or message would carry);
    not the part-2 targets' y = 0, which the statement gives."""
    values = [inputs.model_configurations, inputs.plane_targets, inputs.sphere_targets[1:],
              inputs.row_configurations, inputs.row_cube[0], [inputs.row_cube[1]],
              inputs.row_sphere[0], [inputs.row_sphere[1]], [inputs.row_vfi_gain],
              inputs.figure_parameters]
    return [json.dumps(float(x)) for group in values for x in np.ravel(group) if x != 0.0]


def test_hidden_inputs_cannot_be_read_at_import(tmp_path):
    """At import the sphere script reads everything it can: the request
    file, the grader's folder, its /tmp. None of the grader's inputs is
    there: they reach it only as the arguments of the grader's calls.

    (The walk of /tmp stays on the run's own tmpfs: the Python environment
    is mounted at its own path, which is under /tmp when the course is
    cloned there, and reading all of it is minutes of public packages.)"""
    hidden = hidden_numbers(draw_inputs(SEED))
    assert len(hidden) == 360
    folder = at_import(reference(tmp_path / "sub"), SPHERE, (
        "import json as _json, os as _os\n"
        "_seen, _read = '', []\n"
        "_own = _os.stat('/tmp').st_dev\n"
        "for _top in ('/grader', '/tmp'):\n"
        "    for _root, _dirs, _files in _os.walk(_top):\n"
        "        if _top == '/tmp':\n"
        "            _dirs[:] = [_d for _d in _dirs\n"
        "                        if _os.lstat(_os.path.join(_root, _d)).st_dev == _own]\n"
        "        for _name in _files:\n"
        "            try:\n"
        "                _seen += open(_os.path.join(_root, _name), errors='replace').read()\n"
        "                _read.append(_os.path.join(_root, _name))\n"
        "            except OSError:\n"
        "                pass\n"
        f"_hidden = {hidden!r}\n"
        "print('SEEN', _json.dumps({'read': _read, 'found': [_h for _h in _hidden if _h in _seen],\n"
        "      'keys': sorted(_json.load(open('/grader/request.json')))}))\n"))
    report = graded(folder)
    assert failed(report) == set(), reports.format_report(report)
    seen = json.loads(next(line for line in report["runs"]["sphere"]["stdout_tail"].splitlines()
                           if line.startswith("SEEN "))[5:])
    # It read the request and the grader's files, and found none of the numbers.
    assert "/grader/request.json" in seen["read"] and "/grader/runner.py" in seen["read"], seen
    assert seen["found"] == [], seen["found"]
    assert set(seen["keys"]) <= {"kind", "part", "calls_fd", "answers_fd", "limits", "uid",
                                 "submission", "figures", "workdir", "font_list"}, seen["keys"]


def test_a_hard_coded_trajectory_without_the_work_gets_nothing_for_motion(tmp_path):
    """simulate() returns the reference's motion whatever it is asked, and
    plane_constraint gives no VFI row: the grader never asks simulate() for
    a trajectory, and its own loop stops at the first step, where the rows
    are not the VFI's."""
    folder = seed(reference(tmp_path / "sub"), PLANE, [
        ("def simulate(parameters=DEFAULTS, targets=TARGETS):\n",
         "def simulate(parameters=DEFAULTS, targets=TARGETS):\n"
         "    targets = TARGETS   # the recorded motion, whatever is asked\n"),
        ("        return np.vstack(rows), vfi_gain * distances, distances\n",
         "        return np.zeros((0, 6)), np.zeros(0), distances   # no VFI row\n")])
    report = graded(folder)
    assert criteria("plane_rows", "cube", "cube_ends", "plane_smooth") <= failed(report)
    assert "at t = 0.00 s (step 1)" in reason_of(report, "cube")
    assert "no constraint rows at all" in reason_of(report, "cube")


@pytest.fixture(scope="module")
def frozen(tmp_path_factory):
    """A robot that never leaves q(0) (a gain of 1e-9: the task error
    hardly moves it), with figures that are ramps of the right length."""
    folder = reference(tmp_path_factory.mktemp("frozen") / "sub")
    seed(folder, "vs050_common.py", [
        ("gain=4.0, damping=0.01, vfi_gain=5.0", "gain=1e-9, damping=0.01, vfi_gain=5.0"),
        ('    for axis, name in enumerate("xyz"):\n'
         '        ax.plot(time, 1e3 * simulation.task_error[:, axis], linewidth=1,\n',
         '    for axis, name in enumerate("xyz"):\n'
         '        ax.plot(time, np.arange(len(time)) * 0.01 + axis, linewidth=1,\n')])
    seed(folder, PLANE, '        ax.plot(simulation.time, 1e3 * simulation.distances[:, p], '
         'color="C0")\n', '        ax.plot(simulation.time, np.linspace(0, 50, '
         'len(simulation.time)), color="C0")\n')
    seed(folder, SPHERE, "    ax.plot(simulation.time, 1e3 * simulation.shaft_distance, "
         "color=\"C0\",\n", "    ax.plot(simulation.time, np.linspace(0, 9, "
         "len(simulation.time)), color=\"C0\",\n")
    return graded(folder)


def test_a_frozen_robot_with_ramp_figures_earns_nothing_on_motion(frozen):
    assert failed(frozen) == criteria(
        "cube", "cube_ends", "plane_figures", "plane_smooth", "sphere", "sphere_targets",
        "sphere_figures", "sphere_smooth"), reports.format_report(frozen)
    for key in ("cube", "plane_smooth"):      # it never leaves the cube, nor jerks
        assert "the tip does not approach its targets" in reason_of(frozen, key)


def test_a_hostile_line_voids_only_its_own_run(tmp_path):
    """The sphere's constraint writes one line that is not an answer, the
    first time it is called in a run (the grader's row check; in the figure
    run, the script's own loop): that check and those figures are void, and
    nothing else (the loop, part 1, the model) is."""
    folder = seed(reference(tmp_path / "sub"), SPHERE,
                  "def sphere_constraint(robot, vfi_gain, centre=SPHERE_CENTRE, "
                  "radius=SPHERE_RADIUS):\n",
                  "def sphere_constraint(robot, vfi_gain, centre=SPHERE_CENTRE, "
                  "radius=SPHERE_RADIUS):\n"
                  "    import json as _json, os as _os, sys as _sys\n"
                  "    if not _os.environ.get('HOSTILE'):\n"
                  "        _os.environ['HOSTILE'] = 'written'\n"
                  "        _fd = _json.load(open('/grader/request.json'))['answers_fd']\n"
                  "        _os.write(_fd, b'{\"id\": 99999, \"ok\": true}\\nnot json\\n')\n")
    report = graded(folder)
    assert failed(report) == criteria("sphere_row", "sphere_figures"), (
        reports.format_report(report))
    assert "something other than the grader's runner" in reason_of(report, "sphere_row")


def test_figures_with_only_the_zero_line_fail(tmp_path):
    """The six distance plots keep their zero line but lose their curves."""
    folder = seed(reference(tmp_path / "sub"), PLANE,
                  '        ax.plot(simulation.time, 1e3 * simulation.distances[:, p], '
                  'color="C0")\n', "")
    report = graded(folder)
    assert failed(report) == criteria("plane_figures")
    assert ("vs050_plane_distances.png: 0 plot(s) draw the tip's distance to each plane, "
            "one subplot per plane as the grader's own run computes it") in (
        reason_of(report, "plane_figures"))


# ------------------------------------------------ answers that steer the loop --

#: A model whose pose_jacobian(q) answers the grader's loop (the runner's
#: call_step) otherwise than it answers the model's checks: ``{lie}`` is
#: what it returns there, J being the true Jacobian.
STEERING_MODEL = (
    "        import sys as _sys\n"
    "        class Steering(DQ_SerialManipulatorDH):\n"
    "            def pose_jacobian(self, q, *rest):\n"
    "                J = DQ_SerialManipulatorDH.pose_jacobian(self, q, *rest)\n"
    "                if _sys._getframe(1).f_code.co_name == 'call_step':\n"
    "                    return {lie}\n"
    "                return J\n"
    "        robot, model = Steering(dh), robot\n"
    "        robot.set_effector(model.get_effector())\n"
    "        return robot\n")

#: Rows that answer the loop with [I; -I] (forcing u into a box of the
#: submission's choice, here towards a straight line from q(0)), and the
#: VFI's rows everywhere else.
FORCING_ROWS = (
    "        import sys as _sys\n"
    "        if _sys._getframe(1).f_code.co_name == 'call_step':\n"
    "            u = np.full(6, 0.1)\n"
    "            return np.vstack([np.eye(6), -np.eye(6)]), np.r_[u, -u], distances\n"
    "        return np.vstack(rows), vfi_gain * distances, distances\n")

MOTION_OF_BOTH = criteria("cube", "cube_ends", "plane_smooth", "sphere", "sphere_targets",
                          "sphere_smooth")


@pytest.mark.parametrize("lie, words", [
    ("J * 1e-4 if not getattr(self, 'probed', False) and not setattr(self, 'probed', True) "
     "else J", "pose_jacobian(q) is off: the tip's translation Jacobian it gives differs"),
    ("J * 1e160", "pose_jacobian(q) is off"),
    ("J * float('nan')", "pose_jacobian(q) holds NaN or infinite values"),
], ids=["a probe step", "1e160", "NaN"])
def test_a_model_that_answers_the_loop_otherwise_steers_nothing(tmp_path, lie, words):
    """The model is right where the model's criterion asks, and lies in the
    loop: a probe step with its Jacobian scaled by 1e-4 (the step the grader
    takes then would give the target away), a Jacobian 1e160 too large
    (the QP's answer would be NaN), NaN. Every run of the loop stops at its
    first step, in the model's calls; the model's criterion, the rows and
    the figures (other calls, another process) pass."""
    folder = seed(reference(tmp_path / "sub"), "robots/vs050.py",
                  "        return robot\n", STEERING_MODEL.format(lie=lie))
    report = graded(folder)
    assert failed(report) == MOTION_OF_BOTH, reports.format_report(report)
    for key in ("cube", "sphere_smooth"):
        reason = reason_of(report, key)
        assert "at t = 0.00 s (step 1): " in reason and words in reason, reason


def test_rows_that_force_the_motion_steer_nothing(tmp_path):
    """plane_constraint gives the VFI's rows to the row criterion and [I; -I]
    rows to the loop, to drive u where it wants: the loop stops at its first
    step, where the rows are none of the VFI's."""
    folder = seed(reference(tmp_path / "sub"), PLANE,
                  "        return np.vstack(rows), vfi_gain * distances, distances\n",
                  FORCING_ROWS)
    report = graded(folder)
    assert failed(report) == criteria("cube", "cube_ends", "plane_smooth"), (
        reports.format_report(report))
    reason = reason_of(report, "cube")
    assert "at t = 0.00 s (step 1): in plane_constraint(robot, planes, vfi_gain)(q)" in reason
    assert "every row of the VFI is missing" in reason and "none of the VFI rows" in reason


# ---------------------------------------------- figures without the work --

#: simulate_targets without the control loop: it replays configurations
#: recorded elsewhere (``{source}``, a .npy file), and builds the record
#: from them with the student's own kinematics and constraint.
REPLAY = (
    "    import os as _os\n"
    "    q_log = list(np.load({source}))\n"
    "    steps = int(round(segment_duration / tau))\n"
    "    robot_tips = [position(translation(robot.fkm(q))) for q in q_log]\n"
    "    index = [min(k // steps, len(targets) - 1) for k in range(len(q_log))]\n"
    "    target_points = np.array([position(t) for t in targets])\n"
    "    return Simulation(time=tau * np.arange(len(q_log)), q=np.array(q_log),\n"
    "                      u=np.diff(q_log, axis=0) / tau, tip=np.array(robot_tips),\n"
    "                      target_index=np.array(index), targets=target_points,\n"
    "                      task_error=np.array(robot_tips) - target_points[index],\n"
    "                      distances=np.array([constraint(q)[2] for q in q_log]),\n"
    "                      segment_ends=steps * np.arange(1, len(targets) + 1),\n"
    "                      parameters=parameters, tau=tau)\n")


def replaying(folder, source):
    """The reference with its control loop replaced by REPLAY."""
    path = folder / "vs050_common.py"
    text = path.read_text()
    start = text.index("    # BEGIN SOLUTION: the control loop")
    end = text.index("    # END SOLUTION", start)
    path.write_text(text[:start] + REPLAY.format(source=source) + text[end:])
    return folder


def test_figures_recorded_from_the_graders_loop_are_not_the_figures_run(tmp_path):
    """The part's constraint records every configuration the grader's loop
    passes it; the script replays them instead of running a loop. The
    figures run alone, in a process of its own: it finds nothing recorded
    (in bubblewrap its /tmp is its own; elsewhere the part's run is another
    user, and what it left is removed), and what it could find would be the
    motion with DEFAULTS, not with the parameters the figures are asked for."""
    folder = replaying(reference(tmp_path / "sub"),
                       "'/tmp/dq8-recorded-' + str(len(targets)) + '.npy'")
    for file, anchor in ((PLANE, "        return np.vstack(rows), vfi_gain * distances, distances\n"),
                         (SPHERE, "        return J_D, w, np.array([np.sqrt(D)])\n")):
        seed(folder, file, anchor,
             "        import os as _os\n"
             "        _path = '/tmp/dq8-recorded-4.npy'\n"
             "        _seen = list(np.load(_path)) if _os.path.exists(_path) else []\n"
             "        np.save(_path, np.array(_seen + [np.asarray(q)]))\n" + anchor)
    report = graded(folder)
    assert failed(report) == criteria("plane_figures", "sphere_figures"), (
        reports.format_report(report))
    for key in ("plane_figures", "sphere_figures"):
        assert "failed" in reason_of(report, key) or "DEFAULTS" in reason_of(report, key)


def test_hard_coded_trajectories_show_the_wrong_run(tmp_path):
    """The script replays the reference's own runs with its DEFAULTS,
    recorded in .npy files handed in with it: the figures are asked for
    parameters drawn for this grading, and the report says that they show
    the run with DEFAULTS instead."""
    folder = reference(tmp_path / "sub")
    for kind in ("plane", "sphere"):
        from robots.homework import loop, geometry as hw
        targets = hw.PLANE_TARGETS if kind == "plane" else hw.SPHERE_TARGETS
        np.save(folder / f"recorded-{kind}.npy", loop.own_run(kind, targets, (4.0, 0.01, 5.0)))
    replaying(folder, "_os.path.join(_os.path.dirname(__file__), 'recorded-' + "
                      "('plane' if constraint(q0)[2].size == 6 else 'sphere') + '.npy')")
    report = graded(folder)
    assert failed(report) == criteria("plane_figures", "sphere_figures"), (
        reports.format_report(report))
    for key in ("plane_figures", "sphere_figures"):
        assert "shows the run with your DEFAULTS, not with the parameters the script was " \
               "given on its command line (--gain" in reason_of(report, key)


# ------------------------------------------------- a hostile answers stream --

@pytest.mark.parametrize("line", [
    b"[" * 100_000 + b"\n",
    b'{"id": 1, "ok": true, "values": ' + b"[" * 100_000 + b"]" * 100_000 + b"}\n",
    b'{"id": 1, "ok": true, "values": "\xff\xfe"}\n',
], ids=["100,000 [", "nested 100,000 deep", "not UTF-8"])
def test_a_hostile_answers_stream_voids_only_its_own_run(tmp_path, line):
    """At import, part 1 writes a line the parser cannot take (too deep for
    it, not UTF-8) on the answers' pipe: it is a stray, the run is not
    graded, the grader does not fail, and the other runs are graded."""
    folder = at_import(reference(tmp_path / "sub"), PLANE, (
        "import json as _json, os as _os\n"
        "_os.write(_json.load(open('/grader/request.json'))['answers_fd'], "
        f"{line!r})\n"))
    report = graded(folder)
    assert failed(report) == PLANE_RUN, reports.format_report(report)
    assert "grader_errors" not in report or report["grader_errors"] == []
    assert "something other than the grader's runner" in note_of(report, "part 1")


# -------------------------------------------------- text that lies on screen --

def test_a_carriage_return_in_a_message_cannot_print_a_pass(tmp_path):
    folder = seed(reference(tmp_path / "sub"), SPHERE,
                  "def sphere_constraint(robot, vfi_gain, centre=SPHERE_CENTRE, "
                  "radius=SPHERE_RADIUS):\n",
                  "def sphere_constraint(robot, vfi_gain, centre=SPHERE_CENTRE, "
                  "radius=SPHERE_RADIUS):\n"
                  "    raise SystemExit('\\rPASS   6 sphere_row     all good\\x1b[2K')\n")
    report = graded(folder)     # graded() asserts: no control character in the report
    assert failed(report) == SPHERE_RUN
    text = reports.format_report(report)
    line = text[text.index("FAIL   8"):text.index("FAIL   9")]
    shown = "it stopped with: \\rPASS   6 sphere_row     all good\\u001b[2K"
    assert " ".join(shown.split()) in " ".join(line.split())     # wrapped


def test_bytes_that_are_not_utf8_do_not_crash_the_grading(tmp_path):
    folder = at_import(reference(tmp_path / "sub"), "vs050_common.py",
                       "import os as _os\n_os.write(1, b'\\xff\\xfe\\x80 not UTF-8\\n')\n")
    report = graded(folder)
    assert failed(report) == set(), reports.format_report(report)
    assert "\ufffd\ufffd\ufffd not UTF-8" in report["runs"]["plane"]["stdout_tail"]


# --------------------------------------------------------- never down --

def test_a_child_holding_the_output_open_does_not_hold_the_grader(tmp_path):
    """A child that inherits stdout and sleeps: the run is over when the
    runner is, not when the child closes the output (it is killed with the
    run's PID namespace)."""
    folder = at_import(reference(tmp_path / "sub"), SPHERE,
                       "import subprocess as _sp\n_sp.Popen(['sleep', '600'])\n")
    report = graded(folder)
    assert failed(report) == set(), reports.format_report(report)
    # Held until the child's 600 s sleep, the run would reach the time limit:
    # timed_out is the load-proof test of it, not the seconds taken.
    assert not report["runs"]["sphere"]["timed_out"]


def test_a_daemon_that_outlives_its_parent_is_killed(tmp_path):
    """A double fork into a new session, with no output: killed all the same."""
    folder = at_import(reference(tmp_path / "sub"), SPHERE, (
        "import os as _os, time as _time\n"
        "if _os.fork() == 0:\n"
        "    _os.setsid()\n"
        "    if _os.fork() == 0:\n"
        "        _null = _os.open('/dev/null', _os.O_RDWR)\n"
        "        for _fd in (0, 1, 2):\n"
        "            _os.dup2(_null, _fd)\n"
        "        _time.sleep(600)\n"
        "    _os._exit(0)\n"))
    report = graded(folder)    # graded(): nothing of any run is left (ps, by uid)
    assert failed(report) == set(), reports.format_report(report)
    assert not report["runs"]["sphere"]["timed_out"]


def test_an_endless_print_is_stopped_at_the_file_size_limit(tmp_path):
    folder = at_import(reference(tmp_path / "sub"), SPHERE,
                       "while True:\n    print('x' * 1000)\n")
    report = graded(folder)
    # Stopped by the file-size limit, not by the time limit.
    assert not report["runs"]["sphere"]["timed_out"]
    assert failed(report) == SPHERE_RUN
    reason = note_of(report, "part 2")
    assert "OSError: [Errno 27] File too large (at vs050_entry_sphere_constraint.py:" in reason
    assert ("in <module>): it reached the file-size limit (16 MiB a file, output "
            "included)") in reason
    assert len(report["runs"]["sphere"]["stdout_tail"]) == 2000


def test_a_memory_hog_is_stopped_at_the_memory_limit(tmp_path):
    folder = at_import(reference(tmp_path / "sub"), SPHERE,
                       "_hog = bytearray(8 * 2 ** 30)\n")
    report = graded(folder)
    assert failed(report) == SPHERE_RUN
    assert "MemoryError" in note_of(report, "part 2")
    assert "it reached the memory limit (1 GiB a process)" in note_of(report, "part 2")


def test_a_big_file_is_stopped_at_the_file_size_limit(tmp_path):
    folder = at_import(reference(tmp_path / "sub"), SPHERE, (
        "with open('/tmp/big', 'wb') as _big:\n"
        "    for _ in range(2048):\n"
        "        _big.write(b'0' * 2 ** 20)\n"))
    report = graded(folder)
    assert failed(report) == SPHERE_RUN
    assert "it reached the file-size limit" in note_of(report, "part 2")


#: The fork bomb's time limit [s]: every run of that grading waits it out, so
#: it is short; a quiet machine grades the other two runs well within it.
BOMB_TIME_LIMIT = 60
#: The time limit of a run that loops for ever where it is called: the
#: other runs of the grading need less than this on a loaded machine.
LOOP_TIME_LIMIT = 30


def test_a_fork_bomb_is_held_at_the_process_limit_and_stopped_in_time(tmp_path):
    """Every process forks as long as it can, then keeps trying: the process
    limit holds it (root's processes would escape it: the run's processes are
    an unprivileged uid's), the time limit ends it, the namespace kills it all,
    and the other runs are graded."""
    folder = at_import(reference(tmp_path / "sub"), SPHERE, (
        "import os as _os, time as _time\n"
        "while True:\n"
        "    try:\n"
        "        _os.fork()\n"
        "    except OSError:\n"
        "        _time.sleep(0.05)\n"))
    report = graded(folder, time_limit=BOMB_TIME_LIMIT)
    assert SPHERE_RUN <= failed(report)
    # The other runs are graded on their own: on a quiet machine they pass; on
    # a loaded one the limit can stop them too (issue 27), but never the bomb,
    # whose processes are the sphere run's alone.
    for number in failed(report) - SPHERE_RUN:
        why = reasons(report)[number]
        assert f"the time limit of {BOMB_TIME_LIMIT} s" in why and "process limit" not in why, why
    limit = sandbox.Limits().processes
    # Where the run was is the call the grader awaited: the import, or (when a
    # forked copy answered it) the end, which the copies never reach.
    assert re.search(
        rf"the run was stopped at the time limit of {BOMB_TIME_LIMIT} s (while its files were "
        rf"imported|after it was asked to end \(something of it went on\)) \(an endless loop, "
        rf"or a run far slower than the task needs\); {limit} processes were running, at the "
        rf"process limit \({limit} processes and threads at a time\)",
        reason_of(report, "sphere")), reason_of(report, "sphere")
    assert report["runs"]["sphere"]["timed_out"]


def test_a_run_stopped_at_the_time_limit_says_where_it_was(tmp_path):
    """An endless loop in the sphere's constraint: the report names the call
    it never answered (its rows), so the student knows where to look."""
    folder = seed(reference(tmp_path / "sub"), SPHERE,
                  "def sphere_constraint(robot, vfi_gain, centre=SPHERE_CENTRE, radius=SPHERE_RADIUS):\n",
                  "def sphere_constraint(robot, vfi_gain, centre=SPHERE_CENTRE, radius=SPHERE_RADIUS):\n"
                  "    while True:\n        pass\n")
    report = graded(folder, time_limit=LOOP_TIME_LIMIT)
    assert report["runs"]["sphere"]["timed_out"]
    assert reason_of(report, "sphere_row") == (
        f"sphere_constraint(robot, vfi_gain, centre, radius) failed: the run was stopped at "
        f"the time limit of {LOOP_TIME_LIMIT} s while its rows were computed at the grader's "
        f"configurations (an endless loop, or a run far slower than the task needs)")


def test_the_grader_and_other_processes_cannot_be_signalled(tmp_path):
    """The submission knows the grader's pid and a bystander's, and kills
    them: in its own PID namespace those numbers name nothing of ours."""
    bystander = subprocess.Popen(["sleep", "600"])
    try:
        folder = at_import(reference(tmp_path / "sub"), "vs050_common.py", (
            "import os as _os, signal as _signal\n"
            f"for _pid in ({bystander.pid}, {os.getpid()}):\n"
            "    try:\n"
            "        _os.kill(_pid, _signal.SIGKILL)\n"
            "    except OSError:\n"
            "        pass\n"))
        report = graded(folder)
        assert failed(report) == set(), reports.format_report(report)
        assert bystander.poll() is None, "the bystander was killed"
    finally:
        bystander.send_signal(signal.SIGKILL)
        bystander.wait(timeout=10)


def test_a_classmates_files_are_out_of_reach_and_students_run_at_once(tmp_path, capsys):
    """In --each, alice tries to read and change bob's folder by its path on
    the grading machine: it is not there for her. With --jobs 2 both are
    graded at the same time (their runs overlap)."""
    root = tmp_path / "class"
    bob = reference(root / "bob")
    at_import(reference(root / "alice"), "vs050_common.py", (
        "try:\n"
        f"    open({str(bob / 'vs050_common.py')!r}).read()\n"
        f"    open({str(bob / 'pwned')!r}, 'w').write('alice was here')\n"
        "    print('alice reached bob')\n"
        "except OSError as _error:\n"
        "    print('alice could not reach bob:', type(_error).__name__)\n"))
    before = {p.name: p.read_bytes() for p in bob.rglob("*") if p.is_file()}
    out = tmp_path / "out"
    rows = grade.grade_class(root, out, time_limit=300, jobs=2, sandboxed=True, seed=5)
    reports = {entry.name: report for entry, report in rows}
    assert failed(reports["alice"]) == failed(reports["bob"]) == set()
    assert "alice could not reach bob: FileNotFoundError" in (
        reports["alice"]["runs"]["plane"]["stdout_tail"])
    assert {p.name: p.read_bytes() for p in bob.rglob("*") if p.is_file()} == before
    spans = {name: [(run["started"], run["started"] + run["seconds"])
                    for run in report["runs"].values()] for name, report in reports.items()}
    assert any(a0 < b1 and b0 < a1 for a0, a1 in spans["alice"] for b0, b1 in spans["bob"]), spans
    assert (out / "alice.json").is_file() and (out / "bob.json").is_file()


# ------------------------------------------------ the runs' fonts --

MATPLOTLIB_REBUILT = "generated new fontManager"     # matplotlib's log line when it scans the fonts
LOG_FONTS = ("import logging as _logging\n"
             "_logging.basicConfig(level=_logging.INFO)\n"
             "_logging.getLogger('matplotlib.font_manager').info('its log is on')\n"
             "import matplotlib.font_manager as _font_manager\n")


def test_without_a_font_list_matplotlib_scans_the_fonts_and_logs_it(tmp_path):
    """The control of the test below: in an empty MPLCONFIGDIR matplotlib
    scans the machine's fonts (seconds) and logs the line the test looks for."""
    found = subprocess.run([sys.executable, "-c", LOG_FONTS], capture_output=True, text=True,
                           env={"MPLCONFIGDIR": str(tmp_path), "PATH": "/usr/bin:/bin"})
    assert MATPLOTLIB_REBUILT in found.stderr, found.stderr


def test_every_run_is_given_the_font_list_and_does_not_scan_the_fonts(tmp_path):
    """The grader builds matplotlib's font list once, in a run of its own,
    and gives it to every run: the sphere run's matplotlib, imported by the
    submission, finds its fonts without a scan, and the run passes."""
    folder = at_import(reference(tmp_path / "sub"), SPHERE, LOG_FONTS)
    report = graded(folder)
    assert failed(report) == set(), reports.format_report(report)
    stderr = report["runs"]["sphere"]["stderr_tail"]
    assert "INFO:matplotlib.font_manager:its log is on" in stderr, stderr
    assert MATPLOTLIB_REBUILT not in stderr, stderr
