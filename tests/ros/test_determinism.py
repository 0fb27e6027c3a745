"""Lockstep on /clock is deterministic: the same scenario, seed and mode give the same commands.

thesis-7.1 with its noise (process disturbance, seeded) cut to 4 s (20 steps), nominal planner:
two runs through the stack record identical commands, and the mission ends at max_time.
"""

import json

from uav_mpc_bringup.recording import decode, read
from uav_mpc_ros import interfaces as ifc

from .conftest import launch, short_scenario


def commands(path):
    _, messages = read(path)
    return [
        (ifc.stamp_ns(c.header.stamp), c.accel.linear.x, c.accel.linear.y)
        for c in decode(messages, ifc.COMMAND)
    ]


def test_two_runs_record_the_same_commands(ros_env, tmp_path):
    scenario = short_scenario(tmp_path, "thesis-7.1", 4.0)
    runs = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        rc, output = launch(str(scenario), "--mode", "nominal", "--record", str(out))
        assert rc == 0, output
        runs.append(out)
    first, second = (commands(out / "recording.mcap") for out in runs)
    assert len(first) == 20 and first == second
    assert len({(x, y) for _, x, y in first}) > 1  # the planner actually steered
    summary = json.loads((runs[0] / "summary.json").read_text())
    assert summary["end_reason"] == "max_time" and not summary["reached_target"]
