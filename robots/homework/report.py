"""A grading's report: the dict every grading returns, its text (one PASS or
FAIL line per criterion), its files, and a class's summary.

Text from a submission reaches the report only through :func:`printable`,
so that nothing it says can rewrite a line of the report on a terminal.
The students' self-check carries this module as it is.
"""
import csv
import json
import textwrap
import traceback
import unicodedata

from .manifest import CRITERIA

#: The width of the printed report [columns].
REPORT_WIDTH = 100


def printable(text):
    """``text`` with every control or format character escaped (``\\r``,
    ``\\x1b``, a right-to-left override...), so that what a submission says
    cannot rewrite a line of the report on a terminal."""
    out = []
    for char in str(text):
        if unicodedata.category(char) in ("Cc", "Cf", "Zl", "Zp"):
            out.append(repr(char)[1:-1] if char in "\r\n\t" else f"\\u{ord(char):04x}")
        else:
            out.append(char)
    return "".join(out)


def metres(point):
    return "(" + ", ".join(f"{value:.3f}" for value in point) + ") m"


def all_failed(reason):
    return [{"number": number, "key": key, "criterion": description, "passed": False,
             "reason": printable(reason)} for number, key, description in CRITERIA]


def finish(report):
    report["passed"] = sum(c["passed"] for c in report["criteria"])
    report["total"] = len(report["criteria"])
    return report


def grader_failure(path, error):
    """The report of a submission the grader itself failed on."""
    report = {"submission": printable(path), "warnings": [], "notes": [],
              "criteria": all_failed(f"the grader failed on this submission "
                                     f"({type(error).__name__}: {error}); please report "
                                     f"it with the submission"),
              "grader_errors": [traceback.format_exc()]}
    return finish(report)


def wrapped(head, text):
    """``head`` then ``text``, wrapped to REPORT_WIDTH, later lines indented
    under the text."""
    return textwrap.fill(printable(text), REPORT_WIDTH, initial_indent=head,
                         subsequent_indent=" " * len(head), break_on_hyphens=False)


def format_report(report):
    lines = [f"DQ8 homework: {report['submission']}"]
    lines += [wrapped("", text) for text in report.get("warnings", [])]
    lines += [wrapped("note: ", text) for text in report.get("notes", [])]
    for c in report["criteria"]:
        lines.append(wrapped(f"{'PASS' if c['passed'] else 'FAIL'}  {c['number']:>2} "
                             f"{c['key']:<15}", c["reason"]))
    if report.get("isolation"):
        lines.append(wrapped("isolation: ", report["isolation"]["description"]))
    lines.append(f"{report['passed']}/{report['total']} criteria passed")
    if "inputs" in report:
        lines.append(f"(the grader's own inputs were drawn with --seed {report['inputs']['seed']})")
    return "\n".join(lines)


def write_report(report, out, name):
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps(report, indent=2))
    (out / f"{name}.txt").write_text(format_report(report) + "\n")


def write_summary(rows, out):
    """``rows``: (entry, report or None) in the class's order."""
    keys = [key for _, key, _ in CRITERIA]
    with open(out / "summary.csv", "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["submission", "entry", "passed", "total"] + keys + ["skipped"])
        for entry, report in rows:
            if report is None:
                writer.writerow([entry.name, entry.path.name, "", ""] + [""] * len(keys)
                                + [entry.skipped])
            else:
                writer.writerow([entry.name, entry.path.name, report["passed"],
                                 report["total"]]
                                + ["PASS" if c["passed"] else "FAIL"
                                   for c in report["criteria"]] + [""])
    summary = {}
    for entry, report in rows:
        summary[entry.name] = ({"entry": entry.path.name, "skipped": entry.skipped}
                               if report is None else
                               {"entry": entry.path.name, "passed": report["passed"],
                                "total": report["total"],
                                "criteria": {c["key"]: c["passed"] for c in report["criteria"]}})
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
