"""Exercises 6, 7 and 9 of the lesson, about section 8.1's walls: plane
normals for a given allowed side, one padded row of the wall constraint,
and an open exercise, a third wall."""
import numpy as np
from dqrobotics import DQ, D, E_, P, i_, is_plane, j_, k_, translation, vec4
from dqrobotics.robot_modeling import DQ_Kinematics
from dqrobotics.utils import DQ_Geometry

from robots.exercises import rows
from robots.exercises.feedback import (CORRECT, NOT_YET, BadInput, NotAnswered, answered,
                                       array, close, first_difference, number, one_row,
                                       positive_factor, shape_of, verdict)
from robots.exercises.registry import LESSON, exercise
from robots.seven_dof_planar import SevenDofPlanarRobotDH


def _plane_problem(plane, name):
    """Why the DQ `plane` is not a plane for DQ Robotics (is_plane, whose
    distance functions refuse anything else), or None."""
    if is_plane(plane):
        return None
    normal, d_part = vec4(P(plane)), vec4(D(plane))
    norm = np.linalg.norm(normal)
    if abs(normal[0]) < 1e-12 and np.abs(d_part[1:]).max() < 1e-12 and abs(norm - 1) > 1e-12:
        return (f"{name} is not a plane: its normal has norm {norm:.6g}, and DQ Robotics "
                "needs a unit normal (1 within 1e-12). Make it unit with numpy, without "
                "rounding: a DQ cannot be divided by a number, so multiply it by "
                "1 / np.sqrt(...) or use normalize(...); then compute d_pi with the unit "
                "normal.")
    return (f"{name} is not a plane: its primary part must be a unit pure quaternion "
            "(the normal) and its dual part a real number (d_pi).")


#: A point this close to a plane [m] is on it, for exercise 6's check.
ON_PLANE = 1e-6


def _diagnose_plane(plane, name, points_on, allowed_point):
    """Problems of one plane: is it a plane, the right set of points, and
    is `allowed_point` on its positive side."""
    if not isinstance(plane, DQ):
        raise BadInput(f"{name} must be a DQ, written like the walls of section 8.1 "
                       f"(for example -j_ - 2*E_); yours is a {type(plane).__name__}.")
    problem = _plane_problem(plane, name)
    if problem:
        return problem
    # Within 1e-6 m, the precision of d_pi typed to 7 digits or of float32: the
    # normal itself must be unit to 1e-12 (DQ Robotics' is_plane, above).
    on_plane = [abs(DQ_Geometry.point_to_plane_distance(point, plane)) < ON_PLANE
                for point in points_on]
    if not all(on_plane):
        mirrored = P(plane) - E_ * D(plane)
        if all(abs(DQ_Geometry.point_to_plane_distance(point, mirrored)) < ON_PLANE
               for point in points_on):
            return (f"{name} has the right normal line but lies on the other side of the "
                    "origin: its dual part has the wrong sign. d_pi = <p, n_pi> for any "
                    "point p of the plane, with the normal you chose.")
        return (f"{name} does not pass through the wall's points: d_pi = <p, n_pi> for a "
                "point p of the wall, and the normal is perpendicular to the wall.")
    if DQ_Geometry.point_to_plane_distance(allowed_point, plane) < 0:
        return (f"{name} is the right set of points, but its normal points away from the "
                "allowed side: the robot's base has a negative distance, so the constraint "
                "would take the robot for inside the restricted zone, ask it to move "
                "towards the wall, and not stop it there (section 8.1's warning).")
    return None


@exercise(LESSON, 6)
def diagnose_plane_normals(wall_a, wall_b):
    """wall_a: the plane x = 8 with the base (the origin) on its allowed side;
    wall_b: the plane through 4i and 4j perpendicular to the x-y plane
    (x + y = 4), with the base on its allowed side."""
    answered(wall_a, wall_b)
    origin = DQ([0])
    problems = [problem for problem in (
        _diagnose_plane(wall_a, "wall_a", (8 * i_, 8 * i_ + 5 * j_, 8 * i_ - 3 * k_), origin),
        _diagnose_plane(wall_b, "wall_b", (4 * i_, 4 * j_, 4 * i_ + 2 * k_), origin),
    ) if problem]
    return verdict(problems, "Both planes are the walls, with normals towards the robot.")



