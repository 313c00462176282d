"""What a student hands in, taken in safely: a folder or a zip, copied fresh.

Nothing of a submission is trusted before it is copied: a zip is checked
before anything is extracted (its total size and number of entries, and
entries that are encrypted, absolute, leave the folder, or use backslashes
as separators are refused with the reason), and a folder is copied file by
file without following symbolic links (a link can point at the reference
solution on the grading machine). Compiled bytecode (``__pycache__``,
``.pyc``) and links are dropped, and the report says so: only the sources
run. The copy's files are plain readable files (0644), whatever the
submission's modes were, so the sandbox's unprivileged user can read them.
"""
import os
import re
import shutil
import stat
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

from . import manifest

#: What one submission may hold, before anything is extracted or copied.
MAX_ENTRIES = 1000
MAX_BYTES = 50 << 20


class Refused(Exception):
    """The submission cannot be taken in; the message says why and what to do."""


@dataclass
class Intake:
    """A submission taken in: the homework folder of the fresh copy, and notes."""

    folder: Path
    notes: list = field(default_factory=list)


def _human(size):
    return f"{size / 2 ** 20:.1f} MiB"


#: Folders that tools make (environments, version control, caches): never
#: the student's work, skipped with everything in them, and said so.
TOOL_FOLDERS = (".venv", "venv", ".git", "__pycache__", ".ipynb_checkpoints", "__MACOSX",
                "dq8_check")   # the last: the self-check's judge and data
#: The longest name of a file or folder most file systems take [bytes].
MAX_NAME = 255


def _tool_folder(relative_parts, is_dir):
    """The tool folder an entry is (or is in), or None."""
    folders = relative_parts if is_dir else relative_parts[:-1]
    return next((part for part in folders if part in TOOL_FOLDERS), None)


def _key(tool):
    """How a skipped tool folder is counted: __pycache__ as compiled files,
    the self-check's copy of the grader not at all (the starter has it)."""
    if tool == "dq8_check":
        return "self-check"
    return "bytecode" if tool == "__pycache__" else "tool:" + tool


def _drop(relative_parts, is_dir=False):
    """Why an entry is dropped from the copy (None: it is kept)."""
    tool = _tool_folder(relative_parts, is_dir)
    if tool:
        return _key(tool)
    if relative_parts[-1].endswith((".pyc", ".pyo")):
        return "bytecode"
    return None


def _notes(dropped):
    notes = []
    tools = sorted(key[5:] for key in dropped if key.startswith("tool:"))
    if tools:
        notes.append("skipped the tool folder(s) " + ", ".join(
            f"{name} ({dropped['tool:' + name]} file(s))" for name in tools)
            + ": environments, version control and caches are not graded")
    if dropped.get("bytecode"):
        notes.append(f"dropped {dropped['bytecode']} compiled file(s) (__pycache__, "
                     f".pyc): the grader runs the sources only")
    if dropped.get("link"):
        notes.append(f"dropped {dropped['link']} symbolic link(s): the grader copies "
                     f"files only (hand in the files themselves)")
    return notes


def copy_folder(source, target):
    """Copy the folder ``source`` into ``target``, file by file; returns notes."""
    dropped, entries, total = {}, 0, 0
    target.mkdir(parents=True)
    for top, folders, files in os.walk(source, followlinks=False):
        for name in list(folders):
            if name in TOOL_FOLDERS and not (Path(top) / name).is_symlink():
                folders.remove(name)     # not walked into: a .venv is big
                count = sum(len(found) for _, _, found in
                            os.walk(Path(top) / name, followlinks=False))
                dropped[_key(name)] = dropped.get(_key(name), 0) + count
        folders.sort()
        for name in [*folders, *sorted(files)]:
            path = Path(top) / name
            relative = path.relative_to(source)
            why = _drop(relative.parts, path.is_dir())
            if why:
                dropped[why] = dropped.get(why, 0) + (0 if path.is_dir() else 1)
                continue
            if path.is_symlink():
                dropped["link"] = dropped.get("link", 0) + 1
                continue
            entries += 1
            if entries > MAX_ENTRIES:
                raise Refused(f"more than {MAX_ENTRIES} files and folders: not a "
                              f"homework submission")
            if path.is_dir():
                (target / relative).mkdir()
                (target / relative).chmod(0o755)
            elif path.is_file():
                total += path.stat().st_size
                if total > MAX_BYTES:
                    raise Refused(f"more than {_human(MAX_BYTES)} of files: not a "
                                  f"homework submission")
                shutil.copyfile(path, target / relative, follow_symlinks=False)
                (target / relative).chmod(0o644)
    return _notes(dropped)


