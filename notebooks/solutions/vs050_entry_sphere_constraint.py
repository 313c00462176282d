"""DQ8 homework, part 2: keep the VS050's shaft through a 5 mm entry sphere.

Run ``python vs050_entry_sphere_constraint.py --help`` for the options.

The task. A translation controller (tau = 0.01 s) takes the tip of the 20 cm
shaft to four targets in order, 4 s of simulated time each:
0.45 i + 0.03 k, 0.48 i + 0.03 k, 0.41 i + 0.03 k and 0.40 i + 0.01 k.
The shaft enters the body through an incision at p2 = 0.45 i + 0.2 k, so its
line must keep passing within d_safe = 5 mm of p2 (the entry sphere) while
the tip moves: the shaft pivots about the incision.

What the grader calls (keep these names and signatures):
sphere_constraint(robot, vfi_gain, centre, radius) with a robot, a VFI
gain, a centre (a pure quaternion) and a radius of its own, whose
constraint(q) must return the row W, w of the line-to-point VFI on the
squared distance D from the centre to the shaft's line,
J_D qdot <= eta_d (D_safe - D) with D_safe = radius^2 (scaled by any
positive factor); DEFAULTS (your parameters); and this script with
--figures DIR and --gain, --damping, --vfi-gain of its own. The grader
runs the motion itself: at every step of its own control loop, on the
homework's targets and on four of its own, it asks your model for the pose
and its Jacobian and your constraint for its rows, checks them against its
own, and moves the robot with your DEFAULTS; it compares your figures with
its own run for the parameters it gave the script (see
homework_tolerances.py).

The shaft's line. The shaft lies along the z axis of the tip frame, so in
the base frame its Pluecker line has direction l = Ad(r, k) and moment
m = t x l, with r and t the tip's rotation and translation; its rate of
change is vec8(l_dot) = J_l qdot with J_l = DQ_Kinematics.line_jacobian(Jx,
x, k).

Why the squared distance. The distance from p2 to the line is
d = ||p2 x l - m||. Its gradient is the gradient of D = d^2 divided by 2 d,
which does not exist where d = 0, that is where the line passes through p2:
exactly where a shaft through an incision is meant to be. D itself is a
polynomial in the line's coefficients, smooth everywhere, and
DQ_Kinematics.line_to_point_distance_jacobian gives its Jacobian J_D. Since
both are non-negative, D <= D_safe = d_safe^2 says the same as d <= d_safe.
The entry sphere is a safe zone, so the VFI is
J_D qdot <= eta_d (D_safe - D). (D is flat at p2, D_dot = 2 d d_dot, so the
row hardly restricts a line near the centre and tightens towards the
border, where in terms of d it reads d_dot <= eta_d (d_safe - d) approx.)

Starting outside. At q(0) the shaft is vertical and passes 7.66 mm from p2:
outside the sphere. Then D_safe - D < 0 and the row demands D_dot < 0: the
VFI forces the distance to shrink, at least as fast as
D - D_safe <= (D(0) - D_safe) exp(-eta_d t). That bound only approaches the
border, so the VFI alone brings the line to the sphere, not into it (see
simulate_hold: with the tip told to stay where it is, only the VFI moves the
robot and the distance follows the bound down to 5 mm). In the task itself
the first target lies straight below p2, so the task pulls the line in even
faster and it is inside after about 0.27 s. From then on the VFI keeps it
inside.

The physical shaft. The VFI constrains the shaft's infinite line; the tool
is the 20 cm segment between the flange and the tip. So the point of the
line nearest p2 must also lie on that segment: at an insertion depth s
between 0 and SHAFT_LENGTH, s measured along the shaft from the tip towards
the flange (insertion_depth). Nothing in the controller enforces it; the
run checks it. The last target, 0.40 i + 0.01 k, lies 0.196 m from
p2, so the incision ends only 3.595 mm short of the flange there: the wrist
nearly touches the skin. A deeper target would need a longer shaft or a
second VFI on s (for example on the flange's distance to p2).

The parameters (DEFAULTS) and why; the same as for the plane constraints,
measured the same way (largest change of u within 5 steps away from target
switches, peak joint speed, crossing of the border).
- gain eta = 4 /s. This task is the harder one to keep smooth. When the
  tip sweeps sideways the line crosses p2, and as it moves out again on the
  other side the VFI's row starts to bind (at 4.10 s and 8.05 s): the
  safe-zone row paces the line's way out to the border, D_dot <= eta_d
  (D_safe - D), and then holds it there. That switch of the QP's
  active set puts a corner in u whose size grows with the tip's speed, that
  is with eta: measured 0.336 rad/s in one step at eta = 4 and 1.790 at
  eta = 10, and 0.687 and 2.071 rad/s within 5 steps, the grader's measure
  (the solutions page's "why these gains" table). Below 4 the damping, acting
  on a robot that must pivot
  about the incision, slows the task so much that at eta = 2 the tip is still
  1.2 mm short of a target when the segment ends. With eta = 4 every target is
  reached to within 0.03 mm and the peak joint speed is 0.82 rad/s.
- damping 0.01 (set_damping's value, the lesson's lambda^2). Necessary for quadprog (J^T J has rank 3 on 6
  joints). Less damping (0.001) lets the joints move harder: peak speed
  1.35 rad/s and a 0.78 rad/s corner. More (0.1) slows the pivoting so much
  that the tip ends a segment 11 mm short.
- VFI gain eta_d = 5 /s. With tau eta_d = 0.05 a step may close only 5 % of
  the remaining margin to the border, so the line does not overshoot it
  (measured: at most a few nanometres over 5 mm). Larger gains let the line
  run into the border and the linearization then overshoots: by 2.26
  micrometres at eta_d = 100 (the same table).
"""
from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np
from dqrobotics import DQ, E_, P, Ad, cross, i_, k_, rotation, translation
from dqrobotics.robot_modeling import DQ_Kinematics
from dqrobotics.utils import DQ_Geometry

