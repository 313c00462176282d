"""Taking a submission in (robots.homework.submissions): a zip is checked
whole before anything is extracted, a folder is copied without following
links, bytecode is dropped, and a class's entries get unique report names.
"""
import os
import stat
import zipfile

import pytest

from robots.homework import grade, report as reports, submissions

from submission_kit import ALL, failed, graded, reasons, reference


def zipped(path, entries):
    """A zip of ``entries``: name -> bytes, or a ZipInfo-changing function."""
    secret = []
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in entries.items():
            info = zipfile.ZipInfo(name)
            if data is encrypted:
                secret.append(name)
                data = b"not really encrypted"
            elif callable(data):
                data = data(info)
            archive.writestr(info, data)
    for name in secret:       # zipfile writes no encrypted entries: set the flag
        mark_encrypted(path, name)
    return path


def encrypted(info):
    """An entry marked as encrypted (see zipped)."""


def mark_encrypted(path, name):
    """Set bit 0 (encrypted) of the entry's flags, in both of its headers."""
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as archive:
        local = archive.getinfo(name).header_offset
    data[local + 6] |= 0x1
    central = data.find(b"PK\x01\x02")
    while central != -1:
        length = int.from_bytes(data[central + 28:central + 30], "little")
        if data[central + 46:central + 46 + length] == name.encode():
            data[central + 8] |= 0x1
        central = data.find(b"PK\x01\x02", central + 4)
    path.write_bytes(bytes(data))


def symlink(info):
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    return b"/work/main/notebooks/solutions/vs050_common.py"


MARKER = "sub/vs050_plane_constraints.py"


@pytest.mark.parametrize("entries, message", [
    ({MARKER: b"", "sub/secret.py": encrypted},
     "'sub/secret.py' is encrypted: hand in a zip without a password"),
    ({"sub\\vs050_plane_constraints.py": b""},
     "uses backslashes as folder separators"),
    ({MARKER: b"", "/etc/cron.d/x": b""}, "'/etc/cron.d/x' points outside the zip's folder"),
    ({MARKER: b"", "sub/../../x": b""}, "'sub/../../x' points outside the zip's folder"),
    ({MARKER: b"", **{f"sub/{n}.txt": b"" for n in range(submissions.MAX_ENTRIES)}},
     f"entries, more than {submissions.MAX_ENTRIES}: not a homework submission"),
])
def test_a_zip_is_refused_before_extraction(tmp_path, entries, message):
    archive = zipped(tmp_path / "student.zip", entries)
    with pytest.raises(submissions.Refused, match=message.replace("(", r"\(")
                       .replace(")", r"\)").replace("?", r"\?")):
        submissions.take_in(archive, tmp_path / "scratch")
    assert not (tmp_path / "scratch" / "submission").exists(), "something was extracted"


def test_a_zip_bomb_is_refused_at_once_and_the_grader_stays_up(tmp_path, monkeypatch):
    """0.2 MB that would expand to 200 MiB: refused from its header, before
    a byte is extracted (no entry is opened, nothing runs); the report says
    why, in every criterion."""
    archive = tmp_path / "bomb.zip"
    with zipfile.ZipFile(archive, "w", zipfile.ZIP_DEFLATED) as bundle:
        bundle.writestr(MARKER, b"")
        with bundle.open("sub/zeros.bin", "w", force_zip64=True) as sink:
            for _ in range(200):
                sink.write(bytes(2 ** 20))
    assert archive.stat().st_size < 1e6
    opened, zip_open = [], zipfile.ZipFile.open
    monkeypatch.setattr(zipfile.ZipFile, "open", lambda bundle, name, *rest, **options: (
        opened.append(name), zip_open(bundle, name, *rest, **options))[1])
    report = graded(archive)
    assert opened == [] and report["runs"] == {}
    assert failed(report) == ALL
    assert all("bomb.zip would expand to 200.0 MiB, more than 50.0 MiB: not a homework "
               "submission" in reason for reason in reasons(report).values())


def test_links_and_bytecode_in_a_zip_are_dropped_and_said(tmp_path):
    archive = zipped(tmp_path / "student.zip", {
        MARKER: b"", "sub/vs050_common.py": symlink,
        "sub/__pycache__/vs050_common.cpython-311.pyc": b"\0" * 16,
        "__MACOSX/sub/._vs050_common.py": b"meta"})
    intake = submissions.take_in(archive, tmp_path / "scratch")
    assert sorted(p.name for p in intake.folder.rglob("*")) == ["vs050_plane_constraints.py"]
    assert intake.notes == [
        "skipped the tool folder(s) __MACOSX (1 file(s)): environments, version control "
        "and caches are not graded",
        "dropped 1 compiled file(s) (__pycache__, .pyc): the grader runs the sources only",
        "dropped 1 symbolic link(s): the grader copies files only (hand in the files "
        "themselves)"]


