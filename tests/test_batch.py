"""Campaigns on Dask distributed: a real LocalCluster of worker processes gives the same
campaign.csv rows as the serial run (solve times aside), and a worker SIGKILLed mid-campaign has
its tasks re-run elsewhere, so the campaign still completes with every row."""

import os
import signal
import subprocess
import sys

import pytest
from conftest import SCENARIOS
from distributed import Client, LocalCluster

from uav_mpc.batch import run_batch
from uav_mpc.campaign import run_campaign

MODES, SEEDS = ["nominal", "closed_loop"], [0, 1, 2, 3]


def without_timing(rows):
    return [{k: v for k, v in r.items() if not k.startswith("solve_ms")} for r in rows]


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    ) as c:
        yield c


@pytest.fixture(scope="module")
def serial(scenario):
    return run_campaign(scenario("thesis-6.2"), MODES, SEEDS, jobs=1, progress=False)


def test_a_campaign_on_an_existing_cluster_gives_the_rows_of_the_serial_run(
    scenario, cluster, serial
):
    rows = run_campaign(
        scenario("thesis-6.2"), MODES, SEEDS, progress=False, scheduler=cluster.scheduler_address
    )
    assert without_timing(rows) == without_timing(serial)
    assert all(r["error"] == "" and r["solve_ms_median"] > 0 for r in rows)


def test_a_worker_killed_mid_campaign_has_its_tasks_rerun_and_the_campaign_completes(
    scenario, cluster, serial
):
    with Client(cluster.scheduler_address) as client:
        before = client.run(os.getpid)  # worker address -> pid
        in_flight = []

        def kill_every_worker_after_the_first_row(row):
            if not in_flight:  # the runs the workers are flying now are lost with them
                in_flight.extend(k for keys in client.processing().values() for k in keys)
                for pid in before.values():
                    os.kill(pid, signal.SIGKILL)

        rows = run_campaign(
            scenario("thesis-6.2"),
            MODES,
            SEEDS,
            progress=False,
            scheduler=cluster.scheduler_address,
            on_row=kill_every_worker_after_the_first_row,
        )
        client.wait_for_workers(2, timeout=60)
        after = client.run(os.getpid)
    assert in_flight and not set(before.values()) & set(
        after.values()
    )  # runs lost; new worker processes
    assert without_timing(rows) == without_timing(
        serial
    )  # complete: every run re-flown, none failed
    assert all(r["error"] == "" for r in rows)


def test_the_order_of_the_rows_is_the_order_of_the_runs_whatever_finishes_first(scenario, cluster):
    s5, s62 = scenario("thesis-5.1"), scenario("thesis-6.2")
    runs = [
        (s62, "closed_loop", 1),
        (s5, "nominal", 2),
        (s62, "nominal", 0),
        (s5, "closed_loop", 0),
    ]
    rows = run_batch(runs, scheduler=cluster.scheduler_address, progress=False)
    assert [(r["scenario"], r["mode"], r["seed"]) for r in rows] == [
        (s.name, m, k) for s, m, k in runs
    ]


def test_the_commands_run_on_the_cluster_given_by_scheduler(cluster, tmp_path):
    for args in (
        ["campaign", str(SCENARIOS / "thesis-5.1.yaml"), "--seeds", "2"],
        ["stress", "--layouts", "1", "--max-time", "20"],
    ):
        out = tmp_path / args[0]
        cmd = [sys.executable, "-m", "uav_mpc.cli", *args, "--modes", "nominal", "--quiet"]
        cmd += ["--scheduler", cluster.scheduler_address, "--out", str(out)]
        run = subprocess.run(cmd, capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        rows = (out / f"{args[0]}.csv").read_text().splitlines()[1:]
        assert len(rows) == (2 if args[0] == "campaign" else 1)


@pytest.mark.parametrize("address, reason", [
    ("tcp://127.0.0.1:9", "Timed out trying to connect"),
    ("nonsense://x", "unknown address scheme"),
])
def test_a_scheduler_that_cannot_be_reached_is_a_clear_error(tmp_path, address, reason):
    cmd = [sys.executable, "-m", "uav_mpc.cli", "campaign", str(SCENARIOS / "thesis-5.1.yaml"),
           "--scheduler", address, "--out", str(tmp_path / "x")]
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "2s"}
    run = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert run.returncode == 2, run.stderr
    assert f"error: --scheduler: cannot reach a Dask scheduler at {address!r}" in run.stderr
    assert reason in run.stderr and "Traceback" not in run.stderr