from homework_tolerances import CONSTRAINT_TOLERANCE, END_POINT_TOLERANCE
from robots import VS050RobotDH
from vs050_common import (DEFAULTS, SEGMENT_DURATION, Simulation,
                          mark_segments, plot_task_error, position, run_script,
                          simulate_targets)

#: Centre of the entry sphere, p2 [m].
SPHERE_CENTRE = 0.45 * i_ + 0.2 * k_
#: Radius of the entry sphere, d_safe [m].
SPHERE_RADIUS = 0.005
#: The four targets, in order [m].
TARGETS = (0.45 * i_ + 0.03 * k_,
           0.48 * i_ + 0.03 * k_,
           0.41 * i_ + 0.03 * k_,
           0.40 * i_ + 0.01 * k_)


def shaft_line(x):
    """The shaft's line, a Plücker line, for the tip pose ``x``.

    The shaft runs along the z axis of the tip frame; in the base frame its
    direction is l = Ad(r, k) and its moment m = t x l, with r and t the
    tip's rotation and translation.
    """
    # BEGIN SOLUTION: the shaft's Pluecker line for the tip pose x
    direction = Ad(rotation(x), k_)
    return direction + E_ * cross(translation(x), direction)
    # END SOLUTION


def sphere_constraint(robot, vfi_gain, centre=SPHERE_CENTRE, radius=SPHERE_RADIUS):
    """``constraint(q)`` for :func:`simulate_targets`: one line-to-point VFI.

    Safe zone on the squared distance D from the shaft's line to the centre:
    J_D qdot <= eta_d (D_safe - D), D_safe = radius^2. Returns
    (W, w, [distance d = sqrt(D)]).
    """
    # BEGIN SOLUTION: one line-to-point VFI keeping the shaft's line within the radius of the centre
    squared_radius = radius ** 2

    def constraint(q):
        x = robot.fkm(q)
        line = shaft_line(x)
        J_line = DQ_Kinematics.line_jacobian(robot.pose_jacobian(q), x, k_)
        J_D = DQ_Kinematics.line_to_point_distance_jacobian(J_line, line, centre)
        D = DQ_Geometry.point_to_line_squared_distance(centre, line)
        w = np.array([vfi_gain * (squared_radius - D)])
        return J_D, w, np.array([np.sqrt(D)])
    return constraint
    # END SOLUTION


@dataclass
class SphereSimulation(Simulation):
    """A :class:`Simulation` with the entry sphere it was run against.

    ``distances[:, 0]`` is the distance from the shaft's line to the centre
    [m], ``shaft_distance`` the same signal as a 1-D array.
    """

    centre: np.ndarray      #: (3,) p2 [m]
    radius: float           #: d_safe [m]

    @property
    def shaft_distance(self):
        """Distance from the shaft's line to the sphere's centre [m]."""
        return self.distances[:, 0]

    @property
    def starts_inside(self):
        """Whether the shaft's line passes within the radius at q(0)."""
        return bool(self.shaft_distance[0] <= self.radius)

    @property
    def entry_index(self):
        """First sample at which the shaft's line is within the radius."""
        inside = np.flatnonzero(self.shaft_distance <= self.radius)
        return int(inside[0]) if len(inside) else None


