"""``uav-mpc stress``: a small fixed set of random layouts (the generator's seed 0,
4 layouts x every mode, missions cut at 60 s, noise on) through the real command: stress.csv
with the issue's columns, the plot, every layout saved so any row re-flies with ``simulate``,
and no run entering a range."""

import csv
import json
import subprocess
import sys

import pytest

from uav_mpc.scenario import MODES, load_scenario
from uav_mpc.stress import STRESS_COLUMNS

ISSUE_COLUMNS = (
    "layout",
    "mode",
    "reached_target",
    "min_clearance_m",
    "violation_steps",
    "relaxed_steps",
    "fallback_steps",
    "end_reason",
    "solve_ms_p99",
)
# A budget of 20 periods per step: on a loaded machine the default (dt/2) cuts some steps at
# their deadline, and a re-flown row would then differ by when the machine was busy.
FIXED_SET = ["--layouts", "4", "--seed", "0", "--kind", "mixed", "--max-time", "60",
             "--time-budget-fraction", "20"]


def uav_mpc(*args):
    return subprocess.run(
        [sys.executable, "-m", "uav_mpc.cli", *args], capture_output=True, text=True
    )


@pytest.fixture(scope="module")
def stress_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("stress")
    run = uav_mpc(
        "stress", *FIXED_SET, "--modes", ",".join(MODES), "--jobs", "2", "--out", str(out)
    )
    assert run.returncode == 0, run.stderr
    with (out / "stress.csv").open() as fh:
        reader = csv.DictReader(fh)
        return out, reader.fieldnames, list(reader), run


def test_the_command_writes_stress_csv_with_the_issues_columns_the_plot_and_every_layout(
    stress_run,
):
    out, header, rows, run = stress_run
    assert tuple(header[:9]) == ISSUE_COLUMNS and tuple(header) == STRESS_COLUMNS
    layouts = [f"mixed-s0-{i:03d}" for i in range(4)]
    assert [(r["layout"], r["mode"]) for r in rows] == [
        (name, m) for name in layouts for m in MODES
    ]
    assert all(
        r["error"] == "" and r["end_reason"] in ("reached_target", "max_time", "no_safe_path")
        for r in rows
    )
    assert all(
        float(r["solve_ms_p99"]) > 0 and float(r["measurement_std"]) > 0 for r in rows
    )  # noise on
    assert sorted(p.stem for p in (out / "layouts").glob("*.yaml")) == layouts
    assert all(
        load_scenario(out / "layouts" / f"{name}.yaml").max_time == 60.0 for name in layouts
    )
    assert (out / "stress.png").stat().st_size > 10_000
    assert "stress 4 layouts" in run.stderr and "minmax" in run.stdout  # progress bar and summary


def test_any_row_re_flies_with_simulate_from_its_saved_layout(stress_run, tmp_path):
    out, _, rows, _ = stress_run
    row = min(rows, key=lambda r: float(r["min_clearance_m"]))  # the closest call of the set
    run = uav_mpc(
        "simulate",
        str(out / "layouts" / f"{row['layout']}.yaml"),
        "--mode",
        row["mode"],
        "--seed",
        row["seed"],
        "--no-plot",
        "--out",
        str(tmp_path / "again"),
    )
    assert run.returncode == 0, run.stderr
    again = json.loads((tmp_path / "again" / "summary.json").read_text())
    assert (
        str(again["reached_target"]) == row["reached_target"]
        and again["end_reason"] == row["end_reason"]
    )
    assert again["min_clearance_m"] == pytest.approx(float(row["min_clearance_m"]), abs=1e-6)
    for k in ("violation_steps", "relaxed_steps", "fallback_steps", "steps"):
        assert again[k] == int(row[k]), k


def test_on_the_fixed_set_no_run_of_any_mode_enters_a_range(stress_run):
    _, _, rows, _ = stress_run
    entering = [
        (r["layout"], r["mode"], r["violation_steps"], r["min_clearance_m"])
        for r in rows
        if int(r["violation_steps"]) > 0
    ]
    assert entering == []


@pytest.mark.parametrize(
    "args, message",
    [
        (["--layouts", "0"], "argument --layouts: expected a positive integer, got '0'"),
        (["--layouts", "2", "--kind", "crowded"], "argument --kind: invalid choice: 'crowded'"),
        (
            ["--layouts", "2", "--modes", "robust"],
            "expected one of nominal, closed_loop, minmax, got 'robust'",
        ),
        (
            ["--layouts", "2", "--max-time", "-5"],
            "argument --max-time: expected a finite number of seconds > 0, got '-5'",
        ),
        (
            ["--layouts", "2", "--seed", "-1"],
            "argument --seed: expected an integer >= 0, got '-1'",
        ),
    ],
)
def test_bad_arguments_are_rejected_with_the_reason_before_anything_runs(tmp_path, args, message):
    run = uav_mpc("stress", *args, "--out", str(tmp_path / "x"))
    assert run.returncode == 2 and message in run.stderr
    assert not (tmp_path / "x").exists()
