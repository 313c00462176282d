"""The data of the lesson's exercises (those of its answer cells), the
reference answers computed here independently of robots/exercises/, and the
helpers with which the example-based and the property-based tests judge a
check's verdict."""
from functools import lru_cache

import numpy as np
from dqrobotics import E_, i_, j_, translation, vec4
from dqrobotics.robot_control import ControlObjective, DQ_ClassicQPController
from dqrobotics.robot_modeling import DQ_Kinematics
from dqrobotics.solvers import DQ_QuadprogSolver
from dqrobotics.utils import DQ_Geometry

from robots import SevenDofPlanarRobotDH
from robots import exercises as ex

ROBOT = SevenDofPlanarRobotDH.kinematics()
N = 7


# --- Exercise 1 ----------------------------------------------------------------

Q_CHECK = np.array([0.3, -0.2, 0.5, 0.1, -0.4, 0.6, 0.2])
X = ROBOT.fkm(Q_CHECK)
J = DQ_Kinematics.translation_jacobian(ROBOT.pose_jacobian(Q_CHECK), X)
X_TILDE = vec4(translation(X) - 7 * j_)
ETA, LAM = 4.0, 0.5
H_REF = J.T @ J + LAM**2 * np.eye(N)
F_REF = ETA * J.T @ X_TILDE


def qp(H, f):
    return ex.diagnose_qp_objective(H, f, J, X_TILDE, ETA, LAM)


# --- Exercise 2 ----------------------------------------------------------------

JL = dict(q=np.array([0.2, -0.4, 0.6, 0.0, -0.1, 0.3, 0.5]),
          q_minus=np.array([-1.0, -0.5, -0.8, -1.2, -0.3, -0.6, -0.9]),
          q_plus=np.array([1.2, 0.4, 0.9, 1.0, 0.3, 0.8, 1.1]),
          eta_jl=2.0,
          qdot_max=np.array([1.0, 1.0, 1.5, 1.5, 2.0, 2.0, 2.5]),
          margin=0.05)
I7 = np.eye(N)
W_JL = np.vstack([-I7, I7, -I7, I7])
LOWER = -JL["eta_jl"] * (JL["q_minus"] + JL["margin"] - JL["q"])     # the limits, a margin in
UPPER = JL["eta_jl"] * (JL["q_plus"] - JL["margin"] - JL["q"])
W_JL_REF = np.concatenate([LOWER, UPPER, JL["qdot_max"], JL["qdot_max"]])
W_JL_MIN = np.vstack([-I7, I7])
W_JL_MIN_REF = np.concatenate([np.minimum(LOWER, JL["qdot_max"]), np.minimum(UPPER, JL["qdot_max"])])


def jl(W, w):
    return ex.diagnose_joint_limits(W, w, **JL)


# --- Exercise 3 ----------------------------------------------------------------

TAU, ETA_JL, GAP = 0.004, 400.0, 0.05
ETA_MAX_REF, GAP_REF = 1 / TAU, (1 - TAU * ETA_JL) * GAP


def gain(eta_max, next_gap):
    return ex.diagnose_discrete_gain(eta_max, next_gap, TAU, ETA_JL, GAP)


# --- Exercise 4 ----------------------------------------------------------------

VFI = dict(D_obstacle=2.56, J_obstacle=np.array([[-3.1, -2.4, -1.2, 0.3, 0.9, 0.8, 0.4]]),
           d_obstacle=0.6,
           D_anchor=3.61, J_anchor=np.array([[1.7, 2.2, 2.0, 1.5, 0.9, 0.4, 0.1]]),
           d_anchor=2.5, eta_d=1.5)
J_O, J_A = VFI["J_obstacle"][0], VFI["J_anchor"][0]
W_VFI = np.vstack([-J_O, J_A])
W_VFI_REF = np.array([1.5 * (2.56 - 0.36), 1.5 * (6.25 - 3.61)])


def vfi(W, w):
    return ex.diagnose_vfi_rows(W, w, **VFI)


# --- Exercise 5 ----------------------------------------------------------------

Q_SECTION_7 = np.array([0.3856, 0.3856, 0.3856, 0.3856, 0.3856, 0.1557, -0.0044])
ZERO, EQUAL = {"A", "F"}, [{"B", "C", "D", "E"}]


def predictions(zero, equal):
    return ex.diagnose_jacobian_predictions(zero, equal, Q_SECTION_7)


# --- Exercise 6 ----------------------------------------------------------------

WALL_A = -i_ - 8 * E_
NORMAL_B = -(i_ + j_) * (1 / np.sqrt(2))
WALL_B = NORMAL_B - 2 * np.sqrt(2) * E_


# --- Exercise 7 ----------------------------------------------------------------

WALL_Q0 = 0.01 * np.ones(N)
PI_TOP = -j_ - 2 * E_
PI_BOTTOM = j_ - 2 * E_
FRAME, ETA_7, D_SAFE_7 = 2, 2.0, 0.3


def frame_row(frame, pad_front=False, q=WALL_Q0, wall=PI_BOTTOM, eta_d=ETA_7, d_safe=0.0):
    """The wall row of joint frame `frame`, built here (not by the package)."""
    x_i = ROBOT.fkm(q, frame)
    J_i = np.zeros((8, N))
    columns = slice(N - frame - 1, N) if pad_front else slice(0, frame + 1)
    J_i[:, columns] = ROBOT.pose_jacobian(q, frame)
    t_i = translation(x_i)
    Jt_i = DQ_Kinematics.translation_jacobian(J_i, x_i)
    J_d = DQ_Kinematics.point_to_plane_distance_jacobian(Jt_i, t_i, wall)
    return -J_d, eta_d * (DQ_Geometry.point_to_plane_distance(t_i, wall) - d_safe)


