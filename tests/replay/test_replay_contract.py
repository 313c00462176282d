"""The replay's data contract, written in one place (the tables of
robots/replay.py's docstring), against what the helper writes and what the
player reads; and the three.js entry against what the player uses.

- Every field of a built replay is in the table and every field of the table
  is in a built replay (a sweep with a plot; a single run, whose parameter
  and plot are null).
- The scene kinds: the second table, the Python scene types and the player's
  builders name the same kinds, with the same fields.
- The player reads only fields of the table.
- three-entry.js exports exactly the three.js names the player uses, and the
  bundle was rebuilt from it (`make viewer`).
"""
import re

import numpy as np
import pytest
from dqrobotics import E_, i_, j_, k_

import robots.replay as replay_module
from robots import SevenDofPlanarRobotDH
from robots.replay import (LIBRARY_FILES, SCENE_TYPES, VIEWER, Box, Plane, Plot, Segment, Sphere, Target,
                           replay_robot, replay_sweep)

# The player, all its parts (robots/viewer/replay*.js).
PLAYER = "\n".join((VIEWER / name).read_text() for name in LIBRARY_FILES[1:])
ENTRY = (VIEWER / "three-entry.js").read_text()
BUNDLE = (VIEWER / "three-bundle.min.js").read_text()


def table(title_row):
    """The rows of the docstring's table whose header starts with title_row."""
    text = replay_module.__doc__
    start = text.index(f"| {title_row}")
    rows = []
    for line in text[start:].splitlines()[2:]:
        line = line.strip()
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


DATA_FIELDS = {row[0] for row in table("field")}
SCENE_FIELDS = {row[0]: {f.strip() for f in row[1].split(",")} for row in table("kind")}
COMMON_ITEM_FIELDS = {"kind", "label", "label_at", "color"}


def fields(value, prefix=""):
    """Dotted paths of every field of a JSON value; lists of objects as name[].x."""
    found = set()
    if isinstance(value, dict):
        for key, item in value.items():
            path = f"{prefix}.{key}" if prefix else key
            found.add(path)
            found |= fields(item, path)
    elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        for item in value:
            found |= fields(item, prefix + "[]")
    return found


def parents(paths):
    """Table rows name leaves; an object's own name counts once its fields do."""
    return paths | {p.rsplit(".", 1)[0].removesuffix("[]") for p in paths if "." in p}


def robot_and_times():
    robot = SevenDofPlanarRobotDH.kinematics()
    times = 0.01 * np.arange(101)
    return robot, times, np.outer(times, np.linspace(0.1, 0.4, 7))


def test_the_table_lists_every_field_of_a_sweep_with_a_plot():
    robot, times, q = robot_and_times()
    runs = {gain: replay_robot(robot, times, gain * q, scene=[Target(7 * j_)],
                               plot=Plot("d [m]", {"a": times}, marks={"limit": 1.0}))
            for gain in (1.0, 2.0)}
    data = replay_sweep("g", runs).data
    # Scene items are the second table's; everything else is the first's.
    written = {f for f in fields(data) if not f.startswith("scene[]")}
    assert written == parents(DATA_FIELDS), (
        f"fields written but not in the table: {sorted(written - parents(DATA_FIELDS))}; "
        f"in the table but not written: {sorted(parents(DATA_FIELDS) - written)}")


def test_a_single_run_has_the_same_fields_with_no_parameter_and_no_plot():
    robot, times, q = robot_and_times()
    data = replay_robot(robot, times, q).data
    top = {row.split(".")[0].removesuffix("[]") for row in DATA_FIELDS}
    assert set(data) == top
    assert data["parameter"] is None and data["plot"] is None and len(data["runs"]) == 1
    assert data["version"] == replay_module.DATA_VERSION == 2


