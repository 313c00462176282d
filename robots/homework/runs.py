"""The runs of one grading: what the grader asks each run, and what it
kept of it.

Five runs of ``runner.py``, each in its own sandbox (``sandbox.py``) with a
time limit, and each asked only what its criteria need:

- ``model``: the model's pose and pose Jacobian at the grader's
  configurations (and the joint frames, to say which DH row is off);
- ``plane``, ``sphere``: the part's DEFAULTS, its constraint rows at the
  grader's configurations (and part 1's planes), then every step of the
  grader's own control loop (``loop.integrate``) on the homework's targets
  and on the grader's;
- ``plane_figures``, ``sphere_figures``: the part's script with
  ``--figures DIR`` and parameters drawn by the grader, in a process of its
  own, so that nothing the part's run saw of the grader's loop can be
  drawn as a figure.
"""
import signal
import traceback

from . import geometry as hw
from . import loop, sandbox
from .conversation import TAMPERED, Conversation, Invalid, failure_record, numbers
from .fonts import font_list
from .inputs import row_shapes

#: The runs of a grading, in the order they are started: a part's run (whose
#: steps the grader's process checks) beside a figure run (which works in its
#: own process), so that two at a time keep both cores busy.
KINDS = ("model", "plane", "plane_figures", "sphere", "sphere_figures")
#: The part a run belongs to.
PART_OF_RUN = {"model": None, "plane": "plane", "sphere": "sphere",
               "plane_figures": "plane", "sphere_figures": "sphere"}
SIGNALS = {signal.SIGXCPU: "cpu", signal.SIGXFSZ: "file_size"}


def run_with_conversation(box, kind, submission, folder, time_limit, talk, **request):
    """``box.run`` of a run of ``kind`` with a :class:`Conversation`: the
    grader's side, ``talk(conversation)``, makes its calls while the run goes
    on, and the run sees EOF once it returns. Returns (outcome, conversation)."""
    conversation = Conversation()

    def converse():
        try:
            talk(conversation)
        finally:
            conversation.close()

    fds = conversation.runner_fds()
    try:
        outcome = box.run(dict(kind=kind, **request, **fds), submission, folder, time_limit,
                          pass_fds=tuple(fds.values()), talk=converse)
    finally:
        conversation.close()
    return outcome, conversation


def sandboxed_run(box, kind, submission, folder, time_limit, inputs, errors=None,
                  submission_path=None):
    """One run of ``kind`` (see KINDS) on ``submission`` in ``box`` (a
    ``sandbox.Sandbox``), the grader's calls made while it runs; returns the
    :class:`Run`. ``errors`` receives the grader's own tracebacks."""
    results = {}
    errors = [] if errors is None else errors
    talks = {"model": talk_model, "plane": talk_part, "sphere": talk_part,
             "plane_figures": talk_figures, "sphere_figures": talk_figures}

    def talk(conversation):
        try:
            talks[kind](kind, conversation, results, inputs)
        except Exception as error:  # noqa: BLE001 - the grader's own bug
            errors.append(traceback.format_exc())
            conversation.runner_error = (f"the grader's side failed: "
                                         f"{type(error).__name__}: {error}")

    fonts = font_list(box, time_limit)
    part = PART_OF_RUN[kind]
    outcome, conversation = run_with_conversation(
        box, "model" if part is None else "figures" if kind.endswith("figures") else part,
        submission, folder, time_limit, talk, font_list=fonts, part=part)
    return Run(kind, outcome, box.limits, time_limit, results, conversation, submission_path)


def asker(conversation, results):
    """``ask(name, **args)``: a call whose answer is kept in ``results``
    (``TAMPERED`` if stray lines came with it)."""
    def ask(name, **args):
        before = conversation.strays
        record = conversation.call(name, **args)
        if record is not None and conversation.strays > before:
            record = failure_record(TAMPERED)
        if record is not None:
            results[name] = record
        return record
    return ask


def talk_model(kind, conversation, results, inputs):
    """The calls of the model's run: its kinematics at the grader's configurations."""
    if not conversation.open():
        return
    ask = asker(conversation, results)
    configurations = inputs.model_configurations.tolist()
    for name, args in (("import", {}), ("kinematics", {}),
                       ("fkm", {"configurations": configurations}),
                       ("jacobians", {"configurations": configurations}),
                       ("frames", {"configurations": configurations})):
        record = ask(name, **args)
        if record is None:
            return
        if not record["ok"] and name in ("import", "kinematics"):
            break
    conversation.call("end")


