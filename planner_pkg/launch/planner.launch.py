"""Estimator and planner.

    ros2 launch planner_pkg planner.launch.py [scenario:=FILE.yaml] [params_file:=FILE]

The planner's parameters come from ``params_file`` (default: config/planner.yaml, mode minmax).
A node that dies is started again, at most 3 times: both pick up from the latched topics.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from uav_mpc.scenarios import scenario_file


def generate_launch_description():
    scenario = str(scenario_file())
    params = PathJoinSubstitution([FindPackageShare("planner_pkg"), "config", "planner.yaml"])
    common = {
        "scenario": LaunchConfiguration("scenario"),
        "use_sim_time": LaunchConfiguration("use_sim_time"),
    }
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "scenario", default_value=scenario, description="mission scenario YAML file"
            ),
            DeclareLaunchArgument(
                "params_file", default_value=params, description="planner parameters"
            ),
            DeclareLaunchArgument(
                "use_sim_time", default_value="true", description="run on /clock"
            ),
            Node(
                package="planner_pkg",
                executable="estimator_node",
                name="estimator",
                parameters=[common],
                respawn=True,
                respawn_max_retries=3,
            ),
            Node(
                package="planner_pkg",
                executable="planner_node",
                name="planner",
                parameters=[LaunchConfiguration("params_file"), common],
                respawn=True,
                respawn_max_retries=3,
            ),
        ]
    )
