"""A fleet: the ``uavs:``/``fleet:`` format, separation rows, pacing, the enemies' choice of UAV,
the headless loop and its files, and ``--fleet N`` abreast."""

import copy
import csv
import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import yaml
from conftest import SCENARIOS

from uav_mpc.enemies import DefenceSystem
from uav_mpc.fleet import simulate_fleet, summarise_fleet
from uav_mpc.layouts import abreast, draw_layouts
from uav_mpc.mission import TRAJECTORY_COLUMNS
from uav_mpc.planners import PlannerSetup, make_planner
from uav_mpc.planners.pacing import pace_cap, remaining_length
from uav_mpc.planners.rows.separation import NeighbourPlan
from uav_mpc.scenario import ScenarioError, load_scenario, parse_scenario, scenario_dict
from uav_mpc.simulation import simulate

FLEET = yaml.safe_load((SCENARIOS / "fleet-3.yaml").read_text())


def fleet_doc(**changes):
    doc = copy.deepcopy(FLEET)
    doc.update(changes)
    return doc


def problems(doc) -> list[str]:
    with pytest.raises(ScenarioError) as err:
        parse_scenario(doc, "f.yaml")
    return err.value.problems


def test_a_fleet_file_loads_its_uavs_in_order_with_ids_and_the_fleet_rules():
    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    assert [u.id for u in s.members] == ["uav1", "uav2", "uav3"]
    assert s.uav is s.members[0] and s.is_fleet
    f = s.fleet
    assert (f.separation_m, f.arrival, f.arrival_window_s) == (60.0, "together", 15.0)
    assert scenario_dict(parse_scenario(scenario_dict(s))) == scenario_dict(s)


@pytest.mark.parametrize("name", ["thesis-5.1", "thesis-6.1", "thesis-6.2", "thesis-7.1",
                                  "head-on-0", "head-on-30", "head-on-45"])
def test_every_single_uav_file_stays_as_it_was(name):
    s = load_scenario(SCENARIOS / f"{name}.yaml")
    d = scenario_dict(s)
    assert "uav" in d and "uavs" not in d and "fleet" not in d
    assert not s.is_fleet and s.members == (s.uav,)
    assert scenario_dict(s.member(0)) == d


def test_bad_fleet_files_are_refused_naming_the_key():
    both = fleet_doc(uav=FLEET["uavs"][0])
    assert any("not both" in p for p in problems(both))
    no_fleet = fleet_doc()
    del no_fleet["fleet"]
    assert problems(no_fleet) == ["fleet: missing required key with uavs (separation_m, arrival, "
                                  "arrival_window_s)"]
    twice = fleet_doc(uavs=[FLEET["uavs"][0], FLEET["uavs"][0]])
    assert problems(twice) == ["uavs[1].id: duplicate id 'uav1' (ids must be unique)"]
    bad_id = fleet_doc(uavs=[dict(FLEET["uavs"][0], id="1st/uav")])
    assert problems(bad_id)[0].startswith("uavs[0].id: expected a name of letters")
    inside = fleet_doc(uavs=[dict(FLEET["uavs"][0], position=[2500.0, 2900.0])])
    assert problems(inside)[0].startswith("uavs[0].position: starts inside the range")
    arrival = fleet_doc(fleet=dict(FLEET["fleet"], arrival="first"))
    assert problems(arrival) == ["fleet.arrival: expected one of together, any, got 'first'"]
    single = yaml.safe_load((SCENARIOS / "thesis-7.1.yaml").read_text())
    single["fleet"] = FLEET["fleet"]
    assert problems(single) == ["fleet: only with uavs (a list of UAVs), not with uav"]


def test_a_uav_may_have_its_own_target():
    uavs = copy.deepcopy(FLEET["uavs"])
    uavs[2]["target"] = {"position": [3000.0, 3400.0], "radius": 30.0}
    s = parse_scenario(fleet_doc(uavs=uavs))
    assert s.member(2).target.position.tolist() == [3000.0, 3400.0]
    assert s.member(0).target is s.target
    assert scenario_dict(parse_scenario(scenario_dict(s))) == scenario_dict(s)


def test_a_neighbours_plan_is_interpolated_and_its_tube_grows_with_its_age():
    n = NeighbourPlan("b", 1.0, 0.5, np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]]), 60.0, 20.0)
    assert np.allclose(n.positions(np.array([1.25, 2.0, 3.0])), [[5, 0], [20, 0], [40, 0]])
    times = np.array([1.5, 2.0, 4.0])
    fresh, stale = n.tube(times, now=1.5), n.tube(times, now=4.0)
    assert fresh[0] == 0.0 and fresh.max() <= 10.0  # capped while fresh
    assert stale[-1] == pytest.approx(min(np.sqrt(2) * 20 * 2.5 ** 2, 2 * 60 * 2.5))