def parameters_of(record):
    """The student's (gain, damping, VFI gain), validated, or Invalid."""
    gain, damping, vfi_gain = numbers(record["values"], (3,), "DEFAULTS")
    if not (gain > 0 and damping > 0 and vfi_gain > 0):
        raise Invalid(f"DEFAULTS must hold three numbers > 0 (gain {gain:g}, damping "
                      f"{damping:g}, VFI gain {vfi_gain:g}): the QP needs them")
    return float(gain), float(damping), float(vfi_gain)


def talk_part(kind, conversation, results, inputs):
    """The calls of a part's run: its parameters, its rows at the grader's
    configurations, then the grader's own two runs of the task (on the
    homework's targets and on the grader's), each step checked."""
    if not conversation.open():
        return
    ask = asker(conversation, results)
    record = ask("import")
    if record is None or not record["ok"]:
        return conversation.call("end")
    record = ask("parameters")
    parameters = None
    if record is not None and record["ok"]:
        try:
            parameters = parameters_of(record)
            results["parameters"] = {"ok": True, "values": list(parameters), "error": None}
        except Invalid as why:
            results["parameters"] = failure_record(str(why))
    if kind == "plane":
        ask("planes")
    ask("rows", robot={"dh": [list(row) for row in hw.DH_TABLE], "shaft": hw.SHAFT_LENGTH},
        configurations=inputs.row_configurations.tolist(), **row_shapes(inputs)[kind])
    if parameters is None:
        why = results.get("parameters", failure_record("no DEFAULTS"))["error"]["error"]
        for name in ("simulate", "hidden"):
            results[name] = failure_record(f"not run: {why}")
    elif ask("loop", **loop.homework_shape(kind, parameters[2])) is not None:
        if not results["loop"]["ok"]:
            for name in ("simulate", "hidden"):
                results[name] = results["loop"]
        else:
            homework = hw.PLANE_TARGETS if kind == "plane" else hw.SPHERE_TARGETS
            hidden = inputs.plane_targets if kind == "plane" else inputs.sphere_targets
            found = loop.integrate(conversation, kind, [homework, hidden], parameters)
            for name, record in zip(("simulate", "hidden"), found):
                if record is not None:
                    results[name] = record
            if None in found:
                return
    conversation.call("end")


def talk_figures(kind, conversation, results, inputs):
    """The one call of a figure run: the part's script with ``--figures DIR``
    and the grader's figure parameters."""
    if not conversation.open():
        return
    gain, damping, vfi_gain = inputs.figure_parameters
    asker(conversation, results)("figures", gain=gain, damping=damping, vfi_gain=vfi_gain)
    conversation.call("end")


#: Where a run was when its time was up: the call whose answer the grader awaited.
AWAITED = {"start": "before its runner started",
           "import": "while its files were imported",
           "parameters": "while DEFAULTS was read",
           "planes": "in cube_planes()",
           "rows": "while its rows were computed at the grader's configurations",
           "loop": "while its control loop was set up",
           "kinematics": "in VS050RobotDH.kinematics()",
           "fkm": "in fkm at the grader's configurations",
           "jacobians": "in pose_jacobian at the grader's configurations",
           "frames": "in the frames at the grader's configurations",
           "steps": "in a step of the control loop",
           "figures": "while its script drew the figures",
           "end": "after it was asked to end (something of it went on)"}

LABELS = {"model": "the model", "plane": "part 1", "sphere": "part 2",
          "plane_figures": "part 1's figure run", "sphere_figures": "part 2's figure run"}


