"""A JSBSim aircraft through the stack: ``uav-mpc launch ... --plant jsbsim`` flies like headless.

head-on-30 fitted to a J3Cub (its cruise airspeed, pursuers at half speed) with the minmax
planner, in a steady wind: the simulator node flies the JSBSim plant, every node plans with the
aircraft's envelope, /uav/odom carries the bank in its orientation and the altitude.
"""

import json
import math

import numpy as np
import pytest

from uav_mpc.outputs import read_csv
from uav_mpc.scenario import load_scenario
from uav_mpc.simulation import simulate
from uav_mpc_bringup.recording import decode, read
from uav_mpc_ros import interfaces as ifc

from .conftest import SCENARIOS, launch


@pytest.fixture(scope="module")
def run(module_ros_env, tmp_path_factory):
    out = tmp_path_factory.mktemp("head-on-30-j3cub")
    rc, output = launch(str(SCENARIOS / "head-on-30.yaml"), "--mode", "minmax", "--plant",
                        "jsbsim", "--aircraft", "J3Cub", "--fit-aircraft", "--wind", "5,200",
                        "--record", str(out))
    assert rc == 0, output
    return out


def test_the_aircraft_reaches_the_target_through_the_stack_without_violation(run):
    summary = json.loads((run / "summary.json").read_text())
    assert summary["plant"] == "jsbsim:J3Cub"
    assert summary["reached_target"] and summary["violation_steps"] == 0
    assert summary["tracking_error_p99_mps2"] <= summary["disturbance_bound_mps2"]
    assert summary["safe_command_steps"] == 0


def test_the_stack_flies_the_file_it_wrote_as_headless_does(run):
    # the options became run/scenario.yaml, the file /sim flew: headless flies it alike
    headless = simulate(load_scenario(run / "scenario.yaml"), mode="minmax")
    stack = np.array([[r["x"], r["y"]] for r in read_csv(run / "trajectory.csv")])
    alone = np.array([[r["x"], r["y"]] for r in headless.trajectory])
    n = min(len(stack), len(alone))
    assert np.hypot(*(stack[:n] - alone[:n]).T).max() <= 5.0


def test_odometry_carries_the_bank_and_the_altitude(run):
    _, messages = read(run / "recording.mcap")
    odom = decode(messages, ifc.ODOM)
    rows = read_csv(run / "trajectory.csv")
    roll = [math.degrees(ifc.quaternion_roll(m.pose.pose.orientation)) for m in odom]
    assert max(abs(r) for r in roll) > 10.0  # it turned by banking, and RViz shows it
    assert all(abs(m.pose.pose.position.z - 914.4) < 100.0 for m in odom)
    assert {"roll_deg", "airspeed_mps", "altitude_m"} <= set(rows[0])
    assert min(float(r["airspeed_mps"]) for r in rows) > 20.0
