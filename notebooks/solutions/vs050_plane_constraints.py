"""DQ8 homework, part 1: keep the VS050's tool tip inside a 5 cm cube.

Run ``python vs050_plane_constraints.py --help`` for the options.

The task. A translation controller (tau = 0.01 s) takes the tip of the 20 cm
shaft to four targets in order, 4 s of simulated time each:
0.60 i + 0.08 k, 0.20 i + 0.15 k, 0.45 i + 0.08 k and 0.45 i + 0.0 k.
Six planes bound a cube of side 5 cm centred at p1 = 0.45 i + 0.08 k, and one
point-to-plane VFI per plane keeps the tip inside it, and each segment must
end as close to its target as the cube allows (the target itself when it
lies inside).

What the grader calls (keep these names and signatures):
cube_planes() for the homework's cube; plane_constraint(robot, planes,
vfi_gain) with a robot, six planes (name, n + E_ d) and a VFI gain of its
own, whose constraint(q) must return the rows W, w of one point-to-plane
VFI per plane, -J_d qdot <= eta_d d (in any order, each row scaled by any
positive factor); DEFAULTS (your parameters); and this script with
--figures DIR and --gain, --damping, --vfi-gain of its own. The grader
runs the motion itself: at every step of its own control loop, on the
homework's targets and on four of its own, it asks your model for the pose
and its Jacobian and your constraint for its rows, checks them against its
own, and moves the robot with your DEFAULTS; it compares your figures with
its own run for the parameters it gave the script (see
homework_tolerances.py).

The planes. A plane is the dual quaternion pi = n + E_ d, with n its unit
normal and d = <n, p> for any point p of the plane. The signed distance of a
point t to it, <t, n> - d, is positive on the side n points to. With every
normal pointing into the cube, "inside" means all six distances >= 0: the
cube is the intersection of six half-spaces. For the face x = 0.425 the
inward normal is +i (d = 0.425); for the opposite face x = 0.475 it is -i
and d = <-i, 0.475 i> = -0.475. The other four follow the same pattern.

The VFI. Outside a plane is a restricted zone with d_safe = 0, so the
distance d may shrink at most exponentially: d_dot >= -eta_d d. With
d_dot = J_d qdot, each plane contributes the row -J_d qdot <= eta_d d.

The parameters (DEFAULTS) and why. "Smooth" is measured on the control
signal u: how much a joint velocity changes within 5 steps away from the
target switches (where the set-point jumps and u must jump with it), the
peak joint speed, and whether the tip ever crosses a face.
- VFI gain eta_d = 5 /s. It does more than brake at a face: every motion
  inside the cube approaches some face, and the tip may approach a face at
  distance d no faster than eta_d d, so eta_d sets the speed of the whole
  task. Sent beyond a face, the tip glides onto it with time constant
  1/eta_d = 0.2 s: once the VFI is what holds it back, each step leaves
  (1 - tau eta_d) = 95 % of the distance, 0.95^400 ~ 1e-9 of it after a 4 s
  segment. Faces the target is not beyond are left alone (the y faces stay
  25 mm away throughout). In discrete time each step may
  close at most tau eta_d = 5 % of the remaining distance, so the tip never
  overshoots (measured: the smallest distance to a face stays positive). With
  eta_d = 1/tau = 100 the tip is stopped in a single step: the joint
  velocities jump by about 1 rad/s in one step and the tip crosses a face by
  about 6 micrometres. With eta_d = 1 the tip is still about 1 mm short of the
  cube's faces when a segment ends.
- gain eta = 4 /s. Where no constraint holds it back the task error decays
  like exp(-eta t): a time constant of 0.25 s, 16 of them per segment. Here
  the VFIs, not the gain, limit the speed (eta_d d is the slower of the two
  for targets beyond a face), so a larger gain changes little; 4 is chosen
  because the entry-sphere task needs it (see that script) and one set of
  parameters serves both tasks.
- damping 0.01 (the value given to set_damping, which DQ Robotics puts as
  0.01 I next to J^T J in the QP's Hessian: the lesson's lambda^2, so
  lambda = 0.1). It cannot be zero: J^T J of a 3-D task on 6 joints has rank 3, and
  quadprog rejects a Hessian that is not positive definite. It also selects,
  among the many joint velocities that give the same tip velocity, a small
  one. The damping scales the rate of convergence along each singular
  direction of the task Jacobian by sigma^2 / (sigma^2 + lambda^2), here
  sigma^2 / (sigma^2 + 0.01). The singular values sigma of the tip's
  translation Jacobian (translation_singular_values in vs050_common) stay
  between 0.244 and 0.721 m/rad on this path and between 0.228 and
  0.763 m/rad on the entry-sphere path, so with 0.01 no direction keeps less
  than 84 % of its rate. A damping of 1, as for the lesson's robot with 1 m
  links, would leave the slowest direction about 5 % of it, and the targets
  far from reached after 4 s.
Measured with these values: peak joint speed 0.8 rad/s, largest change of
a joint velocity within 5 steps away from the switches 0.19 rad/s (0.04 in
one step), every segment ends within a micrometre of its expected point.
"""
from dataclasses import dataclass

