"""Start the four nodes of the stack, ask each for its parameters, print them as JSON, stop them.

``python node_parameters.py``: the nodes as ``ros2 run`` starts them, with no argument (the
simulator flies its default scenario; the other nodes take it from the simulator). For each
node, every parameter it declares (rclpy's own ``use_sim_time`` and
``start_type_description_service`` left out) with its type, value, description and read-only
flag, from the node's own parameter services: what ``ros2 param list`` / ``describe`` / ``get``
answer. Uses ``ROS_DOMAIN_ID`` from the environment (set one that nothing else uses).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import rclpy
from rcl_interfaces.msg import ParameterType
from rclpy.parameter_client import AsyncParameterClient

from uav_mpc_ros import interfaces as ifc

NODES = (("sim_pkg", "sim_node", "sim"), ("enemy_pkg", "enemy_node", "enemy"),
         ("planner_pkg", "estimator_node", "estimator"),
         ("planner_pkg", "planner_node", "planner"))
RCLPY_OWN = {"use_sim_time", "start_type_description_service"}
TYPES = {ParameterType.PARAMETER_BOOL: "bool", ParameterType.PARAMETER_INTEGER: "int",
         ParameterType.PARAMETER_DOUBLE: "double", ParameterType.PARAMETER_STRING: "string"}
TIMEOUT_S = 120.0


def _wait(node, future, what: str):
    deadline = time.monotonic() + TIMEOUT_S
    while not future.done():
        rclpy.spin_once(node, timeout_sec=0.1)
        if time.monotonic() > deadline:
            raise TimeoutError(what)
    return future.result()


def _value(p):
    return {ParameterType.PARAMETER_BOOL: p.bool_value,
            ParameterType.PARAMETER_INTEGER: p.integer_value,
            ParameterType.PARAMETER_DOUBLE: p.double_value,
            ParameterType.PARAMETER_STRING: p.string_value}.get(p.type)


def ask(node, name: str) -> list[dict]:
    client = AsyncParameterClient(node, name)
    deadline = time.monotonic() + TIMEOUT_S
    while not client.wait_for_services(timeout_sec=0.2):
        rclpy.spin_once(node, timeout_sec=0.1)
        if time.monotonic() > deadline:
            raise TimeoutError(f"/{name}'s parameter services")
    names = sorted(set(_wait(node, client.list_parameters(), name).result.names) - RCLPY_OWN)
    # the planner declares its scenario-dependent parameters once it has the scenario
    described = _wait(node, client.describe_parameters(names), name).descriptors
    values = _wait(node, client.get_parameters(names), name).values
    return [{"name": d.name, "type": TYPES.get(v.type, "?"), "value": _value(v),
             "description": d.description, "read_only": d.read_only}
            for d, v in zip(described, values)]


def main() -> int:
    procs = []
    try:
        for package, exe, _ in NODES:
            procs.append(subprocess.Popen(
                [str(ifc.package_prefix(package) / "lib" / package / exe)],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        rclpy.init()
        node = rclpy.create_node("docs_parameters")
        out = {}
        for _, _, name in NODES:
            params = ask(node, name)
            while name == "planner" and not any(p["name"] == "horizon" for p in params):
                rclpy.spin_once(node, timeout_sec=0.2)  # still waiting for the scenario
                params = ask(node, name)
            out[f"/{name}"] = params
        node.destroy_node()
        rclpy.shutdown()
        print(json.dumps(out, indent=1))
        return 0
    finally:
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGINT)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)


if __name__ == "__main__":
    sys.exit(main())
