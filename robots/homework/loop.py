"""The grader's own control loop, and the check of every answer it asks for.

:func:`integrate` runs the homework's task in the grader's process: q(0)
the homework's, then q_{k+1} = q_k + tau u_k. At every step it asks the
submission's run for what the homework names, at q_k: the model's pose and
Jacobian and the constraint's rows. Each answer is checked against the
grader's own computation at that q before anything is done with it: the
pose and its Jacobian against the grader's DH kinematics
(``geometry.py``), the rows against the VFI's rows up to what the homework
accepts (order, a positive factor per row: ``rows.py``). A mismatch voids
that run and says at which step and in which call. What then moves the
robot is the grader's own arithmetic (its kinematics, the VFI's rows, its
QP), with the one thing that is truly the student's: the gains of DEFAULTS.

The configurations a run is asked about do tell it where the grader's
targets are (the robot moves towards them); what makes that harmless is
the check of every answer: nothing a run says can move the robot but
through the gains.
"""
import numpy as np

from . import geometry as hw
from . import dualquat, manifest, rows
from .conversation import TAMPERED, Invalid, failure_record, step_answer

tolerances = manifest.load_tolerances()

#: What the loop's calls are, for its messages.
MODEL_CALLS = "VS050RobotDH.kinematics()'s fkm(q) and pose_jacobian(q)"
ROW_CALLS = {"plane": "plane_constraint(robot, planes, vfi_gain)(q)",
             "sphere": "sphere_constraint(robot, vfi_gain, centre, radius)(q)"}
#: How the rows of a submission that uses its own VFI gain are named (its
#: DEFAULTS' ``own``, where the call gave ``given``); the self-check's data
#: carries these words.
OWN_GAIN_WORDS = ("its VFI gain is {own:g} (your DEFAULTS), not the vfi_gain {given:g} it "
                  "was given: use the argument")


def homework_shape(kind, vfi_gain):
    """The homework's own cube or sphere (the statement's), with the
    student's VFI gain: what the loop is constrained by, as call arguments."""
    if kind == "plane":
        return {"planes": [(name, n.tolist(), offset) for name, n, offset in
                           hw.cube_faces(hw.CUBE_CENTRE, hw.CUBE_HALF_SIDE)],
                "vfi_gain": vfi_gain}
    return {"centre": hw.SPHERE_CENTRE.tolist(), "radius": hw.SPHERE_RADIUS,
            "vfi_gain": vfi_gain}


def own_rows(kind, q, shape, state=None, **mistake):
    """The VFI's rows at ``q`` for ``shape`` (call arguments), as
    :class:`rows.Rows`, with their labels; ``state``: geometry.tip_state at
    q, if known; ``mistake``: see geometry."""
    if kind == "plane":
        planes = [(n, offset) for _, n, offset in shape["planes"]]
        W, w = hw.plane_rows(q, planes, shape["vfi_gain"], state=state, **mistake)
        return rows.Rows(W, w), [f"face {name}" for name, _, _ in shape["planes"]]
    W, w = hw.sphere_row(q, shape["centre"], shape["radius"], shape["vfi_gain"],
                         state=state, **mistake)
    return rows.Rows(W, w), ["the entry sphere"]


def mistaken_rows(kind, q, shape, homework=None, own_gain=None):
    """Per row of :func:`own_rows`, the rows of the mistakes that need the
    grader's kinematics to be named: (words, W, w).

    :param homework: the homework's own shape, if the call's differs (a
        submission that ignores its arguments gives the homework's rows).
    :param own_gain: the submission's own VFI gain, if the call's differs.
    """
    if kind == "plane":
        wrong = [("it is for the flange (the last joint's frame), not the tool tip 20 cm "
                  "further: use robot.fkm(q) and robot.pose_jacobian(q), which include the "
                  "shaft", own_rows(kind, q, shape, at_flange=True)[0])]
        ignored = "it is for the homework's own cube, not the planes it was given"
    else:
        wrong = [("its line runs along the tip frame's x axis (the lesson's planar shaft), "
                  "not its z axis, the VS050's shaft", own_rows(kind, q, shape, axis=0)[0])]
        ignored = ("it is for the homework's own sphere (p2, 5 mm), not the centre and "
                   "radius it was given")
    if homework is not None and kind == "plane":
        wrong.append((ignored + ": build the rows from the planes argument",
                      own_rows(kind, q, dict(homework, vfi_gain=shape["vfi_gain"]))[0]))
    elif homework is not None:
        for words, replaced in (
                (ignored, {"centre": homework["centre"], "radius": homework["radius"]}),
                ("it is for the homework's own p2, not the centre it was given",
                 {"centre": homework["centre"]}),
                ("it is for the homework's 5 mm, not the radius it was given",
                 {"radius": homework["radius"]})):
            wrong.append((words + ": build the row from the arguments",
                          own_rows(kind, q, dict(shape, **replaced))[0]))
    if own_gain is not None and own_gain != shape["vfi_gain"]:
        wrong.append((OWN_GAIN_WORDS.format(own=own_gain, given=shape["vfi_gain"]),
                      own_rows(kind, q, dict(shape, vfi_gain=own_gain))[0]))
    count = 6 if kind == "plane" else 1
    return [[(words, found.W[i], found.w[i]) for words, found in wrong] for i in range(count)]