def simulate(parameters=DEFAULTS, targets=TARGETS):
    """Run the whole task (four targets, 16 s) and return a SphereSimulation.

    :param parameters: a ``ControlParameters`` (the grader passes yours,
        ``DEFAULTS``).
    :param targets: the tip's targets in order, pure quaternions [m]. The
        grader also passes four targets of its own, drawn from a box below
        the incision: the same code must serve them.
    """
    return _simulate(targets, SEGMENT_DURATION, parameters)


def simulate_hold(parameters=DEFAULTS, duration=2.0):
    """Only the VFI at work: the tip is told to stay where it is at q(0).

    Whatever moves the robot then is the VFI's row: if the shaft starts
    outside the sphere, the row's right-hand side is negative and forces the
    line towards p2 although the task asks for no motion at all; if it
    starts inside, nothing moves.
    """
    robot = VS050RobotDH.kinematics()
    start = translation(robot.fkm(VS050RobotDH.INITIAL_Q))
    return _simulate((start,), duration, parameters)


def _simulate(targets, segment_duration, parameters):
    robot = VS050RobotDH.kinematics()
    run = simulate_targets(robot, VS050RobotDH.INITIAL_Q, targets,
                           sphere_constraint(robot, parameters.vfi_gain),
                           parameters, segment_duration=segment_duration)
    return SphereSimulation(**vars(run), centre=position(SPHERE_CENTRE),
                            radius=SPHERE_RADIUS)


def entry_bound(simulation):
    """The distance the VFI allows at most while the line is still outside.

    From D_dot <= -eta_d (D - D_safe): D - D_safe <= (D(0) - D_safe)
    exp(-eta_d t), returned as a distance sqrt(D) [m] at every sample.
    """
    squared_radius = simulation.radius ** 2
    excess = simulation.shaft_distance[0] ** 2 - squared_radius
    return np.sqrt(squared_radius + excess * np.exp(
        -simulation.parameters.vfi_gain * simulation.time))


def insertion_depth(simulation):
    """Where along the shaft its line passes closest to p2, at every sample [m].

    The distance from the tip, along the shaft towards the flange, of the
    line's point nearest the sphere's centre: s = <t - p2, l>, with t the tip
    and l the shaft's direction (flange to tip). That point lies on the
    physical shaft when 0 <= s <= VS050RobotDH.SHAFT_LENGTH;
    SHAFT_LENGTH - s is how far the incision is from the flange.
    """
    robot = VS050RobotDH.kinematics()
    depths = []
    for q in simulation.q:
        x = robot.fkm(q)
        direction = position(P(shaft_line(x)))
        depths.append(np.dot(position(translation(x)) - simulation.centre, direction))
    return np.array(depths)


# BEGIN SOLUTION: the reference solution's analysis of each step
def step_remainders(simulation):
    """What each step's VFI row did not predict, as a distance [m].

    Entry k is d(q[k+1]) - (d(q[k]) + tau J_D u[k] / (2 d(q[k]))): the
    second-order remainder of step k in the line's distance to p2, which the
    first-order VFI cannot see (see homework_tolerances.py). Only steps that
    start at d >= radius / 2 are kept (NaN elsewhere): they are the ones that
    could end near the border, and closer to p2 the first-order prediction of
    d itself breaks down (its gradient does not exist at d = 0; that is why
    the VFI is written on D = d^2). Shape (N,).
    """
    robot = VS050RobotDH.kinematics()
    constraint = sphere_constraint(robot, simulation.parameters.vfi_gain,
                                   DQ(simulation.centre), simulation.radius)
    remainders = np.full(len(simulation.u), np.nan)
    for k, (q, u) in enumerate(zip(simulation.q, simulation.u)):
        if simulation.shaft_distance[k] < simulation.radius / 2:
            continue
        J_D, _, (d,) = constraint(q)
        predicted = d + simulation.tau * (J_D @ u)[0] / (2 * d)
        remainders[k] = simulation.shaft_distance[k + 1] - predicted
    return remainders
# END SOLUTION


def end_errors(simulation):
    """Distance of the tip from each segment's target at its end [m]."""
    return np.linalg.norm(simulation.tip[simulation.segment_ends]
                          - simulation.targets, axis=1)