def wall_row(robot, q, frame, wall, eta_d, pad_front=False, d_safe=0.0):
    """The row (-J_d, eta_d (d - d_safe)) of the wall constraint for the joint
    frame robot.fkm(q, frame) and `wall` (a restricted zone d_safe beyond the
    wall's own side; section 8.1 has d_safe = 0): the frame's pose Jacobian
    padded with zeros to n columns, on the right (the joints beyond the
    frame), or on the left with pad_front (a mistake the check recognizes)."""
    n = robot.get_dim_configuration_space()
    x_i = robot.fkm(q, frame)
    J_i = np.zeros((8, n))
    columns = slice(n - frame - 1, n) if pad_front else slice(0, frame + 1)
    J_i[:, columns] = robot.pose_jacobian(q, frame)
    t_i = translation(x_i)
    Jt_i = DQ_Kinematics.translation_jacobian(J_i, x_i)
    J_d = DQ_Kinematics.point_to_plane_distance_jacobian(Jt_i, t_i, wall).reshape(-1)
    return -J_d, eta_d * (DQ_Geometry.point_to_plane_distance(t_i, wall) - d_safe)


@exercise(LESSON, 7)
def diagnose_padded_row(W_row, w_entry, robot, q, frame, wall, eta_d, d_safe=0.0):
    """The row (W_row, w_entry) of the wall constraint for the joint frame
    robot.fkm(q, frame) and `wall`, keeping the frame at least d_safe from
    the wall (a restricted zone: d_tilde = d - d_safe), or a positive
    multiple of both (the same constraint). W_row 1-D or 1 x n, w_entry a
    number or a one-entry array."""
    answered(W_row, w_entry)
    n = robot.get_dim_configuration_space()
    eta_d, d_safe = number(eta_d, "eta_d"), number(d_safe, "d_safe")
    W_ref, w_ref = wall_row(robot, q, frame, wall, eta_d, d_safe=d_safe)
    d = w_ref / eta_d + d_safe if eta_d else 0.0     # the frame's distance to the wall
    W_row = array(W_row, "W_row")
    if W_row.size == frame + 1:
        raise BadInput(f"W_row has {frame + 1} entries: pose_jacobian(q, {frame}) has "
                       f"{frame + 1} columns, one per joint that moves the frame. Pad it "
                       f"with zeros to n = {n} columns, so the row multiplies all of qdot.")
    W_row, w_entry = one_row(W_row, w_entry, n)

    # A positive factor on both sides is the same constraint: take it out.
    # The bound is then judged as the row is, with close(): a row of central
    # differences, of float32 or typed to 7 digits, and its right bound pass.
    factor = positive_factor(W_row, W_ref)
    W_row, w_entry = W_row / factor, w_entry / factor
    problems = []
    if not close(W_row, W_ref):
        if close(W_row, -W_ref) and not close(w_entry, w_ref) and not close(w_entry, -w_ref):
            # Both parts belong to a plane with the opposite normal: most likely
            # the other wall of section 8.1, not a sign slip in this row.
            problems.append("W_row and w_entry are the row of a plane whose normal is "
                            "opposite to this wall's: did you take the other wall? The "
                            "exercise's wall is the one passed to the check (section 8.1's "
                            "bottom wall, normal +j).")
        elif close(W_row, -W_ref):
            problems.append("W_row has the wrong sign: keeping a distance from decreasing "
                            "too fast is -J_d qdot <= eta_d d.")
        elif close(W_row, wall_row(robot, q, frame, wall, eta_d, pad_front=True)[0]):
            problems.append("W_row is padded on the wrong side: column j belongs to joint "
                            "j + 1, and the joints beyond the frame are the last columns.")
        elif frame + 1 < n and close(W_row, wall_row(robot, q, frame + 1, wall, eta_d)[0]):
            problems.append(f"W_row belongs to the next frame: fkm(q, {frame}) is the end of "
                            f"link {frame + 1} (Python counts from zero).")
        elif frame > 0 and close(W_row, wall_row(robot, q, frame - 1, wall, eta_d)[0]):
            problems.append(f"W_row belongs to the previous frame: use fkm(q, {frame}) and "
                            f"pose_jacobian(q, {frame}).")
        elif close(W_row, wall_row(robot, q, n - 1, wall, eta_d)[0]):
            problems.append("W_row is the end effector's row: use the joint frame's pose "
                            f"and Jacobian, fkm(q, {frame}) and pose_jacobian(q, {frame}).")
        else:
            index = first_difference(W_row, W_ref)[0]
            problems.append(f"W_row[{index}] is the first wrong entry.")
    other_wall = bool(problems) and problems[0].startswith("W_row and w_entry are")
    if not close(w_entry, w_ref) and not other_wall:
        if close(w_entry, -w_ref):
            problems.append("w_entry has the wrong sign: the frame is on the allowed side, "
                            "so its distance is positive.")
        elif d_safe != 0 and close(w_entry, eta_d * d):
            problems.append("w_entry leaves out the margin: the frame must stay d_safe from "
                            "the wall, so the distance that must not vanish is "
                            "d_tilde = d - d_safe (section 6), and the bound is eta_d d_tilde.")
        elif d_safe != 0 and close(w_entry, eta_d * (d + d_safe)):
            problems.append("w_entry adds the margin: for a restricted zone d_tilde = d - d_safe "
                            "is what is left before the frame is too close.")
        elif d_safe != 0 and close(w_entry, (eta_d * d - d_safe)):
            problems.append("w_entry: the gain multiplies the whole of d_tilde = d - d_safe, "
                            "margin included.")
        elif eta_d != 1 and close(w_entry, w_ref / eta_d):
            problems.append("w_entry lacks the gain eta_d.")
        else:
            problems.append("w_entry is wrong: it is eta_d times d_tilde, the frame's "
                            "distance to the wall minus the margin d_safe.")
    scaled = "" if abs(factor - 1) < 1e-6 else ", times a positive factor (the same constraint)"
    return verdict(problems, "This is the row that wall_constraint builds for this frame "
                   f"and wall{scaled}.")



