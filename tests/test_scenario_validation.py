"""Scenario files: every kind of bad field gives exactly one message naming the file, the key and
what was expected, and nothing but ScenarioError ever leaves the loader."""

import copy
import subprocess
import sys

import pytest
import yaml
from conftest import SCENARIOS

from uav_mpc.scenario import ScenarioError, load_scenario, parse_scenario

BASE = yaml.safe_load((SCENARIOS / "thesis-7.1.yaml").read_text())


def parent(doc, path):
    """The mapping or list holding the field at ``path`` (a tuple of keys and indices)."""
    for k in path[:-1]:
        doc = doc[k]
    return doc


def edited(path, value):
    """thesis-7.1 with the field at ``path`` set to ``value``, or deleted (``DELETE``)."""
    doc = copy.deepcopy(BASE)
    node = parent(doc, path)
    if value is DELETE:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return doc


DELETE = object()

#: (what is wrong, path, new value, key the message starts with, words the expectation contains)
BAD_FIELDS = [
    ("number as a string", ("planner", "dt"), "0.2", "planner.dt", "finite number > 0"),
    ("negative sample time", ("planner", "dt"), -0.2, "planner.dt", "> 0"),
    ("infinite weight", ("planner", "q"), float("inf"), "planner.q", "finite number"),
    ("NaN weight", ("planner", "r"), float("nan"), "planner.r", "finite number"),
    ("fractional horizon", ("planner", "horizon"), 10.5, "planner.horizon", "integer >= 1"),
    ("boolean horizon", ("planner", "horizon"), True, "planner.horizon", "integer >= 1"),
    ("zero horizon", ("planner", "horizon"), 0, "planner.horizon", "integer >= 1"),
    (
        "unknown mode",
        ("planner", "mode"),
        "robust",
        "planner.mode",
        "nominal, closed_loop, minmax",
    ),
    (
        "deflection of 90 degrees",
        ("planner", "deflection_deg"),
        90,
        "planner.deflection_deg",
        "[0, 90)",
    ),
    (
        "negative trigger",
        ("planner", "deflection_trigger_deg"),
        -1,
        "planner.deflection_trigger_deg",
        "[0, 180]",
    ),
    (
        "negative disturbance bound",
        ("planner", "disturbance_bound"),
        -0.1,
        "planner.disturbance_bound",
        ">= 0",
    ),
    (
        "point with three numbers",
        ("uav", "position"),
        [1, 2, 3],
        "uav.position",
        "two finite numbers",
    ),
    (
        "point with NaN",
        ("uav", "position"),
        [1.0, float("nan")],
        "uav.position",
        "two finite numbers",
    ),
    (
        "point as a mapping",
        ("target", "position"),
        {"x": 1, "y": 2},
        "target.position",
        "two finite numbers",
    ),
    (
        "integer too large for a float",
        ("uav", "velocity"),
        [10**400, 0],
        "uav.velocity",
        "two finite numbers",
    ),
    (
        "start faster than the limit",
        ("uav", "velocity"),
        [70.0, 0.0],
        "uav.velocity",
        "speed <= uav.speed_max",
    ),
    ("negative speed limit", ("uav", "speed_max"), -1, "uav.speed_max", "> 0"),
    ("zero acceleration limit", ("uav", "accel_max"), 0, "uav.accel_max", "> 0"),
    ("zero target radius", ("target", "radius"), 0, "target.radius", "> 0"),
    ("negative noise", ("noise", "process_std"), -1.0, "noise.process_std", ">= 0"),
    (
        "unbounded noise for minmax",
        ("noise", "process_bound"),
        0.0,
        "noise.process_bound",
        "bound > 0",
    ),
    ("huge integer max_time", ("max_time",), 10**400, "max_time", "finite number > 0"),
    ("negative seed", ("seed",), -1, "seed", "integer >= 0"),
    ("fractional seed", ("seed",), 1.5, "seed", "integer >= 0"),
    ("empty name", ("name",), "", "name", "non-empty string"),
    ("numeric name", ("name",), 42, "name", "non-empty string"),
    ("numeric source", ("source",), 7.1, "source", "a string"),
    ("unknown top-level key", ("sead",), 3, "sead", "unknown key"),
    ("unknown planner key", ("planner", "horizn"), 10, "planner.horizn", "unknown key"),
    ("unknown enemy key", ("enemies", 0, "rnage"), 250.0, "enemies[0].rnage", "unknown key"),
    ("missing section", ("noise",), DELETE, "noise", "missing required key"),
    ("missing planner field", ("planner", "dt"), DELETE, "planner.dt", "missing required key"),
    (
        "missing enemy field",
        ("enemies", 2, "range"),
        DELETE,
        "enemies[2].range",
        "missing required key",
    ),
    ("section not a mapping", ("planner",), [1, 2], "planner", "a mapping"),
    (
        "missing layers (enemies refer to them)",
        ("defence_layers",),
        DELETE,
        "defence_layers",
        "missing required key",
    ),
    ("no layers", ("defence_layers",), [], "defence_layers", "non-empty list of positive radii"),
    (
        "negative layer radius",
        ("defence_layers",),
        [3000.0, -2000.0, 700.0],
        "defence_layers",
        "positive radii",
    ),
    (
        "layers innermost first",
        ("defence_layers",),
        [700.0, 2000.0, 3000.0],
        "defence_layers",
        "strictly decreasing",
    ),
    ("enemies not a list", ("enemies",), {"id": "a"}, "enemies", "a list of platforms"),
    ("enemy not a mapping", ("enemies", 2), "inner-3", "enemies[2]", "a mapping"),
    ("duplicate id", ("enemies", 1, "id"), "inner-1", "enemies[1].id", "duplicate id 'inner-1'"),
    ("numeric id", ("enemies", 1, "id"), 2, "enemies[1].id", "non-empty string"),
    ("layer out of range", ("enemies", 3, "layer"), 4, "enemies[3].layer", "1..3"),
    ("layer zero", ("enemies", 3, "layer"), 0, "enemies[3].layer", "index into defence_layers"),
    (
        "layer as a string",
        ("enemies", 3, "layer"),
        "1",
        "enemies[3].layer",
        "index into defence_layers",
    ),
    ("zero range", ("enemies", 0, "range"), 0, "enemies[0].range", "> 0"),
    ("negative platform speed", ("enemies", 3, "speed_max"), -5, "enemies[3].speed_max", ">= 0"),
    ("negative buffer", ("enemies", 3, "buffer"), -1, "enemies[3].buffer", ">= 0"),
    ("zero pursuit gain", ("enemies", 3, "pursuit_gain"), 0, "enemies[3].pursuit_gain", "> 0"),
    (
        "start inside a range",
        ("uav", "position"),
        [900.0, 1000.0],
        "uav.position",
        "inside the range (+buffer) of enemies[4] 'outer-2'",
    ),
    (
        "start inside a buffer",
        ("enemies", 4, "buffer"),
        800.0,
        "uav.position",
        "inside the range (+buffer) of enemies[4]",
    ),
    (
        "target inside a static range",
        ("enemies", 0, "position"),
        [2900.0, 3000.0],
        "target.position",
        "static enemies[0] 'inner-1'",
    ),
]


