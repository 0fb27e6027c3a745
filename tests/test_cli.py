"""``uav-mpc simulate`` as a user runs it: the installed command, its files and its exit codes."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import SCENARIOS

UAV_MPC = str(Path(sys.executable).with_name("uav-mpc"))
SUMMARY_KEYS = {"scenario", "mode", "seed", "reached_target", "time_s", "steps", "min_clearance_m",
                "violation_steps", "infeasible_steps", "solve_ms"}


def run(*args):
    return subprocess.run([UAV_MPC, *map(str, args)], capture_output=True, text=True, timeout=300)


def rows(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def without_timing(table):
    return [{k: v for k, v in r.items() if k != "solve_ms"} for r in table]


@pytest.fixture(scope="module")
def head_on_runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim")
    for name in ("a", "b"):
        r = run(
            "simulate",
            SCENARIOS / "head-on-30.yaml",
            "--mode",
            "closed_loop",
            "--seed",
            4,
            "--out",
            out / name,
        )
        assert r.returncode == 0, r.stderr
    return out


def test_simulate_writes_the_four_files_with_the_documented_columns(head_on_runs):
    d = head_on_runs / "a"
    assert {p.name for p in d.iterdir()} >= {
        "trajectory.csv",
        "enemies.csv",
        "summary.json",
        "mission.png",
    }
    traj, enemies = rows(d / "trajectory.csv"), rows(d / "enemies.csv")
    assert list(traj[0])[:10] == [
        "t",
        "x",
        "y",
        "vx",
        "vy",
        "ux",
        "uy",
        "mode",
        "status",
        "solve_ms",
    ]
    assert list(enemies[0])[:5] == ["t", "id", "x", "y", "range"]
    assert {r["t"] for r in enemies} == {r["t"] for r in traj}
    summary = json.loads((d / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary) and set(summary["solve_ms"]) >= {"median", "p95", "max"}
    assert (
        summary["mode"] == "closed_loop" and summary["seed"] == 4 and summary["steps"] == len(traj)
    )
    assert (d / "mission.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_same_file_seed_and_mode_give_the_same_files(head_on_runs):
    a, b = head_on_runs / "a", head_on_runs / "b"
    assert without_timing(rows(a / "trajectory.csv")) == without_timing(rows(b / "trajectory.csv"))
    assert (a / "enemies.csv").read_text() == (b / "enemies.csv").read_text()
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in (a, b))
    sa.pop("solve_ms"), sb.pop("solve_ms")
    assert sa == sb


def test_bad_scenario_exits_non_zero_naming_file_and_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        (SCENARIOS / "thesis-5.1.yaml").read_text().replace("horizon: 10", "horizon: ten")
    )
    r = run("simulate", bad, "--out", tmp_path / "o")
    assert r.returncode == 2
    assert "bad.yaml" in r.stderr and "planner.horizon" in r.stderr and "integer" in r.stderr
    assert not (tmp_path / "o").exists()


def test_bad_arguments_exit_non_zero_with_a_reason(tmp_path):
    r = run("simulate", SCENARIOS / "thesis-5.1.yaml", "--mode", "bogus", "--out", tmp_path)
    assert r.returncode != 0 and "bogus" in r.stderr
    r = run("simulate", tmp_path / "missing.yaml", "--out", tmp_path / "o")
    assert r.returncode == 2 and "missing.yaml" in r.stderr


EXPECTED_FIGURES = {f"fig{n}.png" for n in
                    ["5.2", "5.3", "5.4", "5.5", "5.6", "5.7"] + [f"6.{k}" for k in range(1, 13)]
                    + [f"7.{k}" for k in range(1, 6)]}


@pytest.mark.slow
def test_figures_writes_one_png_per_thesis_figure_named_by_number(tmp_path):
    r = run("figures", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    assert {p.name for p in tmp_path.iterdir()} == EXPECTED_FIGURES


def test_a_horizon_beyond_the_planners_limit_is_refused_when_the_file_is_read(tmp_path):
    bad = tmp_path / "long.yaml"
    bad.write_text(
        (SCENARIOS / "thesis-5.1.yaml").read_text().replace("horizon: 10", "horizon: 500")
    )
    r = run("simulate", bad, "--out", tmp_path / "o")
    assert r.returncode == 2
    assert f"{bad}: planner.horizon: expected an integer in [1, " in r.stderr
    assert not (tmp_path / "o").exists()
