"""Every tolerance the homework's checks use, each with its reason.

The solutions page prints its checks against these numbers and
``tests/test_homework.py`` asserts with them; nothing else defines one.
"""

#: How far a constraint may be violated [m]: below zero for the tip's signed
#: distance to a face of the cube, above the 5 mm radius for the shaft's line.
#: Why not zero: a VFI bounds the *predicted* rate of change, J_d qdot, but
#: the robot then moves a finite step, q + tau u, and the forward kinematics
#: is curved, so the distance actually reached differs from the prediction by
#: a term of order tau^2 |u|^2; quadprog itself meets its constraints to
#: about 1e-12. With tau = 0.01 s and joint speeds below 1 rad/s that term is
#: far below a micrometre (the runs measure a few nanometres at worst), so
#: 1 micrometre flags any real violation and no rounding.
CONSTRAINT_TOLERANCE = 1e-6

#: How far from its expected end point the tip may be when a segment ends [m]:
#: the target itself, or the cube's point nearest to it when it lies outside.
#: Why not zero: the task error and the approach to a face both decay
#: exponentially, never reaching zero in finite time, and the damping slows
#: the slowest direction further. 0.1 mm is far tighter than the "few mm"
#: the homework allows and still a safe margin above what 4 s leave with the
#: chosen gains (well under 0.1 mm).
END_POINT_TOLERANCE = 1e-4