def test_scene_kinds_match_the_table_the_types_and_the_players_builders():
    kinds = {scene_type.kind for scene_type in SCENE_TYPES}
    assert kinds == set(SCENE_FIELDS)
    builders = re.search(r"const BUILDERS = \{(.*?)\n\};", PLAYER, re.S)[1]
    assert set(re.findall(r"^  (\w+)\(scene, item\) \{", builders, re.M)) == kinds
    examples = [Target(7 * j_), Plane(-j_ - 2 * E_, normal_length=0.5), Box(i_, 0.5),
                Sphere(k_, 0.25), Segment((0, 0, 0), (1, 0, 0))]
    assert {type(item) for item in examples} == set(SCENE_TYPES)
    for item in examples:
        data, _ = item.to_data()
        assert set(data) == SCENE_FIELDS[item.kind] | COMMON_ITEM_FIELDS, item.kind


# How the player names the data: data.x (and data.x.y), and the parts it
# keeps in variables of the table's names (plot as spec, a run as run, a
# mark as mark).
_READS = {"data": "", "encoding": "encoding.", "view": "view.", "grid": "grid.",
          "sizes": "sizes.", "parameter": "parameter.", "spec": "plot.", "run": "runs[].",
          "mark": "plot.marks[]."}
_JS_MEMBERS = {"map", "length", "forEach"}


def player_reads():
    read = set()
    for variable, prefix in _READS.items():
        # this.data is the data; this.view and this.plot are the page's parts
        guard = r"(?<![\w$])" if variable == "data" else r"(?<![\w$])(?<!this\.)(?<!player\.)"
        for chain in re.findall(rf"{guard}{variable}\.([a-z_0-9]+(?:\.[A-Za-z_0-9]+)?)", PLAYER):
            parts = [part for part in chain.split(".") if part not in _JS_MEMBERS]
            read.add(prefix + ".".join(parts))
    return read


def test_the_player_reads_only_fields_of_the_table():
    read = player_reads()
    assert len(read) > 40, f"the player's reads were not found: {sorted(read)}"
    known = parents(DATA_FIELDS)
    assert read <= known, f"the player reads fields the table does not list: {sorted(read - known)}"
    # And it reads every field of the table but the four that describe the
    # replay for its readers and tests (its version, the camera's name, the
    # box the view was fitted to, the precision).
    unread = known - read - {"version", "camera", "bounds", "encoding.max_error_m"}
    assert not unread, f"fields of the table the player never reads: {sorted(unread)}"


def _names(text):
    return set(re.findall(r"\b([A-Z][A-Za-z0-9]+)\b", text))


def test_the_three_entry_exports_exactly_what_the_player_uses():
    used = set(re.findall(r"\bT\.([A-Z][A-Za-z0-9]*)", PLAYER))
    exported = _names(re.sub(r"//.*", "", ENTRY).split("export", 1)[1])
    assert used == exported, (f"used but not exported: {sorted(used - exported)}; "
                              f"exported but unused: {sorted(exported - used)}")


def test_the_bundle_was_rebuilt_from_the_entry():
    # esbuild's IIFE starts with the export table: {Name:()=>x, ...}.
    table_text = re.search(r"\{((?:[A-Z][A-Za-z0-9]*:\(\)=>[\w$]+,?)+)\}", BUNDLE)
    assert table_text, "no export table in three-bundle.min.js: rebuild it with `make viewer`"
    bundled = set(re.findall(r"([A-Z][A-Za-z0-9]*):\(\)=>", table_text[1]))
    exported = _names(re.sub(r"//.*", "", ENTRY).split("export", 1)[1])
    assert bundled == exported, ("three-bundle.min.js does not match three-entry.js: "
                                 "run `make viewer`")


@pytest.mark.parametrize("name", ["AmbientLight", "GridHelper", "Box3", "Spherical",
                                  "ConeGeometry", "MathUtils"])
def test_names_the_player_no_longer_uses_are_not_bundled(name):
    assert f"T.{name}" not in PLAYER
    assert f"{name}:()=>" not in BUNDLE
