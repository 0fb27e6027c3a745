"""summary.json's clearance comes from the scenario's true platforms, replayed along the track."""

from pathlib import Path

from uav_mpc.scenario import load_scenario
from uav_mpc.simulation import simulate, true_enemy_rows

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def test_the_platforms_recomputed_along_the_track_are_those_the_mission_flew_against():
    s = load_scenario(SCENARIOS / "thesis-7.1.yaml")  # pursuers: their motion depends on the track
    log = simulate(s, mode="closed_loop")
    assert any(r["vx"] != 0 for r in log.enemies), "the pursuers moved"
    assert true_enemy_rows(s, log.trajectory) == log.enemies