class Run:
    """One sandboxed run, read: the answers the grader used and its own
    runs of the task, and why the run stopped if it did."""

    #: Set on a part's run when the model failed: the error text of kinematics().
    model_failure = None

    def __init__(self, kind, outcome, limits, time_limit, results, conversation,
                 submission_path=None):
        self.kind, self.outcome, self.limits = kind, outcome, limits
        self.part = PART_OF_RUN[kind]
        self.time_limit = time_limit
        self.steps, self.problem = results, None
        self.strays = conversation.strays
        self.awaited = conversation.awaited
        self._replace = submission_path
        if outcome.start_error:
            self.problem = outcome.start_error
        elif conversation.runner_error:
            self.problem = (f"the grader's runner failed "
                            f"({last_line(conversation.runner_error)}); "
                            f"please report it with the submission")

    @property
    def label(self):
        return LABELS[self.kind]

    def text(self, text):
        """Text from the run, without the no-sandbox scratch path of the copy."""
        if self._replace:
            text = text.replace(self._replace, sandbox.SUBMISSION)
        return text

    def stopped(self):
        """Why the run ended before a step it did not record."""
        outcome = self.outcome
        if outcome.stopped_at:       # a budget of the sandbox's (sandbox.Budget)
            return f"the run was stopped at {self.limits.words(outcome.stopped_at)}"
        if outcome.timed_out:
            where = f" {AWAITED.get(self.awaited, self.awaited)}" if self.awaited else ""
            why = (f"the run was stopped at the time limit of {self.time_limit:g} s{where} "
                   f"(an endless loop, or a run far slower than the task needs)")
            if outcome.processes_at_end >= self.limits.processes - 1:
                why += (f"; {outcome.processes_at_end} processes were running, at "
                        f"{self.limits.words('processes')}")
            return why
        code = outcome.exit_code
        if code is not None and code > 128:
            number = code - 128
            try:
                name = signal.Signals(number).name
            except ValueError:
                name = f"signal {number}"
            limit = SIGNALS.get(number)
            if limit:
                return (f"the run was killed ({name}): it reached "
                        f"{self.limits.words(limit, cpu=int(self.time_limit) + 1)}")
            if number == signal.SIGKILL:
                return (f"the run was killed ({name}): at the hard stop of "
                        f"{self.limits.words('cpu', cpu=int(self.time_limit) + 1)}, or out of memory")
            return (f"the run crashed ({name})" + (", possibly at " + self.limits.words(
                "memory") if number in (signal.SIGSEGV, signal.SIGABRT, signal.SIGBUS)
                else ""))
        if outcome.output_cut:
            return f"the run ended after its output reached {self.limits.words('file_size')}"
        return f"the run ended (exit status {code}) before it got there"

    def import_failure(self):
        """Why importing this run's files failed (said once, in a note), or None."""
        imported = self.steps.get("import")
        if self.problem or imported is None or imported.get("ok"):
            return None
        return self.failure(imported)

    def value(self, step):
        """(values, None) if ``step`` worked, else (None, why)."""
        if self.problem:
            return None, self.problem
        if self.import_failure() and step != "import":
            return None, f"not run: importing {self.label}'s files failed (see the note above)"
        record = self.steps.get(step)
        if record is None:
            return None, self.stopped()
        if not record.get("ok"):
            text = str((record.get("error") or {}).get("error", ""))
            if self.model_failure and self.model_failure in text:
                return None, "not run: VS050RobotDH.kinematics() failed (see criterion 1)"
            return None, self.failure(record)
        return record.get("values"), None

    def failure(self, record):
        error = record.get("error") or {}
        text = self.text(str(error.get("error", "it failed")))
        if error.get("where"):
            text += f" (at {self.text(str(error['where']))})"
        limit = error.get("limit")
        if limit in ("memory", "file_size", "processes", "disk"):
            text += f": it reached {self.limits.words(limit)}"
        return text

    def summary(self):
        outcome = self.outcome
        return {"kind": self.kind, "started": outcome.started,
                "seconds": round(outcome.seconds, 2),
                "problem": self.problem, "timed_out": outcome.timed_out,
                "exit_code": outcome.exit_code, "output_cut": outcome.output_cut,
                "uid": outcome.uid, "pid_namespace": outcome.namespace,
                "left_running": outcome.leftover,
                "steps": {name: ("ok" if record.get("ok") else self.failure(record))
                          for name, record in self.steps.items()},
                "stdout_tail": self.text(outcome.stdout[-2000:]),
                "stderr_tail": self.text(outcome.stderr[-2000:])}


def last_line(text):
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1].strip() if lines else ""
