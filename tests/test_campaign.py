"""Monte-Carlo campaigns: reproducible seeds, parallel = serial, the exact campaign.csv columns,
and the safety certificate: 100 noise seeds on thesis-7.1 and the robust planner never enters a
range (closed_loop and nominal flown beside it under the same noise)."""

import csv
import subprocess
import sys
from dataclasses import replace

import pytest
from conftest import SCENARIOS

from uav_mpc.campaign import (
    CAMPAIGN_COLUMNS,
    campaign_seeds,
    mode_summary,
    read_campaign,
    run_campaign,
)
from uav_mpc.mission import summarise
from uav_mpc.planners.minmax import MINMAX_METHODS
from uav_mpc.simulation import simulate

#: The fastest way of solving the robust planner's problem (the SDP is the reference).
FAST_MINMAX = "tau_qp" if "tau_qp" in MINMAX_METHODS else "sdp"
REQUIRED = (
    "mode",
    "seed",
    "reached_target",
    "min_clearance_m",
    "violation_steps",
    "relaxed_steps",
    "fallback_steps",
    "solve_ms_median",
)

#: Seeds the non-robust planner is flown on beside the 100-seed certificate, for the printout.
COMPARED_SEEDS = 10


def without_timing(rows):
    return [{k: v for k, v in r.items() if k != "solve_ms_median"} for r in rows]


def test_seeds_are_consecutive_from_the_first_and_shared_by_every_mode():
    assert campaign_seeds(4) == [0, 1, 2, 3]
    assert campaign_seeds(3, first=10) == [10, 11, 12]
    with pytest.raises(ValueError, match="seeds"):
        campaign_seeds(0)


def test_a_campaign_is_reproducible_and_independent_of_the_number_of_workers(scenario):
    s = scenario("thesis-6.2")
    # a budget no step reaches: a step cut at its deadline depends on the machine's load
    s = replace(s, planner=replace(s.planner, time_budget=60.0))
    serial = run_campaign(s, ["nominal", "closed_loop"], [3, 4, 5], jobs=1, progress=False)
    parallel = run_campaign(s, ["nominal", "closed_loop"], [3, 4, 5], jobs=2, progress=False)
    assert without_timing(serial) == without_timing(parallel)
    assert [(r["mode"], r["seed"]) for r in serial] == [
        (m, k) for m in ("nominal", "closed_loop") for k in (3, 4, 5)
    ]
    alone = summarise(simulate(s, mode="closed_loop", seed=4))  # any row is one `simulate` run
    row = serial[4]
    assert {k: row[k] for k in REQUIRED[2:7]} == {k: alone[k] for k in REQUIRED[2:7]}


def test_a_run_that_raises_is_reported_in_its_row_and_the_others_complete(scenario):
    s = scenario("thesis-5.1")
    rows = run_campaign(s, ["nominal", "no-such-mode"], [0, 1], jobs=1, progress=False)
    good, bad = rows[:2], rows[2:]
    assert all(r["error"] == "" and r["reached_target"] for r in good)
    assert all(
        r["error"].startswith("ValueError: mode: expected one of") and r["reached_target"] is False
        for r in bad
    )
    assert mode_summary(rows)["no-such-mode"]["failed_runs"] == 2


def test_the_command_writes_campaign_csv_with_the_exact_columns_and_the_plot(tmp_path):
    out = tmp_path / "camp"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "uav_mpc.cli",
            "campaign",
            str(SCENARIOS / "thesis-5.1.yaml"),
            "--modes",
            "nominal,closed_loop",
            "--seeds",
            "3",
            "--jobs",
            "2",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    with (out / "campaign.csv").open() as fh:
        header = next(csv.reader(fh))
    assert tuple(header[:8]) == REQUIRED and tuple(header) == CAMPAIGN_COLUMNS
    rows = read_campaign(out / "campaign.csv")
    assert [(r["mode"], r["seed"]) for r in rows] == [
        (m, k) for m in ("nominal", "closed_loop") for k in (0, 1, 2)
    ]
    assert all(
        r["reached_target"] and r["violation_steps"] == 0 and r["error"] is None for r in rows
    )
    assert (out / "campaign.png").stat().st_size > 10_000
    assert "campaign thesis-5.1" in run.stderr  # the progress bar
    assert "nominal" in run.stdout and "closed_loop" in run.stdout


def test_a_bad_mode_list_is_rejected_before_anything_runs(tmp_path):
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "uav_mpc.cli",
            "campaign",
            str(SCENARIOS / "thesis-5.1.yaml"),
            "--modes",
            "minmax,robust",
            "--out",
            str(tmp_path / "x"),
        ],
        capture_output=True,
        text=True,
    )
    assert (
        run.returncode == 2
        and "expected one of nominal, closed_loop, minmax, got 'robust'" in run.stderr
    )
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_100_seeds_on_thesis_7_1_the_robust_planner_never_enters_a_range(scenario, capsys):
    s = scenario("thesis-7.1")
    robust_rows = run_campaign(
        s, ["minmax"], campaign_seeds(100), jobs=2, progress=False, minmax_method=FAST_MINMAX
    )
    # Reported beside it, on the first COMPARED_SEEDS of the same noise: the non-robust planner
    # (nominal flies closed_loop's path, tests/test_missions.py); `uav-mpc campaign` flies all 100.
    compared_rows = run_campaign(s, ["closed_loop"], campaign_seeds(COMPARED_SEEDS), jobs=2,
                                 progress=False)
    summary = mode_summary(robust_rows + compared_rows)
    with capsys.disabled():
        print(f"\nthesis-7.1 (minmax_method={FAST_MINMAX}):")
        for mode, m in summary.items():
            print(
                f"  {mode:<12} {m['runs']:>3} seeds, "
                f"violating runs {m['runs_with_violation']:>3}, "
                f"violation steps {m['violation_steps']:>4}, "
                f"min clearance {m['min_clearance_m']:.2f} m "
                f"(median {m['median_min_clearance_m']:.2f}), reached {m['reached_target']}, "
                f"relaxed {m['relaxed_steps']}, fallback {m['fallback_steps']}"
            )
    robust, compared = summary["minmax"], summary["closed_loop"]
    assert robust["runs"] == 100 and robust["failed_runs"] == 0
    assert robust["violation_steps"] == 0 and robust["min_clearance_m"] > -0.5
    assert compared["runs"] == COMPARED_SEEDS and compared["failed_runs"] == 0
