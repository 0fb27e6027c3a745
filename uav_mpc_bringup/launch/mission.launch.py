"""The whole stack on a ROS 2 Jazzy install: /sim, /enemy, /estimator and /planner.

    ros2 launch uav_mpc_bringup mission.launch.py [scenario:=FILE.yaml] [mode:=minmax] \
        [realtime:=true] [exit_at_end:=false] [namespace:=uav1] [out:=DIR]

The scenario goes to /sim alone; the other nodes take it from its latched sim/scenario
(uav_mpc_ros.mission_scenario). Lockstep on the simulator's /clock unless realtime:=true.
``out:=DIR`` also starts ``/recorder`` (uav_mpc_bringup.recorder_node, the recorder and the
outputs of ``uav-mpc launch``): it records every topic into DIR/recording.mcap, starts the
mission once it records them all (the simulator then waits for it: autostart false), writes the
views of the scenario's UAVs (DIR/uav_mpc.rviz, DIR/foxglove-layout.json) before and the
headless outputs (trajectory.csv or a fleet's DIR/<id>/trajectory.csv, enemies.csv,
summary.json, mission.png) after the flight, and exits; the launch ends with it (with
exit_at_end; the simulator stays up for it). A Ctrl-C writes the outputs of what was recorded.
Without ``out`` nothing is written: record with ``ros2 bag record -a -s mcap`` (transient-local
topics: see the QoS in uav_mpc_ros/interfaces.py).

``namespace:=uav1`` pushes every node into /uav1 (as does including this file under
PushRosNamespace): its topics are /uav1/uav/odom, ..., its clock /uav1/clock (each node remaps
/clock to its namespace's ``clock``: uav_mpc_ros.interfaces.CLOCK_REMAP), so stacks in different
namespaces fly side by side in one ROS domain; /diagnostics stays global.

A fleet file (``uavs:``) starts one /sim and one /enemy for the world and, per UAV, an
estimator and a planner in ``<id>`` (under the namespace, if any) on the world's clock, scenario
and enemy picture (uav_mpc_ros.interfaces.fleet_remappings), as ``uav-mpc launch`` does.

Ends: when the mission ends the simulator exits (exit_at_end, default true) and launch shuts
everything down. A node that cannot start (a bad parameter, a conflicting scenario: exit code 2,
the reason printed above) shuts the whole launch down with a non-zero status, without
respawning it; so does a simulator or enemy node that dies. A dead estimator or planner is
started again (at most MAX_RESTARTS times: the node graph and its restart policy are
uav_mpc_ros.stack's, as for uav_mpc_bringup.launcher); the simulator flies on its safe command
meanwhile.
"""

from pathlib import Path

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    GroupAction,
    LogInfo,
    OpaqueFunction,
    RegisterEventHandler,
    Shutdown,
)
from launch.event_handlers import OnProcessExit
from launch.logging import launch_config
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node, PushRosNamespace
from launch_ros.substitutions import FindPackageShare

from uav_mpc.scenario import load_scenario
from uav_mpc.scenarios import scenario_file
from uav_mpc_ros.interfaces import (
    CLOCK_REMAP,
    UAV_NODES,
    fleet_remappings,
    resolve,
    stack_profile_env,
)
from uav_mpc_ros.stack import ESSENTIAL, MAX_RESTARTS, NODES, RESTART_DELAY_S

STARTUP_FAILURE = 2  # uav_mpc_ros.spinning.run_node's exit status for a node that cannot start
#: Seconds launch waits after its SIGINT before it sends the recorder SIGTERM (its default is 5):
#: time to close the recording and write the outputs (mission.png) on a loaded machine.
RECORDER_STOP_S = "60"


def on_exit(name: str):
    """What launch does when /name exits: shut down at the end, fail on a start-up error."""

    def handle(event, context):
        code = event.returncode
        if context.is_shutdown:
            return None
        if code == 0:  # the simulator at the mission's end; a node stopped by a signal of its own
            why = {"sim": "the mission ended", "recorder": "the outputs are written"}.get(
                name, f"/{name} was stopped")
            if name == "recorder" and not _true(context.launch_configurations["exit_at_end"]):
                return [LogInfo(msg=why)]
            return [LogInfo(msg=f"{why}: shutting down"), Shutdown(reason=why)]
        if code == STARTUP_FAILURE:
            # An exception here ends `ros2 launch` with status 1 and stops every node.
            raise RuntimeError(f"/{name} could not start (exit code 2, its error is above)")
        if name in ESSENTIAL or name == "recorder":
            raise RuntimeError(f"/{name} exited with code {code}: the mission cannot go on")
        return None  # the estimator and planner are respawned

    return handle


