"""Every number the homework is graded with.

The grader (``python -m robots.homework.grade``) judges with these numbers
and no others; the homework's statement (the lesson's section 9, the
starter's README) quotes them, and ``tests/homework`` asserts with them.
Nothing else defines one. The starter carries this file: read it, do not
edit it. How a motion is measured (the smoothness measure among others) is
in ``robots/homework/rubric.py``; why each number is what it is, with the
runs that show it, is on the course's instructors' page.
"""

#: The homework's sampling time tau [s]: the numbers below depend on it,
#: and the solution scripts take it from here (vs050_common.TAU).
TAU = 0.01

# BEGIN REFERENCE ONLY: not in the starter (the choice is the student's)
# ----------------------------------------------------- the parameter ranges --
# Parameters with which the reference passes every criterion with a margin:
# tests/homework grades it at the corners of these ranges, on the homework's
# targets and on the grader's. They are no part of the statement: the grader
# judges the motion, not the gains, and students choose their own. Why they
# end where they do, with the runs that show it: the instructors' page.

#: Range of the gain eta [1/s] the reference is tested over.
GAIN_RANGE = (3.0, 4.0)
#: Range of the damping lambda^2, the value given to set_damping.
DAMPING_RANGE = (0.005, 0.01)
#: Range of the VFI gain eta_d [1/s].
VFI_GAIN_RANGE = (2.0, 10.0)
# END REFERENCE ONLY

# -------------------------------------------------- the grader's own targets --
# The grader also runs each part's motion, in its own control loop with the
# submission's model, parameters and constraint, towards four targets it
# draws itself, uniformly from these boxes, fresh at every grading.

#: Part 1: each of the four targets within this distance of the cube's
#: centre p1 = 0.45 i + 0.08 k in each coordinate [m], inside the cube or not.
PLANE_TARGET_HALF_SIDE = 0.15
#: Part 2: the first target is the homework's first, 0.45 i + 0.03 k,
#: straight below p2, which brings the shaft into the sphere; the other three
#: are drawn from this box below the incision, in the plane y = 0 of the
#: homework's own targets [m]: (x min, x max), (z min, z max). They lie at
#: most 0.194 m from p2, so the 0.2 m shaft can reach them through it. Why
#: y = 0: there the shaft pivots about the incision. A target off that
#: plane moves the line round p2 along the border, where a first-order VFI
#: may cross it by more than CONSTRAINT_TOLERANCE.
SPHERE_TARGET_X = (0.41, 0.49)
SPHERE_TARGET_Z = (0.01, 0.05)

# -------------------------------------------------------------- tolerances --

#: How far two closed-form computations of the same quantity may differ: the
#: VS050's pose from your model against the grader's own DH product [m, and
#: rotation-matrix entries], a plane's normal and offset against the cube's
#: face [m]. Both sides are a few dozen floating-point operations, equal to
#: about 1e-15; 1e-6 m (a micrometre) is still ten thousand times finer
#: than the smallest length of the homework (a = 0.01 m), so any modelling
#: mistake shows. Write pi as numpy's pi: 3.1416 is 7e-6 rad off, which moves
#: the tip by a few micrometres.
GEOMETRY_TOLERANCE = 1e-6

#: How far a constraint row of yours may differ from the grader's, row by
#: row: each row (W_i, w_i) is scaled to unit length, and a row of yours must
#: match one of the grader's, and each of the grader's one of yours, to this
#: much in every entry. Rows that differ only in order or by a positive
#: factor describe the same feasible set and match; a flipped sign, the
#: distance where its square is meant, or a missing or extra row does not.
#: Both sides come from the same closed-form Jacobians (about 1e-15 apart).
ROW_TOLERANCE = 1e-6

#: Joint speed these tasks are expected to stay near [rad/s], and the
#: largest distance from the axis of a moving joint (2, 3, 5) to the tip
#: [m] (0.27 to 0.57 m on these paths): the scale of STEP_REMAINDER.
JOINT_SPEED = 1.0
LEVER = 0.6

#: One step's second-order remainder [m], at that scale. A VFI row bounds
#: the *predicted* change of a distance, tau J_d u, but the robot then moves
#: a finite step, q + tau u, along which the forward kinematics is curved.
#: The distance actually reached differs from the prediction by about
#: 1/2 tau^2 |u|^2 L: a point at lever L from a joint turning at |u| has a
#: centripetal acceleration |u|^2 L. With |u| = JOINT_SPEED and L = LEVER
#: that is 30 micrometres.
STEP_REMAINDER = 0.5 * TAU ** 2 * JOINT_SPEED ** 2 * LEVER

#: How far a constraint may be crossed [m]: below zero for the tip's signed
#: distance to a face of the cube, above the 5 mm radius for the shaft's line
#: (once it is inside). Not zero, because a VFI holds only in continuous
#: time: sampled every tau, each step may end up to about one
#: STEP_REMAINDER beyond what its row allowed, and while the tip slides
#: along a border for many steps the remainders can pile up (the VFI takes
#: back only tau eta_d of a crossing per step). 0.3 mm is ten such
#: remainders, and far below a real violation: without the VFI the tip
#: leaves the cube by 125 mm.
CONSTRAINT_TOLERANCE = 3e-4

#: How far from its expected end point the tip may be when a segment ends [m]
#: (what "reached" means): the target itself, or the cube's point nearest to
#: it when it lies outside. Not zero, because the task error and the
#: approach to a face both decay exponentially and never reach zero in
#: finite time. Half a millimetre: a tenth of the entry sphere's radius.
END_POINT_TOLERANCE = 5e-4

#: Smoothness, both parts [rad/s]: no joint velocity may change by more
#: than this within any SMOOTHNESS_WINDOW consecutive steps, the changes of
#: each step summed (robots/homework/rubric.py, velocity_changes), the steps
#: where a new target takes over left out. Judged on the homework's
#: targets. A smooth motion changes u little in any short while; a joint
#: slammed against a constraint, or chattering along a border, changes it
#: by about a radian per second within a few steps. Why a window and not
#: one step: in the entry sphere the shaft's row starts to bind while the
#: tip still moves (the QP's active set switches), which puts one corner in
#: u whatever the parameters; a single step cannot tell that corner from a
#: slam, the steps around it can. The instructors' page gives the runs that
#: set it.
MAX_VELOCITY_CHANGE = 1.2
#: The window of that measure: 5 steps of tau, 0.05 s.
SMOOTHNESS_WINDOW = 5

#: Each curve a figure must show has at least this many points: one per
#: sample of the four 4 s segments (1601 samples; a curve of u has 1600).
FIGURE_POINTS = 1600

#: A figure's curve shows one of the grader's signals (the task error, a
#: face's distance, the shaft's distance, from the grader's own run) when it
#: is within this fraction of the signal's largest magnitude at every sample,
#: in metres or millimetres: your script's own run may differ that much
#: (pi/3 typed as 1.047 for q(0) moves it far less).
FIGURE_TOLERANCE = 0.05

#: A run approaches its targets when each segment ends within the end-point
#: tolerance of where it should, or at most this fraction as far from it as
#: it started; a run that does not earns no criterion about its motion.
APPROACH_FRACTION = 0.5