ROW_REF, BOUND_REF = frame_row(FRAME, d_safe=D_SAFE_7)


def padded(W_row, w_entry):
    return ex.diagnose_padded_row(W_row, w_entry, ROBOT, WALL_Q0, FRAME, PI_BOTTOM, ETA_7,
                                  D_SAFE_7)


# --- Exercise 8 ----------------------------------------------------------------

T_APPROACH, LEFT = 1.5, 0.05
ETA_8 = np.log(1 / LEFT) / T_APPROACH
ETA_8_DISCRETE = (1 - LEFT ** (0.01 / T_APPROACH)) / 0.01


def approach(eta_d):
    return ex.diagnose_approach_gain(eta_d, T_APPROACH, LEFT, 0.01)


# --- Exercise 9 ----------------------------------------------------------------

WALLS = (PI_TOP, PI_BOTTOM)
LEFT_WALL = i_ - 0.5 * E_          # x = -0.5, the robot on the side x > -0.5
ETA_D = 1.0


def wall_rows(q, walls, eta_d=ETA_D):
    """Every joint frame's row for every wall, frame by frame (as the
    lesson's wall_constraint stacks them), built here."""
    rows = [frame_row(frame, q=q, wall=wall, eta_d=eta_d) for frame in range(N) for wall in walls]
    return np.vstack([row for row, _ in rows]), np.array([bound for _, bound in rows])


def three_walls(robot, q):
    return wall_rows(q, WALLS + (LEFT_WALL,))


@lru_cache(maxsize=None)
def two_wall_run():
    """The lesson's two-wall run (section 8.1): its 401 configurations."""
    solver = DQ_QuadprogSolver()
    controller = DQ_ClassicQPController(ROBOT, solver)
    controller.set_control_objective(ControlObjective.Translation)
    controller.set_gain(10.0)
    controller.set_damping(1.0)
    q, run = WALL_Q0.copy(), [WALL_Q0.copy()]
    for _ in range(400):
        controller.set_inequality_constraint(*wall_rows(q, WALLS))
        q = q + 0.01 * controller.compute_setpoint_control_signal(q, vec4(7 * j_))
        run.append(q)
    run = np.array(run)
    run.setflags(write=False)
    return run


def third_wall(wall, constraint):
    return ex.diagnose_third_wall(wall, constraint, WALLS, ETA_D, two_wall_run())


def frame_distances(q, wall):
    return np.array([DQ_Geometry.point_to_plane_distance(translation(ROBOT.fkm(q, i)), wall)
                     for i in range(N)])


# --- Exercise 10 ---------------------------------------------------------------

SHAFT_ROBOT = SevenDofPlanarRobotDH.kinematics()
SHAFT_ROBOT.set_effector(1 + 0.5 * E_ * (2 * i_))
SPHERE_Q0 = (np.pi / 8) * np.ones(N)
NERVE, NERVE_SAFE, ETA_10 = 5.5 * j_, 0.3, 1.0


def shaft_line_row(robot=SHAFT_ROBOT, direction=i_, q=SPHERE_Q0):
    """The keep-out row of the shaft's line and the nerve, built here, and D."""
    from dqrobotics import Ad, cross, rotation
    x = robot.fkm(q)
    l = Ad(rotation(x), direction)
    line = l + E_ * cross(translation(x), l)
    Jl = DQ_Kinematics.line_jacobian(robot.pose_jacobian(q), x, direction)
    D = DQ_Geometry.point_to_line_squared_distance(NERVE, line)
    J_D = DQ_Kinematics.line_to_point_distance_jacobian(Jl, line, NERVE).reshape(-1)
    return -J_D, ETA_10 * (D - NERVE_SAFE**2), D


SHAFT_ROW_REF, SHAFT_BOUND_REF, SHAFT_D = shaft_line_row()


def keep_out(W_row, w_entry):
    return ex.diagnose_shaft_keep_out(W_row, w_entry, SHAFT_ROBOT, SPHERE_Q0, NERVE,
                                      NERVE_SAFE, ETA_10)


# --- A learner's precision -----------------------------------------------------
# Right answers as a learner's numerics give them: each entry typed to 7
# significant digits, computed in float32, or a Jacobian row by central
# differences (h = 1e-4). The checks must take them as right (issue 36).

def seven_digits(value):
    """Every entry as if typed with 7 significant digits."""
    array = np.asarray(value, dtype=float)
    return np.vectorize(lambda x: float(f"{x:.7g}"))(array) if array.ndim else float(f"{value:.7g}")


def in_float32(value):
    """The value computed in single precision, back as a float64 array."""
    return np.asarray(value, dtype=np.float32).astype(float)


def central_differences(function, q, h=1e-4):
    """The row of d function / dq at q, by central differences."""
    return np.array([(function(q + h * e) - function(q - h * e)) / (2 * h) for e in np.eye(len(q))])


def frame_distance(q, frame=FRAME, wall=PI_BOTTOM):
    """A joint frame's signed distance to a wall at q."""
    return DQ_Geometry.point_to_plane_distance(translation(ROBOT.fkm(q, frame)), wall)


def wall_rows_by_differences(q, walls, eta_d=ETA_D):
    """The rows of wall_rows, each W row by central differences of the
    frame's distance (a learner's numerical Jacobian), the bounds exact."""
    rows = [(-central_differences(lambda x: frame_distance(x, frame, wall), q),
             eta_d * frame_distance(q, frame, wall)) for frame in range(N) for wall in walls]
    return np.vstack([row for row, _ in rows]), np.array([bound for _, bound in rows])


def shaft_squared_distance(q):
    """The squared distance from the nerve to the shaft's line at q (exercise 10)."""
    return shaft_line_row(q=q)[2]