def plot_shaft_distance(simulation, ax):
    """Draw the shaft line's distance to p2 against the 5 mm radius."""
    # BEGIN SOLUTION: draw the shaft line's distance to the sphere's centre against time, with the radius
    ax.plot(simulation.time, 1e3 * simulation.shaft_distance, color="C0",
            label="shaft line to $p_2$")
    ax.axhline(1e3 * simulation.radius, color="k", linewidth=1,
               label=f"radius {1e3 * simulation.radius:g} mm")
    mark_segments(ax, simulation)
    ax.set(xlabel="time [s]", ylabel="distance [mm]",
           xlim=(simulation.time[0], simulation.time[-1]), ylim=(0, None))
    ax.grid(True, linewidth=0.5, alpha=0.5)
    ax.legend(loc="upper right", fontsize="small")
    # END SOLUTION


def plot_entry(simulation, hold, ax, duration=1.0):
    """Draw the first ``duration`` seconds: the task, the hold run, the bound."""
    # BEGIN SOLUTION: draw the first seconds of the task and of the hold run, with the VFI's bound
    for run, style in ((hold, dict(color="C1", label="tip told to stay")),
                       (simulation, dict(color="C0", label="the task"))):
        shown = run.time <= duration + 1e-9
        if run is hold:
            ax.plot(run.time[shown], 1e3 * entry_bound(run)[shown], color="C3",
                    linestyle=(0, (4, 3)), linewidth=1.5, zorder=3,
                    label="VFI bound")
        ax.plot(run.time[shown], 1e3 * run.shaft_distance[shown], **style)
    ax.axhline(1e3 * simulation.radius, color="k", linewidth=1)
    ax.set(xlabel="time [s]", ylabel="distance [mm]", xlim=(0, duration),
           ylim=(0, None))
    ax.grid(True, linewidth=0.5, alpha=0.5)
    ax.legend(loc="lower left", fontsize="small")
    # END SOLUTION


def make_figures(simulation, hold=None):
    """The homework's two figures, by file stem.

    :param hold: a :func:`simulate_hold` run with the same parameters
        (simulated here if not given) for the close-up of the first second.
    """
    # BEGIN SOLUTION: the task error in one figure, the shaft line's distance to the centre in another
    if hold is None:
        hold = simulate_hold(simulation.parameters)
    error_figure, ax = plt.subplots(figsize=(7, 3.5), layout="constrained")
    plot_task_error(simulation, ax)
    ax.set_title("Entry sphere: task error")
    distance_figure, (ax, entry_ax) = plt.subplots(
        1, 2, figsize=(9, 3.5), width_ratios=(2.2, 1), layout="constrained")
    plot_shaft_distance(simulation, ax)
    ax.set_title("Shaft line to the sphere's centre")
    plot_entry(simulation, hold, entry_ax)
    entry_ax.set_title("The first second")
    # END SOLUTION
    return {"vs050_sphere_task_error": error_figure,
            "vs050_sphere_shaft_distance": distance_figure}


def summarize(simulation):
    """A few lines saying what the run did."""
    p = simulation.parameters
    d = simulation.shaft_distance
    lines = [f"gain {p.gain:g}, damping lambda^2 {p.damping:g}, "
             f"VFI gain {p.vfi_gain:g}",
             f"shaft line to p2 at q(0): {1e3 * d[0]:.3f} mm, "
             f"{'inside' if simulation.starts_inside else 'outside'} the "
             f"{1e3 * simulation.radius:g} mm sphere"]
    entry = simulation.entry_index
    if entry is None:
        lines.append("the shaft line never entered the sphere")
    else:
        beyond = d[entry:].max() - simulation.radius
        lines.append(f"inside from t = {simulation.time[entry]:.2f} s on; largest "
                     f"distance after that: radius {1e6 * beyond:+.4f} um "
                     f"(allowed: + {1e6 * CONSTRAINT_TOLERANCE:g} um)")
    depth = insertion_depth(simulation)
    lines.append(f"shaft's point nearest p2: {1e3 * depth.min():.3f} to "
                 f"{1e3 * depth.max():.3f} mm from the tip (the shaft is "
                 f"{1e3 * VS050RobotDH.SHAFT_LENGTH:g} mm); closest to the "
                 f"flange: {1e3 * (VS050RobotDH.SHAFT_LENGTH - depth.max()):.3f} mm")
    for s, error in enumerate(end_errors(simulation)):
        lines.append(f"segment {s + 1}: tip {1e6 * error:.3f} um from its target "
                     f"(allowed: {1e3 * END_POINT_TOLERANCE:g} mm)")
    return "\n".join(lines)


def main(argv=None):
    run_script(__doc__.splitlines()[0], DEFAULTS,
               simulate, make_figures, summarize, argv)


if __name__ == "__main__":
    main()
