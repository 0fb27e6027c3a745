"""Every planner setting is checked by one rule, the same for a scenario file, a PlannerSetup
and a planner-node parameter."""

import dataclasses

import pytest
import yaml

from uav_mpc.assumptions import MAX_HORIZON
from uav_mpc.planners import PLANNERS, PlannerSetup
from uav_mpc.planners.setup import FIELD_RULES, FROM_FILE
from uav_mpc.rules import MODES, PLANNER_KEYS
from uav_mpc.scenario import PlannerConfig, ScenarioError, parse_scenario
from uav_mpc.scenarios import scenario_file

BAD = [
    ("dt", 0.0), ("horizon", 0), ("horizon", MAX_HORIZON + 1), ("horizon", 2.5), ("q", -1.0),
    ("r", float("nan")), ("speed_max", float("inf")), ("accel_max", 0), ("target", [1.0]),
    ("target", [0.0, float("nan")]), ("deflection_deg", 90.0), ("deflection_deg", -1.0),
    ("deflection_trigger_deg", 181.0), ("disturbance_bound", -0.1), ("solver", "cplex"),
    ("minmax_method", "lmi"), ("propagation", "sideways"),
]


@pytest.fixture
def setup(scenario):
    return PlannerSetup.from_scenario(scenario("thesis-7.1"))


def test_every_field_of_the_planner_setup_has_a_rule():
    assert set(FIELD_RULES) == {f.name for f in dataclasses.fields(PlannerSetup)}


@pytest.mark.parametrize("name, value", BAD, ids=[f"{n}={v}" for n, v in BAD])
def test_a_bad_planner_setting_is_refused_naming_the_field_and_what_was_expected(
    setup, name, value
):
    with pytest.raises(ValueError, match=rf"^{name}: expected .*, got "):
        dataclasses.replace(setup, **{name: value})
    assert PlannerSetup.problem(name, value).startswith("expected ")


def test_the_scenario_file_and_the_planner_setup_share_the_deflection_range():
    raw = yaml.safe_load(scenario_file("thesis-7.1").read_text())
    raw["planner"]["deflection_deg"] = 90
    with pytest.raises(
        ScenarioError, match=r"planner\.deflection_deg: expected degrees in \[0, 90\)"
    ):
        parse_scenario(raw)
    assert PlannerSetup.problem("deflection_deg", 90) == "expected degrees in [0, 90), got 90"


def test_the_planner_registry_implements_exactly_the_modes():
    assert tuple(PLANNERS) == MODES
    assert all(PLANNERS[m].name == m for m in MODES)


def test_the_scenario_keys_and_the_planner_setup_share_one_table_of_rules_and_defaults():
    for name in FROM_FILE:
        key = PLANNER_KEYS[name]
        assert FIELD_RULES[name] is key.rule
        if not key.required:
            assert PlannerSetup.__dataclass_fields__[name].default == key.default
            assert PlannerConfig.__dataclass_fields__[name].default == key.default


def test_a_planner_key_out_of_the_planners_range_is_refused_when_the_file_is_read():
    raw = yaml.safe_load(scenario_file("thesis-7.1").read_text())
    raw["planner"]["horizon"] = MAX_HORIZON + 1
    with pytest.raises(ScenarioError, match=r"f\.yaml: planner\.horizon: expected an integer in"):
        parse_scenario(raw, "f.yaml")
