"""Switch the planner's mode while a mission flies, as `ros2 param set /planner mode M` does.

Starts the four nodes as `ros2 run` does (their installed executables), the simulator waiting
for /sim/start; starts the mission; sets the planner's `mode` parameter through its parameter
service at two points of the flight; prints, from /planner/status, the step at which each mode
took over, and how the mission ended.
"""

import os
import signal
import subprocess
import time

import rclpy
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from std_srvs.srv import Trigger
from uav_mpc_msgs.msg import MissionStatus, PlannerStatus

from uav_mpc.scenarios import scenario_file
from uav_mpc_ros import interfaces as ifc

SWITCHES = {60: "closed_loop", 160: "minmax"}  # at (about) this step, switch to this mode


def start(package: str, exe: str, *args: str) -> subprocess.Popen:
    path = ifc.package_prefix(package) / "lib" / package / exe
    return subprocess.Popen([str(path), *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def spin_until(node, done, timeout: float = 120.0):
    deadline = time.monotonic() + timeout
    while not done():
        rclpy.spin_once(node, timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise TimeoutError
    return done()


nodes = [start("sim_pkg", "sim_node", "--ros-args", "-p",
               f"scenario:={scenario_file('thesis-7.1')}", "-p", "autostart:=false"),
         start("enemy_pkg", "enemy_node"), start("planner_pkg", "estimator_node"),
         start("planner_pkg", "planner_node")]
try:
    rclpy.init()
    node = rclpy.create_node("tutorial")
    statuses, ended = [], []
    node.create_subscription(PlannerStatus, ifc.PLANNER_STATUS, statuses.append, ifc.STACK_QOS)
    node.create_subscription(MissionStatus, ifc.MISSION,
                             lambda m: m.state != m.RUNNING and ended.append(m), ifc.STACK_QOS)
    planner = AsyncParameterClient(node, "planner")
    spin_until(node, lambda: planner.wait_for_services(timeout_sec=0.05))
    start_mission = node.create_client(Trigger, ifc.START)
    spin_until(node, lambda: start_mission.service_is_ready())
    answer = start_mission.call_async(Trigger.Request())
    spin_until(node, answer.done)
    print("ros2 service call /sim/start:", answer.result().message)
    for step, mode in SWITCHES.items():
        spin_until(node, lambda: statuses and statuses[-1].step >= step)
        result = planner.set_parameters([Parameter("mode", value=mode)])
        spin_until(node, result.done)
        print(f"step {statuses[-1].step}: ros2 param set /planner mode {mode}:",
              "successful" if result.result().results[0].successful else "refused")
    spin_until(node, lambda: ended)
    previous = None
    for s in statuses:
        if s.mode != previous:
            print(f"step {s.step:3d}: the planner flies {s.mode}")
            previous = s.mode
    states = {MissionStatus.REACHED_TARGET: "reached the target", MissionStatus.TIMEOUT: "timeout",
              MissionStatus.ABORTED: "aborted"}
    print(f"mission ended at t = {ended[0].time_s:.1f} s (step {ended[0].step}):",
          states.get(ended[0].state, ended[0].message))
    node.destroy_node()
    rclpy.shutdown()
finally:
    for p in nodes:
        os.killpg(p.pid, signal.SIGINT)
    for p in nodes:
        p.wait(timeout=20)