import matplotlib.pyplot as plt
import numpy as np
from dqrobotics import E_, i_, j_, k_, translation, vec4
from dqrobotics.robot_modeling import DQ_Kinematics
from dqrobotics.utils import DQ_Geometry

from homework_tolerances import CONSTRAINT_TOLERANCE, END_POINT_TOLERANCE
from robots import VS050RobotDH
from vs050_common import (DEFAULTS, Simulation, mark_segments,
                          plot_task_error, position, run_script,
                          simulate_targets)

#: Centre of the cube [m].
CUBE_CENTRE = 0.45 * i_ + 0.08 * k_
#: Half of the cube's side [m].
CUBE_HALF_SIDE = 0.025
#: The four targets, in order [m].
TARGETS = (0.60 * i_ + 0.08 * k_,
           0.20 * i_ + 0.15 * k_,
           0.45 * i_ + 0.08 * k_,
           0.45 * i_ + 0.0 * k_)


def cube_planes(centre=CUBE_CENTRE, half_side=CUBE_HALF_SIDE):
    """The six faces of an axis-aligned cube as planes with inward normals.

    :returns: a list of (name, plane) pairs, the plane ``n + E_ d``.
    """
    # BEGIN SOLUTION: the six faces of the cube, each with its normal pointing into the cube
    planes = []
    for axis, name in ((i_, "x"), (j_, "y"), (k_, "z")):
        for sign, side in ((1.0, "min"), (-1.0, "max")):
            normal = sign * axis
            # The face lies half a side from the centre, against the normal.
            point = centre - half_side * normal
            d = float(np.dot(vec4(normal), vec4(point)))
            planes.append((f"{name} {side}", normal + E_ * d))
    return planes
    # END SOLUTION


def nearest_cube_point(target, centre=CUBE_CENTRE, half_side=CUBE_HALF_SIDE):
    """The point of the cube nearest to ``target`` (an (x, y, z) array)."""
    # BEGIN SOLUTION: where the tip should end when the target is outside the cube
    c = position(centre)
    return np.clip(target, c - half_side, c + half_side)
    # END SOLUTION


def plane_constraint(robot, planes, vfi_gain):
    """``constraint(q)`` for :func:`simulate_targets`: one VFI per plane.

    Row of plane pi: -J_d qdot <= eta_d d, with d the tip's signed distance
    to pi and J_d its Jacobian. Returns (W, w, the six distances).
    """
    # BEGIN SOLUTION: one point-to-plane VFI per plane, keeping the tip on the side the normal points to
    def constraint(q):
        x = robot.fkm(q)
        t = translation(x)
        Jt = DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q), x)
        rows, distances = [], []
        for _, plane in planes:
            rows.append(-DQ_Kinematics.point_to_plane_distance_jacobian(Jt, t, plane))
            distances.append(DQ_Geometry.point_to_plane_distance(t, plane))
        distances = np.array(distances)
        return np.vstack(rows), vfi_gain * distances, distances
    return constraint
    # END SOLUTION


@dataclass
class PlaneSimulation(Simulation):
    """A :class:`Simulation` with the cube it was run against.

    ``distances[:, p]`` is the tip's signed distance to ``planes[p]`` [m].
    """

    plane_names: list
    planes: list             #: the six planes, dual quaternions
    expected_ends: np.ndarray  #: (4, 3) nearest cube point to each target


def simulate(parameters=DEFAULTS, targets=TARGETS):
    """Run the whole task (four targets, 16 s) and return a PlaneSimulation.

    :param parameters: a ``ControlParameters`` (the grader passes yours,
        ``DEFAULTS``).
    :param targets: the tip's targets in order, pure quaternions [m]. The
        grader also passes four targets of its own, within
        PLANE_TARGET_HALF_SIDE (homework_tolerances.py) of the cube's centre
        in each coordinate: the same code must serve them.
    """
    robot = VS050RobotDH.kinematics()
    named_planes = cube_planes()
    run = simulate_targets(robot, VS050RobotDH.INITIAL_Q, targets,
                           plane_constraint(robot, named_planes, parameters.vfi_gain),
                           parameters)
    return PlaneSimulation(
        **vars(run),
        plane_names=[name for name, _ in named_planes],
        planes=[plane for _, plane in named_planes],
        expected_ends=np.array([nearest_cube_point(t) for t in run.targets]),
    )