# Exercise 9 judges the learner's rows, not a simulated motion. A VFI bounds
# only the first-order change of a distance: in the lesson's sampled loop one
# step of the two-wall run misses its first-order prediction by up to
# 38.2 mm (section 8.1 prints it), so a right constraint can let a frame
# overshoot a wall that the arm meets at speed, and a test by simulation
# could reject a right answer. So the check compares the rows with those of
# the walls at every configuration of the two-wall run, all 401: row by row
# where they are the walls' rows (cheap), and by their feasible sets where
# they are not (rows.compare: its slab bound spares most linear programs,
# and the rest at one configuration are solved as one). A row that restricts
# qdot at any configuration of the run fails, also one that binds only
# between the samples of a coarser check; one that binds only between two
# of these samples passes, as it would any sampled check (the statement says
# so, and tests/lesson shows one: -qdot_7 <= 100, which binds between
# samples 29 and 30 only). For the message, the controller's command with
# and without a restricting row says whether it also changes the motion.
# Section 8.1's example, whose commands the check compares: the translation
# controller (gain 10, lambda^2 = 1) towards 7j.
EXAMPLE_GAIN, EXAMPLE_DAMPING, EXAMPLE_TARGET = 10.0, 1.0, 7 * j_
# Commands closer than this (relative to 1 + |u|) are the same command: far
# above quadprog's round-off, far below any change of the motion.
COMMAND_TOLERANCE = 1e-6


def joint_frame_distances(robot, q, wall):
    """The signed distance of every joint frame to `wall`, at q."""
    return np.array([DQ_Geometry.point_to_plane_distance(translation(robot.fkm(q, i)), wall)
                     for i in range(robot.get_dim_configuration_space())])


def wall_rows(robot, q, walls, eta_d):
    """W and w keeping every joint frame on the positive side of every wall,
    frame by frame and, for each frame, wall by wall (as the lesson's
    wall_constraint stacks them)."""
    rows = [wall_row(robot, q, frame, wall, eta_d)
            for frame in range(robot.get_dim_configuration_space()) for wall in walls]
    return np.vstack([row for row, _ in rows]), np.array([bound for _, bound in rows])


def _plane(value, name):
    """value if it is a plane for DQ Robotics, else BadInput."""
    if not isinstance(value, DQ):
        raise BadInput(f"{name} must be a DQ plane such as i_ - 2*E_; yours is a "
                       f"{type(value).__name__}.")
    problem = _plane_problem(value, name)
    if problem:
        raise BadInput(problem)
    return value


def _learners_rows(constraint, q, n, where):
    """constraint(robot, q), read as (W, w); any failure becomes a message.
    It gets a robot and a q of its own, so that it cannot change the check's."""
    try:
        answer = constraint(SevenDofPlanarRobotDH.kinematics(), np.array(q, dtype=float))
    except (Exception, SystemExit) as error:    # the learner's code: report, don't crash
        text = str(error)
        text = text if len(text) <= 200 else text[:200] + "..."
        raise BadInput(f"Your constraint raised {type(error).__name__} at {where}: "
                       f"{text}") from None
    if answer is None or answer is Ellipsis:
        raise NotAnswered(f"your constraint returns {answer!r}; make it return W and w.")
    if not (isinstance(answer, (tuple, list)) and len(answer) == 2):
        what = (f"a {type(answer).__name__} of {len(answer)}"
                if isinstance(answer, (tuple, list)) else f"a {type(answer).__name__}")
        raise BadInput(f"Your constraint must return two things, W and w (return W, w); "
                       f"it returned {what}.")
    W, w = answer
    try:
        return rows.read(W, w, n, W_name=f"Your constraint's W at {where}",
                         w_name=f"its w at {where}")
    except BadInput as problem:
        shape = shape_of(W)
        if shape is not None and len(shape) == 2 and shape[1] < n:
            raise BadInput(f"{str(problem)[:-1]}: pad joint-frame Jacobians with zeros "
                           f"to n = {n} columns.") from None
        raise


