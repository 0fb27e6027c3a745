"""Two namespaced missions side by side in one ROS domain, each with its own complete recording.

``uav-mpc launch --namespace uav1`` and ``--namespace uav2`` on the same ROS_DOMAIN_ID: the
stacks' topics are relative, so each lives under its namespace; each lockstep simulator has its
own clock (``/uavN/clock``), so neither waits for the other's steps.
"""

import json

from uav_mpc.scenario import load_scenario
from uav_mpc.simulation import simulate
from uav_mpc_bringup.recording import read
from uav_mpc_ros import interfaces as ifc

from .conftest import SCENARIOS, Launch, descendants

SCENARIO = SCENARIOS / "head-on-30.yaml"


def test_two_namespaced_missions_fly_at_once_each_recording_only_its_own(ros_env, tmp_path):
    runs = {ns: Launch(str(SCENARIO), "--mode", "nominal", "--namespace", ns,
                       "--record", str(tmp_path / ns)) for ns in ("uav1", "uav2")}
    try:
        codes = {ns: run.wait(240) for ns, run in runs.items()}
    finally:
        for run in runs.values():
            if run.popen.poll() is None or descendants(run.popen.pid):
                run.kill()
    assert codes == {"uav1": 0, "uav2": 0}, {ns: run.output for ns, run in runs.items()}
    alone = simulate(load_scenario(SCENARIO), mode="nominal")
    for ns, other in (("uav1", "uav2"), ("uav2", "uav1")):
        summary = json.loads((tmp_path / ns / "summary.json").read_text())
        assert summary["reached_target"] and summary["steps"] == len(alone.trajectory), summary
        meta, messages = read(tmp_path / ns / "recording.mcap")
        topics = {t for t, _, _, _ in messages}
        assert {ifc.resolve(t, f"/{ns}") for t in ifc.TOPICS} <= topics
        assert not [t for t in topics if t.startswith(f"/{other}/")], topics
        assert meta["namespace"] == f"/{ns}"
