"""matplotlib's font list, built once and handed to every run.

Each run imports matplotlib, which scans the machine's fonts on its first
import in a fresh MPLCONFIGDIR: 4.5 s of a run's time limit here
(Gradescope's half a CPU: twice that). The grader builds the list once per
isolation mode, in a run of its own (so that it sees the fonts as the runs
do), and gives it to every run (``runner.seed_font_list``); the Gradescope
image builds it once at setup (``save_font_list``, ``load_font_list``).
"""
import json
import tempfile
import threading
from pathlib import Path

from .runner import FONT_LIST as FONT_LIST_NAME

#: isolation mode -> the font list as a run of that mode sees the fonts.
_font_lists, _font_lock = {}, threading.Lock()


def font_list(box, time_limit):
    """The font list for the runs of ``box``, or None (each run builds its own)."""
    from .runs import run_with_conversation

    with _font_lock:
        if box.mode not in _font_lists:
            with tempfile.TemporaryDirectory(prefix="dq8-grade-fonts-") as folder:
                folder = Path(folder)
                (folder / "submission").mkdir()
                _, conversation = run_with_conversation(
                    box, "fonts", folder / "submission", folder / "run", time_limit,
                    lambda conversation: conversation.open())
                found = (conversation.first or {}).get("values")
                _font_lists[box.mode] = found if is_font_list(found) else None
        return _font_lists[box.mode]


def is_font_list(found):
    """A font list as runner.built_font_list gives it: matplotlib's file name
    for it (nothing else: the runner writes it under that name) and its text."""
    return isinstance(found, dict) and isinstance(found.get("name"), str) \
        and FONT_LIST_NAME.fullmatch(found["name"]) is not None \
        and isinstance(found.get("text"), str)


def save_font_list(path, box, time_limit):
    """Build the font list as the runs of ``box`` see the fonts and write it
    to ``path`` under its isolation mode (the Gradescope image does this
    once, at setup: autograder.py). Returns the mode, or None if no list
    could be built."""
    found = font_list(box, time_limit)
    if found is None:
        return None
    Path(path).write_text(json.dumps({box.mode: found}))
    return box.mode


def load_font_list(path, mode):
    """The font list saved at ``path`` for the isolation ``mode``, made the
    one the runs of that mode are given (no run of this process builds it
    again); False if there is none for that mode (no file, or a machine that
    isolated otherwise at setup)."""
    try:
        found = json.loads(Path(path).read_text()).get(mode)
    except (OSError, ValueError, AttributeError):
        return False
    if not is_font_list(found):
        return False
    with _font_lock:
        _font_lists[mode] = found
    return True