def _row_problem(comparison, W, w, W_ref, w_ref, labels, new_wall, where, changes_command):
    """The first thing wrong with the answer's rows at one configuration,
    in words, or None. labels[j] = (frame, wall index) of reference row j."""
    Wn, wn = rows.normalized(W, w)
    Wr, wr = rows.normalized(W_ref, w_ref)
    unmatched = [i for i in range(len(wn)) if i not in comparison.matched]
    # From the tip inwards: near the base the rows of different walls are
    # parallel (frame 0 moves with joint 1 only), so the tip's say more.
    for j in reversed(comparison.missing):
        frame, wall = labels[j]
        if wall != new_wall and j not in comparison.loosening:
            continue            # a missing old-wall row that the answer implies
        whose = "your wall" if wall == new_wall else f"wall {wall} of walls"
        parallel = [i for i in unmatched if close(Wn[i], Wr[j])]
        opposite = [i for i in unmatched if close(Wn[i], -Wr[j])]
        if parallel:
            return (f"At {where}, your row for joint frame {frame} and {whose} (row "
                    f"{parallel[0]}) has the right W row but the wrong bound: it is eta_d "
                    "times the frame's distance to the wall.")
        if opposite:
            return (f"At {where}, your row for joint frame {frame} and {whose} (row "
                    f"{opposite[0]}) has the wrong sign: keeping a distance from decreasing "
                    "too fast is -J_d qdot <= eta_d d.")
        return (f"At {where}, no row of your W is the row of joint frame {frame} and "
                f"{whose} (-J_d, with the bound eta_d d, up to a positive factor): the "
                "constraint needs one row per joint frame and per wall, rebuilt at each q.")
    if comparison.restricting:
        row = comparison.restricting[0]
        effect = ("; there it changes the controller's command, so the arm would move "
                  "differently" if changes_command else
                  "; there it happens not to change the controller's command, but in "
                  "another motion it would")
        return (f"At {where}, row {row} of your W is none of the walls' rows and forbids "
                f"joint velocities that the walls allow{effect}. The constraint must keep "
                "the joint frames out of the walls and restrict nothing else.")
    return None


def _quick_match(W, w, W_ref, w_ref):
    """(missing, extra): the reference rows that no answer row equals, and
    the answer rows that equal no reference row, both up to a positive
    factor; all rows at once, no linear program."""
    equal = rows.equal_rows(*rows.normalized(W, w), *rows.normalized(W_ref, w_ref))
    return np.flatnonzero(~equal.any(axis=1)).tolist(), np.flatnonzero(~equal.any(axis=0)).tolist()


def _compare(W, w, W_ref, w_ref):
    """rows.compare, or, where the walls' rows leave no feasible qdot (a frame
    beyond a wall), the comparison of the rows alone."""
    try:
        return rows.compare(W, w, W_ref, w_ref)
    except ValueError:
        comparison = rows.Comparison(rows.match(*rows.normalized(W, w),
                                                *rows.normalized(W_ref, w_ref)))
        comparison.loosening = comparison.missing
        return comparison


_SOLVER = []        # one DQ_QuadprogSolver, made on first use and kept


def _command(robot, q, W, w):
    """The command of section 8.1's controller at q under W qdot <= w (the
    QP of section 4), or None when the rows leave no feasible qdot."""
    from dqrobotics.solvers import DQ_QuadprogSolver

    if not _SOLVER:
        _SOLVER.append(DQ_QuadprogSolver())
    x = robot.fkm(q)
    J = DQ_Kinematics.translation_jacobian(robot.pose_jacobian(q), x)
    H = J.T @ J + EXAMPLE_DAMPING * np.eye(len(q))
    f = EXAMPLE_GAIN * J.T @ vec4(translation(x) - EXAMPLE_TARGET)
    try:
        return np.asarray(_SOLVER[0].solve_quadratic_program(H, f, W, w, None, None))
    except Exception:                   # quadprog: "constraints are inconsistent"
        return None


