"""A mission with no safe path ends ``no_safe_path`` through the stack as it does headless.

tests/data/ringed.yaml rings the target with six overlapping static ranges: no path reaches it
outside every range, so the route flees (every plan keeps out: no step is relaxed) and the
mission runs out of time. ``uav-mpc simulate`` and ``uav-mpc launch`` both report it with the
one rule of uav_mpc.verdict: the planner node says so in its diagnostics, the recording's
summary reads it back.
"""

import json
import subprocess
from pathlib import Path

from uav_mpc.verdict import NO_SAFE_PATH

from .conftest import UAV_MPC, launch

RINGED = Path(__file__).resolve().parents[1] / "data" / "ringed.yaml"


def test_a_ringed_target_ends_no_safe_path_through_launch_exactly_as_simulate(ros_env, tmp_path):
    headless, stack = tmp_path / "simulate", tmp_path / "launch"
    run = subprocess.run([str(UAV_MPC), "simulate", str(RINGED), "--out", str(headless),
                          "--no-plot"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    rc, output = launch(str(RINGED), "--record", str(stack))
    assert rc == 0, output
    alone, ros = (json.loads((d / "summary.json").read_text()) for d in (headless, stack))
    assert alone["end_reason"] == ros["end_reason"] == NO_SAFE_PATH
    assert not alone["reached_target"] and not ros["reached_target"]
    assert alone["violation_steps"] == ros["violation_steps"] == 0
    assert alone["relaxed_steps"] == ros["relaxed_steps"] == 0  # the route fled: no relaxed step
    assert alone["steps"] == ros["steps"]