def _zip_entry_problem(info):
    name = info.filename
    if any(len(part.encode()) > MAX_NAME for part in name.split("/")):
        return (f"{name[:60]!r}... has a name longer than {MAX_NAME} bytes, more than "
                f"a file system takes: rename it and zip the folder again")
    if info.flag_bits & 0x1:
        return (f"{name!r} is encrypted: hand in a zip without a password")
    if "\\" in name:
        return (f"{name!r} uses backslashes as folder separators (a zip made by an "
                f"old Windows tool): zip the folder again, for example with "
                f"Explorer's 'Compress to ZIP file' or `zip -r`")
    path = PurePosixPath(name)
    if path.is_absolute() or re.match(r"^[A-Za-z]:", name) or ".." in path.parts:
        return f"{name!r} points outside the zip's folder"
    return None


def _layout_problem(entries):
    """Why the zip's entries cannot all be extracted as one tree (a file
    where a folder goes, a name given twice), or None."""
    files, folders = set(), set()
    for info in entries:
        path = PurePosixPath(info.filename)
        folders.update(str(parent) for parent in path.parents if str(parent) != ".")
        if info.is_dir():
            folders.add(str(path))
        elif str(path) in files:
            return f"{info.filename!r} is in it twice: zip the folder again"
        else:
            files.add(str(path))
    clash = sorted(files & folders)
    if clash:
        return (f"{clash[0]!r} is both a file and a folder (a file where a folder "
                f"goes): zip the folder again from your files")
    return None


def extract_zip(archive, target):
    """Check the zip ``archive`` whole, then extract it into ``target``; returns notes."""
    try:
        bundle = zipfile.ZipFile(archive)
    except (zipfile.BadZipFile, OSError) as error:
        raise Refused(f"cannot read {archive.name} as a zip ({error})") from None
    with bundle:
        # Tool folders are never extracted, so they count for nothing.
        entries = [info for info in bundle.infolist()
                   if not _tool_folder(PurePosixPath(info.filename).parts, info.is_dir())]
        if len(entries) > MAX_ENTRIES:
            raise Refused(f"{archive.name} has {len(entries)} entries, more than "
                          f"{MAX_ENTRIES}: not a homework submission")
        total = sum(info.file_size for info in entries)
        if total > MAX_BYTES:
            raise Refused(f"{archive.name} would expand to {_human(total)}, more than "
                          f"{_human(MAX_BYTES)}: not a homework submission")
        for info in entries:
            problem = _zip_entry_problem(info)
            if problem:
                raise Refused(f"{archive.name}: {problem}")
        problem = _layout_problem(entries)
        if problem:
            raise Refused(f"{archive.name}: {problem}")
        dropped = {}
        for info in bundle.infolist():
            tool = _tool_folder(PurePosixPath(info.filename).parts, info.is_dir())
            if tool and not info.is_dir():
                dropped[_key(tool)] = dropped.get(_key(tool), 0) + 1
        target.mkdir(parents=True)
        for info in entries:
            parts = PurePosixPath(info.filename).parts
            why = _drop(parts, info.is_dir())
            if why:
                dropped[why] = dropped.get(why, 0) + (0 if info.is_dir() else 1)
                continue
            if stat.S_ISLNK(info.external_attr >> 16):
                dropped["link"] = dropped.get("link", 0) + 1
                continue
            destination = target.joinpath(*parts)
            try:
                if info.is_dir():
                    destination.mkdir(mode=0o755, parents=True, exist_ok=True)
                    continue
                destination.parent.mkdir(mode=0o755, parents=True, exist_ok=True)
            except OSError as error:
                raise Refused(f"cannot extract {info.filename!r} from {archive.name} "
                              f"({error.strerror}): zip the folder again") from None
            try:
                # zipfile stops at the declared size: no more than `total` is written.
                with bundle.open(info) as source, open(destination, "wb") as sink:
                    shutil.copyfileobj(source, sink)
            except OSError as error:
                raise Refused(f"cannot extract {info.filename!r} from {archive.name} "
                              f"({error.strerror}): zip the folder again") from None
            except (zipfile.BadZipFile, ValueError, RuntimeError,
                    NotImplementedError) as error:
                raise Refused(f"cannot extract {info.filename!r} from {archive.name} "
                              f"({error})") from None
            destination.chmod(0o644)
    return _notes(dropped)