@pytest.mark.parametrize(
    "what, path, value, key, expected", BAD_FIELDS, ids=[b[0] for b in BAD_FIELDS]
)
def test_each_bad_field_gives_one_message_naming_file_key_and_expectation(
    what, path, value, key, expected
):
    with pytest.raises(ScenarioError) as err:
        parse_scenario(edited(path, value), "missions/bad.yaml")
    assert len(err.value.problems) == 1, err.value.problems
    problem = err.value.problems[0]
    assert problem.startswith(key + ":")
    assert expected in problem
    assert f"missions/bad.yaml: {problem}" in str(err.value)


def test_every_problem_of_a_file_is_reported_together():
    doc = edited(("planner", "dt"), -1)
    doc["uav"]["accel_max"] = "fast"
    doc["enemies"][5]["id"] = "outer-1"
    with pytest.raises(ScenarioError) as err:
        parse_scenario(doc, "two.yaml")
    assert [p.split(":")[0] for p in err.value.problems] == [
        "planner.dt",
        "uav.accel_max",
        "enemies[5].id",
    ]
    assert str(err.value).startswith("two.yaml: invalid scenario (3 problems)")


def test_shipped_scenarios_and_optional_keys_still_load():
    for path in sorted(SCENARIOS.glob("*.yaml")):
        assert load_scenario(path).name == path.stem
    s = parse_scenario(edited(("enemies", 3, "pursuit_gain"), 0.3))
    assert s.enemies[3].pursuit_gain == 0.3 and s.enemies[0].buffer == 0.0


FILES = [
    ("missing file", None, "cannot read file"),
    ("a directory", "DIR", "cannot read file"),
    ("binary, not UTF-8", b"\xff\xfe\x00name", "not UTF-8 text"),
    ("broken YAML", b"planner: [1, 2\n", "not valid YAML"),
    ("two YAML documents", b"name: a\n---\nname: b\n", "not valid YAML"),
    ("nested too deeply for the parser", b"[" * 20000 + b"]" * 20000, "nested too deeply"),
    ("empty file", b"", "<top level>: expected a mapping, got None"),
    ("a list, not a mapping", b"- name: a\n", "<top level>: expected a mapping"),
]


@pytest.mark.parametrize("what, content, expected", FILES, ids=[f[0] for f in FILES])
def test_unreadable_or_malformed_files_give_one_message_naming_the_file(
    tmp_path, what, content, expected
):
    path = tmp_path / "mission.yaml"
    if content == "DIR":
        path.mkdir()
    elif content is not None:
        path.write_bytes(content)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    assert len(err.value.problems) == 1, err.value.problems
    assert expected in err.value.problems[0]
    assert err.value.source == str(path) and str(path) in str(err.value)


def test_the_command_line_prints_the_problem_and_exits_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(edited(("enemies", 3, "layer"), 7)))
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "uav_mpc.cli",
            "simulate",
            str(bad),
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 2
    assert (
        f"{bad}: enemies[3].layer: expected an integer index into defence_layers, 1..3, got 7"
        in run.stderr
    )
    assert "Traceback" not in run.stderr
    assert not (tmp_path / "out").exists()