def _changes_command(robot, q, W, w, W_ref, w_ref):
    """Whether the controller's command at q differs under the answer's rows
    and under the walls' rows."""
    u, u_ref = _command(robot, q, W, w), _command(robot, q, W_ref, w_ref)
    if u is None or u_ref is None:
        return (u is None) != (u_ref is None)
    return bool(np.any(np.abs(u - u_ref) > COMMAND_TOLERANCE * (1 + np.abs(u_ref))))


@exercise(LESSON, 9)
def diagnose_third_wall(third_wall, constraint, walls, eta_d, two_wall_run):
    """third_wall: a plane that keeps the robot, base and joint frames, on its
    allowed side at q(0) = two_wall_run[0], and that the two-wall run
    (two_wall_run, its configurations) crosses. constraint(robot, q) -> (W, w):
    at every configuration of that run, the wall constraint of section 8.1
    for `walls` and third_wall with the gain eta_d. It must hold the new
    wall's row (-J_d, eta_d d) for every joint frame, up to the order of the
    rows and a positive factor on each, keep every row of the old walls (or
    rows that imply them), and restrict qdot in no other way, at any
    configuration of the run."""
    answered(third_wall, constraint)
    if not callable(constraint):
        raise BadInput("constraint must be a function constraint(robot, q) returning "
                       f"(W, w); yours is a {type(constraint).__name__}.")
    third_wall = _plane(third_wall, "third_wall")
    try:
        walls = tuple(_plane(wall, f"wall {index} of walls") for index, wall in enumerate(walls))
    except TypeError:
        raise BadInput("walls must be the tuple of section 8.1's walls, "
                       "(pi_top, pi_bottom).") from None
    eta_d = number(eta_d, "eta_d")
    robot = SevenDofPlanarRobotDH.kinematics()
    n = robot.get_dim_configuration_space()
    run = array(two_wall_run, "two_wall_run", max_entries=100_000)     # given data
    if run.ndim != 2 or run.shape[1] != n or len(run) < 2:
        raise BadInput(f"two_wall_run must be the configurations of the two-wall run, one "
                       f"row of n = {n} joint angles per sample (wall_q); yours has shape "
                       f"{run.shape}.")
    q0 = run[0]
    base = translation(robot.get_reference_frame())
    if DQ_Geometry.point_to_plane_distance(base, third_wall) < 0:
        raise BadInput("At q(0), the robot's base is on the wrong side of your wall: "
                       "either the normal points away from the robot or the wall cuts "
                       "the robot off its base. A VFI keeps the robot out only if it "
                       "starts out.")
    start = joint_frame_distances(robot, q0, third_wall)
    if start.min() < 0:
        frame = int(np.argmin(start))
        raise BadInput(f"At q(0), joint frame {frame} is on the wrong side of your wall "
                       f"(distance {start[frame]:+.3f} m): either the normal points away "
                       "from the robot or the wall cuts through the robot's start. A VFI "
                       "keeps the robot out only if it starts out.")

    all_walls = walls + (third_wall,)
    labels = [(frame, wall) for frame in range(n) for wall in range(len(all_walls))]
    for k, q in enumerate(run):
        where = "q(0)" if k == 0 else f"two_wall_run[{k}]"
        W, w = _learners_rows(constraint, q, n, where)
        W_ref, w_ref = wall_rows(robot, q, all_walls, eta_d)
        missing, extra = _quick_match(W, w, W_ref, w_ref)
        if not missing and not extra:
            continue                    # the walls' rows, in some order and scaling
        comparison = _compare(W, w, W_ref, w_ref)
        changes_command = bool(comparison.restricting) and _changes_command(
            robot, q, W, w, W_ref, w_ref)
        problem = _row_problem(comparison, W, w, W_ref, w_ref, labels, len(walls), where,
                               changes_command)
        if problem:
            return False, NOT_YET + " " + problem

    closest_without = min(joint_frame_distances(robot, q, third_wall).min() for q in run)
    if closest_without >= 0:
        return False, (NOT_YET + " Your constraint has the right rows, but your wall does "
                       "not change the motion: in the two-wall run no joint frame crosses "
                       f"it (the closest comes within {closest_without:.3f} m). Move it to "
                       "where the arm goes, so that the constraint has to act.")
    return True, (CORRECT + f" Your wall matters: in the two-wall run a joint frame goes "
                  f"{-closest_without:.3f} m beyond it. Your constraint holds its {n} rows "
                  f"and the walls' {n * len(walls)} at all {len(run)} configurations of that "
                  "run, and restricts nothing else. Run the loop of section 8.1 with it to "
                  "see the arm take another way.")
