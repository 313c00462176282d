"""What the two VS050 homework solutions share: the control loop, the record
it returns, and the command line.

Both solutions drive the tool tip of the VS050 through four targets, 4 s of
simulated time each at tau = 0.01 s, with a translation
``DQ_ClassicQPController`` whose inequality constraint (the VFIs) is rebuilt
from the current configuration at every step. Only the constraint differs,
so each script hands :func:`simulate_targets` a function
``constraint(q) -> (W, w, distances)`` and gets back a :class:`Simulation`.

This module is not a script; run ``vs050_plane_constraints.py`` or
``vs050_entry_sphere_constraint.py``.
"""
import argparse
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from dqrobotics import translation, vec4
from dqrobotics.robot_control import ControlObjective, DQ_ClassicQPController
from dqrobotics.robot_modeling import DQ_Kinematics
from dqrobotics.solvers import DQ_QuadprogSolver

# The sampling time of both tasks, TAU [s], is defined with the tolerances
# that depend on it.
from homework_tolerances import TAU

#: Simulated time spent on each target [s].
SEGMENT_DURATION = 4.0


@dataclass(frozen=True)
class ControlParameters:
    """The three numbers a VFI-constrained translation controller needs."""

    gain: float      #: eta, proportional gain of the task error [1/s]
    damping: float   #: added to J^T J in the QP's Hessian: the lesson's lambda^2
    vfi_gain: float  #: eta_d, VFI gain [1/s]


# BEGIN SOLUTION: choose the three parameters yourself so that the motion meets every criterion, and say why from what you measured
# STARTER: #: The parameters of both tasks. Choose them yourself so that the
# STARTER: #: motion meets every criterion of the homework (the starter's README),
# STARTER: #: and say here why, from what you measured: your choice against a few
# STARTER: #: others. These placeholders only let the code run.
# STARTER: DEFAULTS = ControlParameters(gain=1.0, damping=1.0, vfi_gain=1.0)
#: The chosen parameters: one set serves both tasks (each script's docstring
#: explains the choice for its task, the solutions page's "why these gains"
#: measures it against the alternatives).
DEFAULTS = ControlParameters(gain=4.0, damping=0.01, vfi_gain=5.0)
# END SOLUTION


@dataclass
class Simulation:
    """Signals recorded by :func:`simulate_targets`, one row per sample.

    Sample k is taken at ``time[k] = k tau``. The control signal ``u[k]`` is
    the joint velocity applied from sample k to sample k + 1, so there is one
    fewer row of ``u`` than of the other signals. ``target_index[k]`` is the
    target the controller tracks from sample k on; the last sample keeps the
    last target. Segment s ends at sample ``segment_ends[s]``: the state
    reached after its last step, before the next target takes over.
    """

    time: np.ndarray          #: (N+1,) [s]
    q: np.ndarray             #: (N+1, n) joint positions [rad]
    u: np.ndarray             #: (N, n) joint velocities commanded [rad/s]
    tip: np.ndarray           #: (N+1, 3) tool-tip position [m]
    target_index: np.ndarray  #: (N+1,) target tracked from each sample on
    targets: np.ndarray       #: (S, 3) the targets, in order [m]
    task_error: np.ndarray    #: (N+1, 3) tip - tracked target [m]
    distances: np.ndarray     #: (N+1, m) what ``constraint`` measured
    segment_ends: np.ndarray  #: (S,) sample index at the end of each segment
    parameters: ControlParameters
    tau: float                #: sampling time [s]

    @property
    def task_error_norm(self):
        """Euclidean norm of the task error at every sample [m]."""
        return np.linalg.norm(self.task_error, axis=1)

    @property
    def peak_joint_speed(self):
        """Largest joint speed commanded during the run [rad/s]."""
        return float(np.abs(self.u).max())


def position(p):
    """The (x, y, z) coordinates of a pure quaternion, as a numpy array."""
    return vec4(p)[1:]


def translation_singular_values(robot, q_samples):
    """Singular values of the tip's translation Jacobian at each sample.

    :returns: an (N, 3) array [m/rad], largest first. They say how much the
        damping slows each direction of the task: by sigma^2/(sigma^2 + lambda^2).
    """
    values = []
    for q in q_samples:
        Jt = DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q), robot.fkm(q))
        # Row 0 belongs to the real part of a pure quaternion: always zero.
        values.append(np.linalg.svd(Jt[1:], compute_uv=False))
    return np.array(values)


def simulate_targets(robot, q0, targets, constraint, parameters, *,
                     tau=TAU, segment_duration=SEGMENT_DURATION):
    """Track ``targets`` in order with a VFI-constrained translation QP.

    :param robot: the ``DQ_SerialManipulator`` whose effector is controlled.
    :param q0: initial joint positions [rad].
    :param targets: the desired tip positions, pure quaternions, in order.
    :param constraint: ``constraint(q) -> (W, w, distances)``: the inequality
        ``W qdot <= w`` at ``q`` and the distances it was built from (a 1-D
        array, recorded at every sample).
    :param parameters: a :class:`ControlParameters`.
    :returns: a :class:`Simulation`.
    """
    # BEGIN SOLUTION: the control loop: a translation DQ_ClassicQPController constrained by constraint(q) at every step, recorded in a Simulation
    # The solver must stay referenced for as long as the controller lives:
    # the controller only keeps a pointer to it.
    solver = DQ_QuadprogSolver()
    controller = DQ_ClassicQPController(robot, solver)
    controller.set_control_objective(ControlObjective.Translation)
    controller.set_gain(parameters.gain)
    controller.set_damping(parameters.damping)

    steps = int(round(segment_duration / tau))
    q = np.array(q0, dtype=float)
    q_log, u_log, tip_log, index_log, distance_log = [], [], [], [], []
    for index, target in enumerate(targets):
        desired = vec4(target)
        for _ in range(steps):
            W, w, distances = constraint(q)
            controller.set_inequality_constraint(W, w)
            u = controller.compute_setpoint_control_signal(q, desired)
            q_log.append(q)
            u_log.append(u)
            tip_log.append(position(translation(robot.fkm(q))))
            index_log.append(index)
            distance_log.append(distances)
            q = q + tau * u
    # The state after the last step closes the record.
    q_log.append(q)
    tip_log.append(position(translation(robot.fkm(q))))
    index_log.append(len(targets) - 1)
    distance_log.append(constraint(q)[2])

    target_points = np.array([position(t) for t in targets])
    tip = np.array(tip_log)
    target_index = np.array(index_log)
    return Simulation(
        time=tau * np.arange(len(q_log)),
        q=np.array(q_log),
        u=np.array(u_log),
        tip=tip,
        target_index=target_index,
        targets=target_points,
        task_error=tip - target_points[target_index],
        distances=np.array(distance_log),
        segment_ends=steps * np.arange(1, len(targets) + 1),
        parameters=parameters,
        tau=tau,
    )
    # END SOLUTION