def take_in(path, scratch):
    """A fresh copy of the submission ``path`` (folder or zip) under ``scratch``.

    :returns: an :class:`Intake`, the folder that holds the homework's files.
    :raises Refused: with the reason.
    """
    path = Path(path)
    copy = scratch / "submission"
    if path.is_symlink():
        raise Refused(f"{path.name} is a symbolic link: hand in the folder or zip itself")
    if path.is_file() and zipfile.is_zipfile(path):
        notes = extract_zip(path, copy)
    elif path.is_dir():
        notes = copy_folder(path, copy)
    else:
        raise Refused(f"{path.name} is neither a folder nor a zip file")
    candidates = sorted(p.parent for p in copy.rglob(manifest.MARKER))
    if not candidates:
        raise Refused(f"no {manifest.MARKER} in it: not a homework submission. Hand in "
                      f"the starter's folder with your work in it (its files: "
                      f"{', '.join(file.path for file in manifest.FILES)}), as a "
                      f"folder or a zip, or upload those files themselves")
    if len(candidates) > 1:
        where = ", ".join(str(c.relative_to(copy)) or "." for c in candidates)
        raise Refused(f"several copies of the homework in it ({where}): hand in one")
    notes += place_flat_files(candidates[0])
    return Intake(candidates[0], notes)


def place_flat_files(folder):
    """A flat upload (every file at the top, as Gradescope's drag-and-drop
    gives): the files the manifest puts in a folder are moved there. Notes."""
    moved = []
    for file in manifest.FILES:
        where = folder / file.path
        flat = folder / PurePosixPath(file.path).name
        if where.exists() or where.parent == folder or not flat.is_file():
            continue
        if file.path == "robots/__init__.py" and not (folder / "robots" / "vs050.py").exists() \
                and not (folder / "vs050.py").is_file():
            continue     # an __init__.py of something else
        where.parent.mkdir(mode=0o755, exist_ok=True)
        flat.rename(where)
        moved.append(f"{flat.name} -> {file.path}")
    if moved and not (folder / "robots" / "__init__.py").exists():
        (folder / "robots" / "__init__.py").write_text(FLAT_INIT)
        (folder / "robots" / "__init__.py").chmod(0o644)
        moved.append("robots/__init__.py written as the starter's")
    if not moved:
        return []
    return ["the files were uploaded flat (without the robots folder): placed them "
            "where the homework's layout puts them (" + ", ".join(moved) + ")"]


#: robots/__init__.py when a flat upload left it out (the starter's hands it
#: out unchanged: it only makes ``from robots import VS050RobotDH`` work).
FLAT_INIT = "from robots.vs050 import VS050RobotDH\n\n__all__ = [\"VS050RobotDH\"]\n"


# ------------------------------------------------------------- a class --

@dataclass
class Entry:
    """One entry of a class folder: graded, or skipped with the reason."""

    path: Path
    name: str            #: the report's name, unique in the class
    skipped: str = None  #: why it is not graded


def _safe(text):
    """A file name made of letters, digits, '.', '-' and '_' only."""
    return re.sub(r"[^A-Za-z0-9._-]", "_", text).strip(".") or "_"


def report_name(path):
    """The report's file name for one submission: its name, less ``.zip``."""
    name = Path(path).name
    return _safe(name[:-4] if name.lower().endswith(".zip") else name)


#: Names the class's own files take in the output folder.
RESERVED = {"summary"}


def class_entries(folder):
    """Every entry of a class folder, in order: each student's folder or zip
    with a unique report name, and every other entry with why it is skipped."""
    entries = []
    for path in sorted(Path(folder).iterdir(), key=lambda p: p.name):
        name = path.name
        if path.is_symlink():
            skipped = "a symbolic link: hand in the folder or zip itself"
        elif name.startswith("."):
            skipped = "a hidden entry"
        elif name == "__MACOSX":
            skipped = "macOS's metadata folder"
        elif path.is_dir():
            skipped = None
        elif path.is_file() and name.lower().endswith(".zip"):
            skipped = None
            name = name[:-4]
        elif path.is_file() and re.search(r"\.(tar(\.\w+)?|tgz|7z|rar|gz)$", name.lower()):
            skipped = ("an archive the grader does not open (it opens folders and "
                       ".zip files): unpack it into a folder, or ask for a zip")
        else:
            skipped = "not a folder or a .zip file"
        entries.append(Entry(path, _safe(name), skipped))
    # Unique names: a clash (alice/ and alice.zip, or a student named like a
    # file of the class) keeps the entry's kind in the name.
    taken = {}
    for entry in entries:
        taken.setdefault(entry.name.lower(), []).append(entry)
    for name, group in taken.items():
        if len(group) > 1 or name in RESERVED:
            for entry in group:
                entry.name += "-zip" if entry.path.is_file() else "-folder"
    seen = set()
    for entry in entries:
        base, number = entry.name, 2
        while entry.name.lower() in seen or entry.name.lower() in RESERVED:
            entry.name, number = f"{base}-{number}", number + 1
        seen.add(entry.name.lower())
    return entries