def planner_for(mode="nominal"):
    s = load_scenario(SCENARIOS / "fleet-3.yaml").member(1)
    return s, make_planner(mode, PlannerSetup.from_scenario(s))


@pytest.mark.parametrize("mode", ["nominal", "closed_loop", "minmax"])
def test_a_plan_keeps_the_separation_from_a_uav_planned_across_its_path(mode):
    s, planner = planner_for(mode)
    x = np.concatenate([s.uav.position, s.uav.velocity, np.zeros(2)])
    free = planner.plan(x, [])
    # another UAV holding a point on the way, nearer to the free plan's end than 60 m
    blocker = free.path[-1] + 40.0 * s.uav.velocity / np.hypot(*s.uav.velocity)
    assert np.min(np.hypot(*(free.path - blocker).T)) < 60.0
    n = NeighbourPlan("uav1", 0.0, s.planner.dt, np.tile(blocker, (11, 1)), 0.0, 0.0, ahead=True)
    _, planner = planner_for(mode)
    sep = planner.rows["separation"]
    sep.separation_m, sep.neighbours, sep.now = 60.0, [n], 0.0
    plan = planner.plan(x, [])
    assert plan.status in ("optimal", "deadline")
    assert np.min(np.hypot(*(plan.path - blocker).T)) >= 60.0 - 1e-6


def test_pacing_caps_the_speed_towards_the_goal_at_what_arrives_at_the_agreed_time():
    path = np.array([[0.0, 0.0], [30.0, 40.0]])
    assert remaining_length(path, np.array([30.0, 140.0])) == pytest.approx(150.0)
    assert pace_cap(0.0, 600.0, 20.0, 60.0, 20.0) == 30.0
    assert pace_cap(0.0, 600.0, 40.0, 60.0, 20.0) == 20.0  # not below the floor
    assert pace_cap(0.0, 600.0, 10.0, 60.0, 20.0) is None  # the UAV that sets the time
    s, planner = planner_for()
    planner.rows["pace"].cap = 30.0
    log = simulate(replace(s, max_time=20.0), planner=planner)
    speeds = [r["speed"] for r in log.trajectory]
    assert max(speeds) <= 30.0 + 1.0  # the disturbance (1 m/s^2) on top of the cap
    assert max(speeds[-20:]) > 28.0  # paced, not stopped


def test_each_pursuer_chases_the_nearest_uav_and_a_layer_wakes_on_the_first_inside():
    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    d = DefenceSystem(s.enemies, s.defence_layers, s.target.position)
    far, near_outer1 = np.array([0.0, -5000.0]), np.array([3500.0, 1200.0])
    d.step(np.array([far, near_outer1]), 0.2)
    by_id = {p.id: p for p in d.platforms}
    assert by_id["outer-1"].active and by_id["inner-1"].active is False
    v = by_id["outer-1"].velocity
    assert v @ (near_outer1 - s.enemies[3].position) > 0  # towards the UAV near it


