"""``uav-mpc bench``: its output interface (no timing assertions: numbers are printed)."""

import json

import numpy as np
import pytest

from uav_mpc.bench import (
    ModeRun,
    StateSet,
    bound_ratios,
    growth_exponent,
    layout_state_sets,
    pad_platforms,
    record_states,
    run_mode,
    speed_ratio,
)
from uav_mpc.cli import main

KEYS = ["mode", "horizon", "median_ms", "p95_ms", "setup_ms", "feasible_fraction",
        "worst_case_bound_ratio", "p99_ms", "max_ms", "platforms", "layouts"]  # issues 4, 10


def test_bench_writes_the_issue_json_the_tables_and_the_plot(tmp_path, capsys):
    out, png = tmp_path / "bench.json", tmp_path / "bench.png"
    modes = "nominal,closed_loop,minmax,reference_sdp,baseline_cvxpy_fresh,baseline_cvxpy_loops"
    assert main(["bench", "--quick", "--source", "thesis", "--platforms", "7", "--modes", modes,
                 "--json", str(out), "--plot", str(png)]) == 0
    doc = json.loads(out.read_text())
    rows = doc["results"]
    assert {(r["mode"], r["horizon"]) for r in rows} == {
        (m, N) for m in modes.split(",") for N in (2, 5)
    }
    for r in rows:
        assert list(r)[:len(KEYS)] == KEYS
        assert 0 < r["median_ms"] <= r["p95_ms"] <= r["p99_ms"] <= r["max_ms"]
        assert r["setup_ms"] > 0
        assert 0 <= r["feasible_fraction"] <= 1 and r["platforms"] == 7 and r["layouts"] is None
        assert (r["worst_case_bound_ratio"] is None) == (r["mode"] != "minmax")
        # the planners' preparation phase is timed apart; the baselines prepare nothing
        prepares = r["mode"] in ("nominal", "closed_loop", "minmax", "reference_sdp")
        assert (r["prepare_cpu_p99_ms"] is not None) == prepares
        assert not prepares or 0 <= r["prepare_cpu_p99_ms"] <= r["prepare_cpu_max_ms"]
    assert all(
        1 - 1e-5 <= r["worst_case_bound_ratio"] <= 1.05 for r in rows if r["mode"] == "minmax"
    )
    assert set(doc["growth_exponents"]) == set(modes.split(","))
    assert png.stat().st_size > 10_000
    text = capsys.readouterr().out
    assert "growth exponent" in text and "speed ratio" in text and "reference_sdp" in text
    # the plant's cost per step beside the planner's, and a JSBSim mission's speed
    assert [p["plant"] for p in doc["plants"]] == ["unicycle", "jsbsim:J3Cub"]
    assert all(p["step_ms"] > 0 and p["real_time_factor"] > 0 for p in doc["plants"])
    mission = doc["jsbsim_mission"]
    assert mission["real_time_factor"] > 0
    # its wall time per step split: the planner's own step and the rest (the plant, ...)
    assert mission["planner_ms_per_step"] > 0 and mission["rest_ms_per_step"] > 0
    assert (mission["planner_ms_per_step"] + mission["rest_ms_per_step"]) * mission["steps"] \
        == pytest.approx(1e3 * mission["wall_s"])
    assert "plant cost per sample step" in text


def test_bench_replays_random_layouts_padded_to_each_platform_count(tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "--quick", "--source", "layouts", "--modes",
                 "nominal,minmax,reference_sdp", "--horizons", "5", "--platforms", "7,50",
                 "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["results"]
    # the reference runs at the first platform count only
    assert {(r["mode"], r["platforms"]) for r in rows} == {
        ("nominal", 7), ("minmax", 7), ("reference_sdp", 7), ("nominal", 50), ("minmax", 50)}
    assert all(r["layouts"] == 2 and r["source"] == "layouts" for r in rows)
    # decoys make no state infeasible: each mode solves as many states with 50 platforms as
    # with 7 (a state the flown minmax mission itself had to keep out of stays relaxed)
    share = {(r["mode"], r["platforms"]): r["feasible_fraction"] for r in rows}
    assert share["nominal", 50] == share["nominal", 7]
    assert share["minmax", 50] == share["minmax", 7]
    assert share["minmax", 7] == share["reference_sdp", 7] > 0.5
    minmax = next(r for r in rows if r["mode"] == "minmax" and r["platforms"] == 7)
    assert 1 - 1e-5 <= minmax["worst_case_bound_ratio"] <= 1.05


def test_decoys_pad_every_state_and_keep_clear_of_the_track():
    sets = layout_state_sets(1, seed=3, per_layout=4)
    padded = pad_platforms(sets, 50)[0]
    assert all(len(enemies) == 50 for _, enemies in padded.states)
    decoys = [e for e in padded.states[0][1] if e.id.startswith("decoy")]
    # fixed per flight
    assert decoys == [e for e in padded.states[-1][1] if e.id.startswith("decoy")]
    for x, _ in padded.states:
        assert all(np.linalg.norm(x[:2] - e.position) > e.radius + 300 for e in decoys)


def test_bench_rejects_an_unknown_mode_and_a_bad_horizon(capsys):
    with pytest.raises(SystemExit) as e:
        main(["bench", "--modes", "nominal,fastest"])
    assert e.value.code == 2 and "baseline_cvxpy_loops" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["bench", "--horizons", "5,0"])
    assert e.value.code == 2 and "positive integers" in capsys.readouterr().err


def run(mode, times, horizon=10, costs=None, statuses=None):
    r = ModeRun(mode, horizon, 1.0)
    r.states = list(range(len(times)))
    r.times_ms = list(times)
    r.costs = list(costs if costs is not None else np.ones(len(times)))
    r.statuses = list(statuses or ["optimal"] * len(times))
    return r


def test_growth_exponent_recovers_a_power_law_from_n_5_on():
    runs = [run("m", [0.3] * 3, horizon=N) for N in (1, 2)]  # overhead-dominated, ignored
    runs += [run("m", [2e-3 * N**3] * 3, horizon=N) for N in (5, 10, 20, 30)]
    assert growth_exponent(runs) == pytest.approx(3.0)


def test_ratios_use_only_the_states_both_modes_solved():
    ours = run("minmax", [1.0, 1.0, 1.0, 1.0])
    ref = run("reference_sdp", [50.0, 70.0, 60.0, 60.0], costs=[10.0, 10.0, 10.0, 10.0],
              statuses=["optimal", "optimal", "optimal", "relaxed"])
    ref.twins = [("optimal", 10.0), ("deadline", 12.0), ("relaxed", 30.0), ("optimal", 40.0)]
    assert list(bound_ratios(ref)) == [1.0, 1.2]  # minmax's bound on the reference's problems
    ref.states, ref.times_ms = [0, 1], [50.0, 70.0]  # a slow mode replays a subset
    assert speed_ratio(ours, ref) == pytest.approx(60.0)


def test_the_bound_ratio_compares_one_problem_and_never_falls_below_one(scenario):
    s = scenario("thesis-7.1", route=None)  # the planner as it flies by default: route, along-plan
    sets = [StateSet(s, record_states(s, 4))]
    ref = run_mode("reference_sdp", sets, 10)
    r = bound_ratios(ref)
    assert r.size == 4 and np.all(r >= 1 - 1e-5) and np.all(r <= 1.05), r