def end_errors(simulation):
    """Distance of the tip from each segment's expected end point [m]."""
    return np.linalg.norm(simulation.tip[simulation.segment_ends]
                          - simulation.expected_ends, axis=1)


def step_remainders(simulation):
    """What each step's VFI rows did not predict, per face [m].

    Row k of the result is d(q[k+1]) - (d(q[k]) + tau J_d u[k]) for the six
    faces: the second-order remainder of the step that the first-order VFI
    cannot see (see homework_tolerances.py). Shape (N, 6).
    """
    robot = VS050RobotDH.kinematics()
    planes = list(zip(simulation.plane_names, simulation.planes))
    constraint = plane_constraint(robot, planes, simulation.parameters.vfi_gain)
    remainders = []
    for q, u, reached in zip(simulation.q, simulation.u, simulation.distances[1:]):
        W, _, distances = constraint(q)
        predicted = distances - simulation.tau * (W @ u)   # W holds -J_d
        remainders.append(reached - predicted)
    return np.array(remainders)


def plot_plane_distances(simulation, axes):
    """Draw the tip's signed distance to each plane, one plane per axes."""
    # BEGIN SOLUTION: draw the tip's signed distance to each plane, one plane per axes
    for p, ax in enumerate(np.ravel(axes)):
        ax.plot(simulation.time, 1e3 * simulation.distances[:, p], color="C0")
        ax.axhline(0.0, color="k", linewidth=1)
        mark_segments(ax, simulation)
        ax.set(title=f"face {simulation.plane_names[p]}",
               ylim=(-5, 55), xlim=(simulation.time[0], simulation.time[-1]))
        ax.grid(True, linewidth=0.5, alpha=0.5)
    for ax in np.asarray(axes)[-1]:
        ax.set_xlabel("time [s]")
    for ax in np.asarray(axes)[:, 0]:
        ax.set_ylabel("distance [mm]")
    # END SOLUTION


def plot_end_point_distance(simulation, ax):
    """Draw the tip's distance to the expected end point of each segment."""
    # BEGIN SOLUTION: draw the tip's distance to where each segment should end, against time
    expected = simulation.expected_ends[simulation.target_index]
    ax.plot(simulation.time, 1e3 * np.linalg.norm(simulation.tip - expected, axis=1),
            color="k", linewidth=1.5)
    mark_segments(ax, simulation)
    ax.set(xlabel="time [s]", ylabel="tip - nearest cube point [mm]",
           xlim=(simulation.time[0], simulation.time[-1]), ylim=(0, None))
    ax.grid(True, linewidth=0.5, alpha=0.5)
    # END SOLUTION


def make_figures(simulation):
    """The homework's two figures, by file stem."""
    # BEGIN SOLUTION: the task error in one figure, the tip's distance to each plane in another (one subplot per plane)
    error_figure, (ax, end_ax) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True,
                                              layout="constrained")
    plot_task_error(simulation, ax)
    ax.set(title="Plane constraints: task error", xlabel=None)
    plot_end_point_distance(simulation, end_ax)
    end_ax.set_title("Distance to the cube's point nearest to the target")
    distance_figure, axes = plt.subplots(2, 3, figsize=(9, 5), sharex=True,
                                         sharey=True, layout="constrained")
    plot_plane_distances(simulation, axes)
    distance_figure.suptitle("Signed distance of the tool tip to each face "
                             "(inward normals: inside is positive)")
    # END SOLUTION
    return {"vs050_plane_task_error": error_figure,
            "vs050_plane_distances": distance_figure}


def summarize(simulation):
    """A few lines saying what the run did."""
    p = simulation.parameters
    worst = simulation.distances.min()
    lines = [f"gain {p.gain:g}, damping lambda^2 {p.damping:g}, "
             f"VFI gain {p.vfi_gain:g}",
             f"smallest signed distance to a face: {1e6 * worst:+.4f} um "
             f"(allowed: >= -{1e6 * CONSTRAINT_TOLERANCE:g} um)"]
    for s, error in enumerate(end_errors(simulation)):
        lines.append(f"segment {s + 1}: tip {1e6 * error:.3f} um from its expected "
                     f"end point {simulation.expected_ends[s]} "
                     f"(allowed: {1e3 * END_POINT_TOLERANCE:g} mm)")
    return "\n".join(lines)


def main(argv=None):
    run_script(__doc__.splitlines()[0], DEFAULTS,
               simulate, make_figures, summarize, argv)


if __name__ == "__main__":
    main()
