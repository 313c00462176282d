"""The grader's side of its conversation with one run: calls out, answers
in, one JSON line each way, over two pipes (the runner's side is
``runner.py``).

Everything read from a run is parsed defensively: a line is at most
MAX_ANSWER bytes, anything that fails to parse (not JSON, not UTF-8, nested
too deep for the parser, anything at all) is a stray line, counted and never
used, and an answer is used only once :func:`numbers` or the caller has
checked its shape and that it is finite. What goes wrong voids that run
only.
"""
import json
import os

import numpy as np

#: The longest answer the grader reads [bytes] (the figures' curves are the
#: largest, about 1 MB); a longer line is not an answer.
MAX_ANSWER = 16 << 20
#: The most constraint rows an answer may hold (the homework needs 6 or 1).
MAX_ROWS = 64

TAMPERED = ("its answers were written to by something other than the grader's "
            "runner (lines that answer no call): this run is not graded")


class Invalid(ValueError):
    """An answer of the submission that the grader cannot use: why."""


def failure_record(text):
    return {"ok": False, "values": None, "error": {"error": text, "where": None,
                                                   "limit": None}}


def parse(line):
    """The JSON value of ``line`` (bytes), or None for anything that is not
    one: a hostile line must not raise here (100,000 ``[`` raise
    RecursionError in the parser, bytes that are not UTF-8 a
    UnicodeDecodeError)."""
    try:
        return json.loads(line)
    except Exception:  # noqa: BLE001 - whatever the line is, it is no answer
        return None


class Conversation:
    """The grader's ends of the two pipes to one run's runner. An answer is
    the line that carries the call's number; any other line (written by the
    submission to the pipe behind the runner's back) is counted as a stray
    and never used."""

    def __init__(self):
        self.calls_read, self.calls_write = os.pipe()
        self.answers_read, self.answers_write = os.pipe()
        self.number, self.strays, self.runner_error = 0, 0, None
        #: the call whose answer is awaited ("start": the runner's first
        #: line), None when none is: what a time limit interrupted
        self.awaited = "start"
        self.first = None       #: the runner's first line ("ready")
        self.ended = False      #: the answers' pipe has closed: the run is over
        self.calls = self.answers = None
        self.closed = False

    def runner_fds(self):
        return {"calls_fd": self.calls_read, "answers_fd": self.answers_write}

    def open(self):
        """Once the runner has started: close its ends here (so that its end
        is seen as EOF), and wait for its first line."""
        self._close_runner_ends()
        self.calls = os.fdopen(self.calls_write, "wb", buffering=0)
        self.answers = os.fdopen(self.answers_read, "rb")
        self.first = self.receive(0)
        started = self.first is not None
        self.awaited = None if started else "start"
        return started

    def _close_runner_ends(self):
        for fd in (self.calls_read, self.answers_write):
            try:
                os.close(fd)
            except OSError:
                pass        # closed already
        self.calls_read = self.answers_write = -1

    def close(self):
        if self.closed:
            return
        self.closed = True
        self._close_runner_ends()
        if self.calls is None:       # never opened: the run did not start
            for fd in (self.calls_write, self.answers_read):
                os.close(fd)
        for handle in (self.calls, self.answers):
            if handle is not None:
                try:
                    handle.close()
                except OSError:
                    pass

    def receive(self, number):
        """The answer numbered ``number``, or None when the run has ended."""
        record = self._receive(number)
        if record is None:
            self.ended = True
        return record

    def _receive(self, number):
        while True:
            try:
                line = self.answers.readline(MAX_ANSWER + 1)
            except OSError:
                return None
            if not line:
                return None
            if len(line) > MAX_ANSWER:
                while line and not line.endswith(b"\n"):      # the rest of it
                    try:
                        line = self.answers.readline(MAX_ANSWER)
                    except OSError:
                        return None
                return failure_record(f"its answer was longer than "
                                      f"{MAX_ANSWER >> 20} MiB (the grader reads no more)")
            record = parse(line)
            if (isinstance(record, dict) and record.get("id") == -1
                    and isinstance(record.get("error"), dict)):
                self.runner_error = str(record["error"].get("error"))
                return None
            if (not isinstance(record, dict) or record.get("id") != number
                    or not isinstance(record.get("ok"), bool)
                    or not (record["ok"] or isinstance(record.get("error"), dict))):
                self.strays += 1
                continue
            return record

    def call(self, name, **args):
        """The runner's answer to ``name(**args)``, or None if the run ended."""
        if self.ended:          # the run is over: nothing answers, nothing to ask
            return None
        self.number += 1
        self.awaited = name
        line = json.dumps({"id": self.number, "call": name, "args": args}) + "\n"
        try:
            self.calls.write(line.encode())
        except OSError:         # BrokenPipeError: the run has ended
            self.ended = True
            return None
        record = self.receive(self.number)
        if record is not None:
            self.awaited = None
        return record


def numbers(values, shape, what):
    """``values`` as a finite float array of ``shape`` (None: any length
    there), or Invalid saying what is wrong."""
    try:
        found = np.asarray(values, dtype=float)
    except Exception:  # noqa: BLE001 - ragged, nested too deep, not numbers
        raise Invalid(f"{what} is not an array of numbers") from None
    if found.ndim != len(shape) or any(want is not None and got != want
                                       for got, want in zip(found.shape, shape)):
        expected = "(" + ", ".join("n" if want is None else str(want) for want in shape) + ")"
        raise Invalid(f"{what} has shape {found.shape}, expected {expected}")
    bad = ~np.isfinite(found)
    if bad.any():
        raise Invalid(f"{what} holds NaN or infinite values ({int(bad.sum())} of {bad.size})")
    return found


def rows_answer(values, what="the constraint"):
    """(W, w) of an answer's rows, validated, or Invalid."""
    W = values.get("W") if isinstance(values, dict) else None
    w = values.get("w") if isinstance(values, dict) else None
    try:
        W = np.asarray(W if W is not None else [], dtype=float)
        w = np.asarray(w if w is not None else [], dtype=float).ravel()
    except Exception:  # noqa: BLE001 - ragged, nested too deep, not numbers
        raise Invalid(f"{what}'s W or w is not an array of numbers") from None
    if W.size == 0:
        W = np.zeros((0, 6))
    elif W.ndim == 1:
        W = W[None, :]
    W = numbers(W, (None, 6), f"{what}'s W")
    if len(W) > MAX_ROWS:
        raise Invalid(f"{what}'s W has {len(W)} rows (at most {MAX_ROWS})")
    w = numbers(w, (len(W),), f"{what}'s w (one entry per row of W)")
    return W, w


def step_answer(values):
    """(x, J, W, w) of a step's answer, validated, or Invalid."""
    if not isinstance(values, dict):
        raise Invalid("the answer is not the runner's (x, J, W, w)")
    x = numbers(values.get("x"), (8,), "fkm(q)")
    J = numbers(values.get("J"), (8, 6), "pose_jacobian(q)")
    W, w = rows_answer(values)
    return x, J, W, w
