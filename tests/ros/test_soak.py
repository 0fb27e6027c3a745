"""``uav-mpc soak --minutes 1``: missions under an intruder and a SIGKILL each, nothing left."""

import json
import subprocess

from uav_mpc.verdict import NO_SAFE_PATH

from .conftest import UAV_MPC

NODES = ("sim", "enemy", "estimator", "planner")


def test_a_one_minute_soak_flies_every_mission_to_its_end_and_leaves_no_process(ros_env, tmp_path):
    out = tmp_path / "soak"
    done = subprocess.run(
        [str(UAV_MPC), "soak", "--minutes", "1", "--mission-time", "15", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    report = json.loads((out / "soak.json").read_text())
    runs = report["runs"]
    assert report["missions"] == len(runs) >= 2
    assert all(
        r["exit_code"] == 0 and r["end_reason"] in ("max_time", "reached_target", NO_SAFE_PATH)
        for r in runs
    ), runs
    assert all(
        r["killed"] in ("planner", "estimator") for r in runs
    ), "one node restart per mission"
    assert all(r["intruder_rate_hz"] > 0 for r in runs), "one flood per mission"
    assert report["leaked_processes"] == 0
    assert set(NODES) <= set(report["peak_rss_mb"]) and all(
        v > 0 for v in report["peak_rss_mb"].values()
    )
    print(json.dumps({k: v for k, v in report.items() if k != "runs"}))