@pytest.fixture(scope="module")
def fleet_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("fleet")
    done = subprocess.run([sys.executable, "-m", "uav_mpc.cli", "simulate",
                           str(SCENARIOS / "fleet-3.yaml"), "--mode", "nominal", "--out",
                           str(out)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return out


def test_simulate_writes_a_trajectory_per_uav_one_enemies_file_and_the_fleet_summary(fleet_run):
    summary = json.loads((fleet_run / "summary.json").read_text())
    assert [u["id"] for u in summary["uavs"]] == ["uav1", "uav2", "uav3"]
    for u in summary["uavs"]:
        with (fleet_run / u["id"] / "trajectory.csv").open() as fh:
            assert tuple(next(csv.reader(fh))) == TRAJECTORY_COLUMNS
    assert (fleet_run / "enemies.csv").exists() and (fleet_run / "mission.png").exists()
    assert summary["all_reached"] and summary["min_separation_m"] >= 60.0
    arrivals = [u["time_s"] for u in summary["uavs"]]
    assert summary["arrival_spread_s"] == pytest.approx(max(arrivals) - min(arrivals))
    assert summary["arrival_spread_s"] <= FLEET["fleet"]["arrival_window_s"]  # together
    assert all(u["violation_steps"] == 0 for u in summary["uavs"])


def test_the_fleet_summary_measures_the_closest_pair_at_common_samples():
    s = load_scenario(SCENARIOS / "fleet-3.yaml")
    log = simulate_fleet(parse_scenario({**scenario_dict(s), "max_time": 4.0}))
    summary = summarise_fleet(log)
    rows = {i: m.trajectory for i, m in log.uavs.items()}
    closest = min(np.hypot(a["x"] - b["x"], a["y"] - b["y"])
                  for i, j in [("uav1", "uav2"), ("uav1", "uav3"), ("uav2", "uav3")]
                  for a, b in zip(rows[i], rows[j]))
    assert summary["min_separation_m"] == pytest.approx(closest)
    assert not summary["all_reached"] and summary["arrival_spread_s"] is None


def test_a_layout_flown_abreast_puts_n_uavs_150_m_apart_across_the_approach():
    layout = draw_layouts(1, 3, "moderate")[0]
    fleet = abreast(layout, 3)
    starts = np.array([u.position for u in fleet.members])
    assert np.allclose(np.hypot(*np.diff(starts, axis=0).T), 150.0, atol=0.2)
    heading = layout.target.position - layout.uav.position
    assert np.allclose(np.diff(starts, axis=0) @ heading, 0.0, atol=0.2 * np.linalg.norm(heading))
    assert fleet.fleet.separation_m == 60.0 and fleet.name.endswith("-fleet3")


def test_the_ros_stack_refuses_a_fleet_on_an_aircraft_plant_naming_why():
    done = subprocess.run([sys.executable, "-m", "uav_mpc.cli", "launch",
                           str(SCENARIOS / "fleet-3.yaml"), "--plant", "jsbsim"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert "a fleet (uavs:) flies the unicycle plant" in done.stderr


def test_stress_with_fleet_flies_every_layout_with_n_uavs_abreast(tmp_path):
    done = subprocess.run([sys.executable, "-m", "uav_mpc.cli", "stress", "--layouts", "1",
                           "--seed", "5", "--kind", "moderate", "--fleet", "2", "--modes",
                           "nominal", "--max-time", "4", "--jobs", "1", "--quiet", "--no-plot",
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    with (tmp_path / "stress.csv").open() as fh:
        [row] = list(csv.DictReader(fh))
    assert row["layout"].endswith("-fleet2") and row["uavs"] == "2"
    assert float(row["min_separation_m"]) > 0
    fleet = load_scenario(tmp_path / "layouts" / f"{row['layout']}.yaml")
    assert [u.id for u in fleet.members] == ["uav1", "uav2"]
    # abreast, 150 m apart, and flown no closer than the fleet's separation
    start = np.hypot(*(fleet.members[1].position - fleet.members[0].position))
    assert start == pytest.approx(150.0, abs=0.2)
    assert fleet.fleet.separation_m <= float(row["min_separation_m"]) <= start + 1e-6


def stress_fleet(seed: int, index: int):
    """Layout ``index`` of ``uav-mpc stress --seed SEED --kind moderate --fleet 3``."""
    from uav_mpc.stress import stress_layouts

    return stress_layouts(index + 1, seed, "moderate", fleet=3)[index]


@pytest.mark.slow
def test_a_uav_the_fleet_holds_back_does_not_dash_in_ahead_of_the_others():
    """moderate-s3003-003 (nominal): the third UAV holds near the target while the first flies a
    long way round; its certified dash, no part of the pacing rows, took it in 110 s before
    the next arrival. Held back, it dashes with the next one, within the window."""
    summary = summarise_fleet(simulate_fleet(stress_fleet(3003, 3), "nominal"))
    arrivals = sorted(u["time_s"] for u in summary["uavs"] if u["reached_target"])
    assert len(arrivals) >= 2 and arrivals[1] - arrivals[0] <= 15.0
    assert summary["separation_violations"] == 0 and summary["violation_steps"] == 0


@pytest.mark.slow
def test_two_uavs_at_a_shared_target_take_turns_instead_of_keeping_each_other_out():
    """moderate-s8412-000 (nominal): the second and third UAV came within each other's disc of
    the target, 29-69 m from it, and kept each other out of it for 10 s (spread 18.5 s). The
    one with the longer way left waits at the target's door while the other goes in."""
    summary = summarise_fleet(simulate_fleet(stress_fleet(8412, 0), "nominal"))
    assert summary["all_reached"] and summary["arrival_spread_s"] <= 15.0
    assert summary["separation_violations"] == 0 and summary["violation_steps"] == 0