def test_a_folder_of_links_to_the_reference_gets_nothing(tmp_path):
    """Every file a link to the reference on the grading machine: the links
    are not followed, so the files are missing, and the report says so."""
    solution = reference(tmp_path / "solution")
    folder = tmp_path / "links"
    for path in solution.rglob("*.py"):
        link = folder / path.relative_to(solution)
        link.parent.mkdir(parents=True, exist_ok=True)
        link.symlink_to(path)
    (folder / "vs050_plane_constraints.py").unlink()
    (folder / "vs050_plane_constraints.py").write_text("# the one real file\n")
    report = graded(folder)
    assert failed(report) == ALL
    assert "dropped 5 symbolic link(s): the grader copies files only (hand in the files " \
           "themselves)" in report["notes"]
    assert any(note.startswith("missing files: robots/__init__.py, robots/vs050.py")
               for note in report["notes"])


def test_the_copy_is_plain_readable_files(tmp_path):
    """A student's files with restrictive modes are copied readable (0644),
    so that the sandbox's unprivileged user can read them; the original is
    left as it was."""
    folder = reference(tmp_path / "sub")
    for path in folder.rglob("*.py"):
        path.chmod(0o600)
    intake = submissions.take_in(folder, tmp_path / "scratch")
    assert {stat.S_IMODE(p.stat().st_mode) for p in intake.folder.rglob("*.py")} == {0o644}
    assert {stat.S_IMODE(p.stat().st_mode) for p in folder.rglob("*.py")} == {0o600}


def test_several_copies_or_none_are_refused_with_the_reason(tmp_path):
    for name in ("a", "b"):
        (tmp_path / "sub" / name).mkdir(parents=True)
        (tmp_path / "sub" / name / "vs050_plane_constraints.py").write_text("")
    with pytest.raises(submissions.Refused, match=r"several copies of the homework in it \(a, b\)"):
        submissions.take_in(tmp_path / "sub", tmp_path / "scratch")
    with pytest.raises(submissions.Refused, match="is a symbolic link"):
        os.symlink(tmp_path / "sub", tmp_path / "link")
        submissions.take_in(tmp_path / "link", tmp_path / "scratch2")


def test_class_entries_get_unique_names_and_skipped_ones_a_reason(tmp_path):
    for name in ("alice", "ALICE", "summary", "__MACOSX", ".git", "b\x1bob"):
        (tmp_path / name).mkdir()
    for name in ("alice.zip", "carol.tar.gz", "dave.7z", "readme.md"):
        (tmp_path / name).write_bytes(b"")
    (tmp_path / "eve").symlink_to(tmp_path / "alice")
    entries = {entry.path.name: (entry.name, entry.skipped)
               for entry in submissions.class_entries(tmp_path)}
    names = [name for name, _ in entries.values()]
    assert len({name.lower() for name in names}) == len(names), names
    # alice/, ALICE/ (one folder on a case-insensitive disk) and alice.zip
    assert entries["ALICE"][0] == "ALICE-folder" and entries["alice"][0] == "alice-folder-2"
    assert entries["alice.zip"][0] == "alice-zip"
    assert entries["summary"] == ("summary-folder", None)
    assert entries["b\x1bob"] == ("b_ob", None)
    assert "an archive the grader does not open" in entries["carol.tar.gz"][1]
    assert "an archive the grader does not open" in entries["dave.7z"][1]
    assert entries["readme.md"][1] == "not a folder or a .zip file"
    assert entries[".git"][1] == "a hidden entry"
    assert entries["__MACOSX"][1] == "macOS's metadata folder"
    assert entries["eve"][1].startswith("a symbolic link")
    assert "summary" not in {name.lower() for name in names}


def test_report_file_names_are_safe(tmp_path):
    assert submissions.report_name(tmp_path / "alice.ZIP") == "alice"
    assert submissions.report_name(tmp_path / "../x\ny") == "x_y"
    assert reports.printable("ok\rFAIL\x1b[2K\u202e") == "ok\\rFAIL\\u001b[2K\\u202e"


# ------------------------------------------- correct work in every form --