def mark_segments(ax, simulation):
    """Dotted vertical lines where a new target takes over."""
    for end in simulation.segment_ends[:-1]:
        ax.axvline(simulation.time[end], color="0.6", linestyle=":", linewidth=1)


def plot_task_error(simulation, ax):
    """Draw the task error's components and norm, in mm, against time."""
    # BEGIN SOLUTION: plot the task error against time
    time = simulation.time
    for axis, name in enumerate("xyz"):
        ax.plot(time, 1e3 * simulation.task_error[:, axis], linewidth=1,
                label=f"{name} component")
    ax.plot(time, 1e3 * simulation.task_error_norm, color="k", linewidth=1.5,
            label="norm")
    mark_segments(ax, simulation)
    ax.set(xlabel="time [s]", ylabel="tip - target [mm]",
           xlim=(time[0], time[-1]))
    ax.grid(True, linewidth=0.5, alpha=0.5)
    ax.legend(loc="upper right", fontsize="small", ncol=2)
    # END SOLUTION


# ---------------------------------------------------------------- the CLI --

def positive_float(text):
    """argparse type: a number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not np.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


def build_parser(description, defaults):
    """The command line both scripts share: --figures and the three gains."""
    parser = argparse.ArgumentParser(
        description=description,
        epilog="The run prints what it measured (constraint margins, distance "
               "of the tip from where each segment should end). Without "
               "--figures the figures open in windows, if matplotlib's "
               "backend can open any.")
    parser.add_argument(
        "--figures", metavar="DIR", type=Path,
        help="write the figures as PNG files into DIR (created if needed) "
             "instead of showing them")
    parser.add_argument("--gain", type=positive_float, default=defaults.gain,
                        help="proportional gain eta of the translation task "
                             "[1/s] (default: %(default)g)")
    parser.add_argument("--damping", type=positive_float, default=defaults.damping,
                        help="damping added to J^T J in the QP (the lesson's lambda^2) "
                             "(default: %(default)g)")
    parser.add_argument("--vfi-gain", type=positive_float, default=defaults.vfi_gain,
                        help="VFI gain eta_d [1/s] (default: %(default)g)")
    return parser


def prepare_folder(parser, folder):
    """Create ``folder`` if needed; report a clear error if it cannot be used."""
    if folder.exists() and not folder.is_dir():
        parser.error(f"--figures {folder}: exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        parser.error(f"--figures {folder}: cannot create it ({error.strerror})")
    if not os.access(folder, os.W_OK | os.X_OK):
        parser.error(f"--figures {folder}: no permission to write into it")


def backend_is_interactive():
    """Whether ``plt.show()`` would open a window with the current backend."""
    from matplotlib.backends import BackendFilter, backend_registry

    interactive = backend_registry.list_builtin(BackendFilter.INTERACTIVE)
    return matplotlib.get_backend().lower() in interactive


def run_script(description, defaults, simulate, make_figures, summarize,
               argv=None):
    """The whole command line of a solution script.

    :param simulate: ``simulate(parameters) -> simulation``.
    :param make_figures: ``make_figures(simulation) -> {file stem: figure}``.
    :param summarize: ``summarize(simulation) -> text`` printed after the run.
    """
    parser = build_parser(description, defaults)
    args = parser.parse_args(argv)
    if args.figures is not None:
        prepare_folder(parser, args.figures)
    parameters = ControlParameters(gain=args.gain, damping=args.damping,
                                   vfi_gain=args.vfi_gain)
    try:
        simulation = simulate(parameters)
    except ValueError as error:   # quadprog refuses the QP
        sys.exit(f"error: the QP cannot be solved with gain {parameters.gain:g}, "
                 f"damping {parameters.damping:g} and VFI gain "
                 f"{parameters.vfi_gain:g} (quadprog: {error})")
    print(summarize(simulation))
    figures = make_figures(simulation)
    if args.figures is not None:
        for stem, figure in figures.items():
            path = args.figures / f"{stem}.png"
            try:
                figure.savefig(path, dpi=100)
            except OSError as error:
                sys.exit(f"error: cannot write {path} ({error.strerror})")
            print(f"wrote {path}")
        plt.close("all")
    elif backend_is_interactive():
        plt.show()
    else:
        plt.close("all")
        print(f"Matplotlib's backend ({matplotlib.get_backend()}) cannot open "
              f"windows, so no figure was shown. Run again with --figures DIR "
              f"to write them as PNG files.")