def compare_rows(kind, found, q, shape, state=None, **hypotheses):
    """Why the submission's rows ``found`` at ``q`` are not the VFI's for
    ``shape``, or None."""
    own, labels = own_rows(kind, q, shape, state)
    return rows.compare(found, own, labels, kind=kind, eta=shape["vfi_gain"],
                        radius=shape.get("radius"), tolerance=tolerances.ROW_TOLERANCE,
                        hypotheses=lambda: mistaken_rows(kind, q, shape, **hypotheses))


def kinematics_problem(x, J, q, state=None):
    """Why the pose ``x`` and Jacobian ``J`` of the submission's model at ``q``
    are not the VS050's with its shaft, or None."""
    state = state or hw.tip_state(q)
    return dualquat.kinematics_problem(x, J, state.pose, state.jacobian, state.axes,
                                       tolerances.GEOMETRY_TOLERANCE)


def control_signal(tip, Jt, W, w, target, parameters):
    """The grader's step of the homework's controller: the translation QP
    min |J_t u + eta (t - t_d)|^2 + lambda^2 |u|^2 subject to W u <= w, as
    DQ_ClassicQPController poses it, solved with quadprog."""
    import quadprog

    gain, damping, _ = parameters
    H = Jt.T @ Jt + damping * np.eye(Jt.shape[1])
    f = gain * Jt.T @ (tip - target)
    try:
        if not len(W):          # no rows: quadprog takes no empty constraint
            u = quadprog.solve_qp(H, -f)[0]
        else:
            u = quadprog.solve_qp(H, -f, -W.T, -w)[0]
    except ValueError as error:
        raise Invalid(f"the QP has no solution here (quadprog: {error})") from None
    if not np.isfinite(u).all():
        raise Invalid("the QP's solution is not finite")
    return u


def own_step(kind, q, target, parameters, shape, state=None):
    """u at ``q`` from the grader's own kinematics and rows alone."""
    state = state or hw.tip_state(q)
    found, _ = own_rows(kind, q, shape, state)
    return control_signal(state.tip, state.jacobian, found.W, found.w, target, parameters)


def own_run(kind, targets, parameters, shape=None):
    """The grader's run of the task on ``targets`` with ``parameters`` (gain,
    damping, VFI gain), the homework's cube or sphere (or ``shape``, call
    arguments as :func:`homework_shape` gives them), without any submission:
    what a correct submission's own loop gives, (N + 1, 6)."""
    shape = shape or homework_shape(kind, parameters[2])
    q = [hw.INITIAL_Q.copy()]
    for k in range(len(hw.SEGMENT_ENDS) * hw.STEPS_PER_TARGET):
        target = targets[k // hw.STEPS_PER_TARGET]
        q.append(q[-1] + hw.TAU * own_step(kind, q[-1], target, parameters, shape))
    return np.array(q)


def checked_step(kind, answer, q, target, parameters, shape):
    """u at ``q`` once the submission's answer there (pose, Jacobian, rows)
    is checked against the grader's own; Invalid saying what differs."""
    x, J, W, w = step_answer(answer)
    state = hw.tip_state(q)      # the grader's kinematics, once for the step
    why = kinematics_problem(x, J, q, state)
    if why:
        raise Invalid(f"in {MODEL_CALLS}: {why}")
    why = compare_rows(kind, rows.Rows(W, w), q, shape, state)
    if why:
        raise Invalid(f"in {ROW_CALLS[kind]}: {why}")
    return own_step(kind, q, target, parameters, shape, state)


def integrate(conversation, kind, runs, parameters):
    """The grader's runs of the task, side by side, one per list of targets
    in ``runs``, each step checked (:func:`checked_step`; one call a step for
    all the runs still going). A record {ok, values: q, error} per run;
    None if the run ended on the way (the Run says why); every record
    ``TAMPERED`` if its answers were tampered with."""
    shape = homework_shape(kind, parameters[2])
    samples = [[hw.INITIAL_Q.copy()] for _ in runs]
    records = [None] * len(runs)
    for k in range(len(hw.SEGMENT_ENDS) * hw.STEPS_PER_TARGET):
        going = [n for n, record in enumerate(records) if record is None]
        if not going:
            break
        before = conversation.strays
        answer = conversation.call("steps", configurations=[samples[n][-1].tolist()
                                                            for n in going])
        if answer is None:
            return list(records)
        if conversation.strays > before:
            return [record or failure_record(TAMPERED) for record in records]
        when = f"at t = {hw.TAU * k:.2f} s (step {k + 1})"
        values = answer.get("values") if answer["ok"] else None
        if not isinstance(values, list) or len(values) != len(going):
            error = answer.get("error") or {"error": "the answer is not the runner's"}
            for n in going:
                records[n] = {"ok": False, "values": None, "error": error}
            break
        for n, one in zip(going, values):
            target = runs[n][k // hw.STEPS_PER_TARGET]
            if isinstance(one, dict) and isinstance(one.get("error"), dict):
                error = dict(one["error"], error=f"{when}: {one['error'].get('error')}")
                records[n] = {"ok": False, "values": None, "error": error}
                continue
            try:
                u = checked_step(kind, one.get("values") if isinstance(one, dict) else None,
                                 samples[n][-1], target, parameters, shape)
            except Invalid as why:
                records[n] = failure_record(f"{when}: {why}")
                continue
            samples[n].append(samples[n][-1] + hw.TAU * u)
    return [record or {"ok": True, "values": np.array(q), "error": None}
            for record, q in zip(records, samples)]