def test_tool_folders_are_skipped_and_said(tmp_path):
    """A .venv (thousands of files: more than a submission may hold), .git,
    venv and .ipynb_checkpoints beside the work: skipped unopened, named."""
    folder = reference(tmp_path / "sub")
    for name, count in ((".venv", 1200), ("venv", 2), (".git", 3), (".ipynb_checkpoints", 1)):
        for n in range(count):
            (folder / name / "lib").mkdir(parents=True, exist_ok=True)
            (folder / name / "lib" / f"f{n}.py").write_text("raise SystemExit(1)\n")
    intake = submissions.take_in(folder, tmp_path / "scratch")
    kept = {p.relative_to(intake.folder).parts[0] for p in intake.folder.rglob("*")}
    assert not kept & set(submissions.TOOL_FOLDERS)
    assert intake.notes == [
        "skipped the tool folder(s) .git (3 file(s)), .ipynb_checkpoints (1 file(s)), "
        ".venv (1200 file(s)), venv (2 file(s)): environments, version control and "
        "caches are not graded"]
    # The same in a zip.
    archive = zipped(tmp_path / "student.zip", {
        MARKER: b"", **{f"sub/.venv/lib/f{n}.py": b"" for n in range(1200)}})
    intake = submissions.take_in(archive, tmp_path / "scratch2")
    assert intake.notes[0].startswith("skipped the tool folder(s) .venv (1200 file(s))")


def test_a_flat_upload_is_placed_where_the_layout_says(tmp_path):
    """Gradescope's drag-and-drop: every file at the top, robots/ lost."""
    folder = reference(tmp_path / "sub")
    (folder / "robots" / "vs050.py").rename(folder / "vs050.py")
    (folder / "robots" / "__init__.py").rename(folder / "__init__.py")
    (folder / "robots").rmdir()
    intake = submissions.take_in(folder, tmp_path / "scratch")
    assert (intake.folder / "robots" / "vs050.py").read_text() == (
        tmp_path / "sub" / "vs050.py").read_text()
    assert (intake.folder / "robots" / "__init__.py").is_file()
    assert not (intake.folder / "vs050.py").exists()
    assert intake.notes == [
        "the files were uploaded flat (without the robots folder): placed them where the "
        "homework's layout puts them (__init__.py -> robots/__init__.py, vs050.py -> "
        "robots/vs050.py)"]
    # Without __init__.py, the starter's is written.
    (folder / "__init__.py").unlink()
    intake = submissions.take_in(folder, tmp_path / "scratch2")
    assert "robots/__init__.py written as the starter's" in intake.notes[0]


def test_files_that_are_not_the_homework_are_refused_with_the_fix(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "my_solution.py").write_text("")
    with pytest.raises(submissions.Refused) as refused:
        submissions.take_in(tmp_path / "sub", tmp_path / "scratch")
    assert str(refused.value) == (
        "no vs050_plane_constraints.py in it: not a homework submission. Hand in the "
        "starter's folder with your work in it (its files: robots/__init__.py, "
        "robots/vs050.py, vs050_common.py, vs050_plane_constraints.py, "
        "vs050_entry_sphere_constraint.py, homework_tolerances.py), as a folder or a "
        "zip, or upload those files themselves")


@pytest.mark.parametrize("entries, message", [
    ({MARKER: b"", "sub/" + "n" * 300 + ".py": b""},
     "has a name longer than 255 bytes, more than a file system takes: rename it and "
     "zip the folder again"),
    ({MARKER: b"", "sub/robots": b"a file", "sub/robots/vs050.py": b""},
     "student.zip: 'sub/robots' is both a file and a folder (a file where a folder "
     "goes): zip the folder again from your files"),
    ({MARKER: b"", "sub/x.py": b"", "sub/x.py ": b""}, None),
])
def test_a_malformed_zip_is_refused_with_a_reason_and_no_internal_path(tmp_path, entries,
                                                                       message):
    archive = zipped(tmp_path / "student.zip", entries)
    if message is None:       # a name with a trailing space is a name: taken in
        assert submissions.take_in(archive, tmp_path / "scratch").folder.is_dir()
        return
    with pytest.raises(submissions.Refused) as refused:
        submissions.take_in(archive, tmp_path / "scratch")
    assert message in str(refused.value)
    assert str(tmp_path) not in str(refused.value)
    # And through the grader: every criterion fails with it, nothing crashes.
    report = grade.grade(archive, sandboxed=False, seed=1)
    assert failed(report) == ALL
    assert all(message in reason for reason in reasons(report).values())
    assert "please report it" not in reports.format_report(report)