def _true(text: str) -> bool:
    return text.strip().lower() == "true"


def stack(context):
    """The nodes of the scenario's stack with the bring-up's config, the mode and the time mode,
    and what happens when each exits; a fleet's UAVs' estimators and planners in ``<id>``."""
    scenario, mode, realtime, exit_at_end, plant, aircraft = (
        LaunchConfiguration(n) for n in ("scenario", "mode", "realtime", "exit_at_end", "plant",
                                         "aircraft"))
    # the world's names: under this file's namespace, itself under any PushRosNamespace around it
    outer = context.launch_configurations.get("ros_namespace", "")
    namespace = f"{outer}/{context.launch_configurations['namespace']}".strip("/") or "/"
    s = load_scenario(context.launch_configurations["scenario"])
    uavs = [u.id for u in s.members] if s.is_fleet else []
    lockstep = PythonExpression(["'", realtime, "'.lower() != 'true'"])
    config = PathJoinSubstitution([FindPackageShare("uav_mpc_bringup"), "config", "mission.yaml"])
    # on /clock in lockstep: the nodes that say so (uav_mpc_ros.stack.NODES); the scenario goes
    # to /sim alone
    clock = {n.name: {"use_sim_time": lockstep} if n.on_clock else {} for n in NODES}
    world = {f"source_{r}": resolve(r, namespace) for r in ("sim", "enemy")} if uavs else {}
    out = context.launch_configurations["out"]
    recorded = {"autostart": False, "exit_at_end": False} if out else {}  # /recorder's call
    restart = {"respawn": True, "respawn_max_retries": MAX_RESTARTS,
               "respawn_delay": RESTART_DELAY_S}
    # the Fast DDS profile of the time mode, a lockstep one in this launch's log directory
    profile = stack_profile_env(Path(launch_config.log_dir),
                                _true(context.launch_configurations["realtime"]))
    params = {
        "sim": {"scenario": scenario, "realtime": realtime, "exit_at_end": exit_at_end,
                "plant": plant, "aircraft": aircraft, **recorded},
        "enemy": clock["enemy"],
        "estimator": {**clock["estimator"],
                      **{k: v for k, v in world.items() if k == "source_sim"}},
        "planner": {**clock["planner"], **world, "mode": mode},
    }
    nodes = {}
    for n in NODES:
        for uav in (uavs if uavs and n.name in UAV_NODES else [None]):
            nodes[n.name if uav is None else f"{uav}/{n.name}"] = Node(
                package=n.package, executable=n.executable, name=n.name, namespace=uav,
                parameters=[config, params[n.name]],
                remappings=[CLOCK_REMAP] if uav is None else fleet_remappings(namespace),
                additional_env=profile, **(restart if n.restartable else {}))
    if out:
        nodes["recorder"] = Node(
            package="uav_mpc_bringup", executable="recorder_node", name="recorder",
            parameters=[{"scenario": scenario, "out": str(Path(out).resolve()), "mode": mode,
                         "realtime": realtime,
                         "plant": plant, "aircraft": aircraft}],
            remappings=[CLOCK_REMAP], sigterm_timeout=RECORDER_STOP_S, additional_env=profile)
    return [
        GroupAction([PushRosNamespace(LaunchConfiguration("namespace")), *nodes.values()]),
        *(RegisterEventHandler(OnProcessExit(target_action=node, on_exit=on_exit(name)))
          for name, node in nodes.items()),
    ]


def generate_launch_description():
    """The launch arguments, then the scenario's stack (:func:`stack`)."""
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value=str(scenario_file()),
                              description="mission scenario YAML file"),
        DeclareLaunchArgument("mode", default_value="nominal",
                              description="planner: nominal | closed_loop | minmax"),
        DeclareLaunchArgument("realtime", default_value="false",
                              description="wall clock instead of lockstep"),
        DeclareLaunchArgument("exit_at_end", default_value="true",
                              description="shut the launch down when the mission ends"),
        DeclareLaunchArgument("plant", default_value="",
                              description="the true aircraft: unicycle | jsbsim (default: the "
                                          "scenario's plant.model)"),
        DeclareLaunchArgument("aircraft", default_value="",
                              description="the JSBSim aircraft, e.g. J3Cub (default: the "
                                          "scenario's plant.aircraft)"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="ROS namespace of the whole stack (default: none)"),
        DeclareLaunchArgument("out", default_value="",
                              description="record into DIR and write the mission's outputs "
                                          "there, as uav-mpc launch --record DIR (default: none)"),
        OpaqueFunction(function=stack),
    ])
