"""The whole stack on a ROS 2 Jazzy install: /sim, /enemy, /estimator and /planner.

    ros2 launch sim_pkg mission.launch.py [scenario:=FILE.yaml] [mode:=minmax] [realtime:=true]
        [exit_at_end:=false]

The scenario goes to /sim alone; the other nodes take it from its latched sim/scenario. Lockstep
on the simulator's /clock unless realtime:=true. Record with ``ros2 bag record -a -s mcap``
(transient-local topics: see the QoS in sim_pkg/interfaces.py). ``uav-mpc launch`` does the same
with its own recorder and writes the mission files.

Ends: when the mission ends the simulator exits (exit_at_end, default true) and launch shuts
everything down. A node that cannot start (a bad parameter, a conflicting scenario: exit code 2,
the reason printed above) shuts the whole launch down with a non-zero status, without respawning
it; so does a simulator or enemy node that dies. A dead estimator or planner is started again
(at most 3 times, as in sim_pkg.launcher); the simulator flies on its safe command meanwhile.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, LogInfo, RegisterEventHandler, Shutdown
from launch.event_handlers import OnProcessExit
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

STARTUP_FAILURE = 2  # interfaces.run_node's exit status for a node that cannot start
ESSENTIAL = ("sim", "enemy")  # their state cannot be rebuilt from the topics


def on_exit(name: str):
    """What launch does when /name exits: shut down at the end, fail on a start-up error."""

    def handle(event, context):
        code = event.returncode
        if context.is_shutdown:
            return None
        if (
            code == 0
        ):  # the simulator at the mission's end; any node on a SIGINT or SIGTERM of its own
            why = "the mission ended" if name == "sim" else f"/{name} was stopped"
            return [LogInfo(msg=f"{why}: shutting down"), Shutdown(reason=why)]
        if code == STARTUP_FAILURE:
            # An exception here ends `ros2 launch` with status 1 and stops every node.
            raise RuntimeError(
                f"/{name} could not start (exit code 2, its error is above): shutting down"
            )
        if name in ESSENTIAL:
            raise RuntimeError(f"/{name} exited with code {code}: the mission cannot go on")
        return None  # the estimator and planner are respawned

    return handle


def generate_launch_description():
    share = FindPackageShare("sim_pkg")
    scenario, mode, realtime, exit_at_end = (
        LaunchConfiguration(n) for n in ("scenario", "mode", "realtime", "exit_at_end")
    )
    lockstep = PythonExpression(["'", realtime, "'.lower() != 'true'"])
    config = PathJoinSubstitution([share, "config", "mission.yaml"])
    on_clock = {"use_sim_time": lockstep}
    restart = {"respawn": True, "respawn_max_retries": 3, "respawn_delay": 1.0}
    nodes = [
        Node(
            package="sim_pkg",
            executable="sim_node",
            name="sim",
            parameters=[
                config,
                {"scenario": scenario, "realtime": realtime, "exit_at_end": exit_at_end},
            ],
        ),
        Node(
            package="enemy_pkg",
            executable="enemy_node",
            name="enemy",
            parameters=[config, on_clock],
        ),
        Node(
            package="planner_pkg",
            executable="estimator_node",
            name="estimator",
            parameters=[config, on_clock],
            **restart,
        ),
        Node(
            package="planner_pkg",
            executable="planner_node",
            name="planner",
            parameters=[config, {**on_clock, "mode": mode}],
            **restart,
        ),
    ]
    names = ("sim", "enemy", "estimator", "planner")
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "scenario",
                default_value=PathJoinSubstitution([share, "scenarios", "thesis-7.1.yaml"]),
                description="mission scenario YAML file",
            ),
            DeclareLaunchArgument(
                "mode",
                default_value="nominal",
                description="planner: nominal | closed_loop | minmax",
            ),
            DeclareLaunchArgument(
                "realtime", default_value="false", description="wall clock instead of lockstep"
            ),
            DeclareLaunchArgument(
                "exit_at_end",
                default_value="true",
                description="shut the launch down when the mission ends",
            ),
            *nodes,
            *(
                RegisterEventHandler(OnProcessExit(target_action=node, on_exit=on_exit(name)))
                for node, name in zip(nodes, names)
            ),
        ]
    )
