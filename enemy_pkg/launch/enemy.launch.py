"""The enemy defence node alone.

    ros2 launch enemy_pkg enemy.launch.py [scenario:=FILE.yaml] [use_sim_time:=true]
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from uav_mpc.scenarios import scenario_file


def generate_launch_description():
    scenario = str(scenario_file())
    return LaunchDescription(
        [
            DeclareLaunchArgument(
                "scenario", default_value=scenario, description="mission scenario YAML file"
            ),
            DeclareLaunchArgument(
                "use_sim_time", default_value="true", description="run on /clock"
            ),
            Node(
                package="enemy_pkg",
                executable="enemy_node",
                name="enemy",
                parameters=[
                    {
                        "scenario": LaunchConfiguration("scenario"),
                        "use_sim_time": LaunchConfiguration("use_sim_time"),
                    }
                ],
            ),
        ]
    )
