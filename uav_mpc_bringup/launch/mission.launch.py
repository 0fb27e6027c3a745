"""The whole stack on a ROS 2 Jazzy install: /sim, /enemy, /estimator and /planner.

    ros2 launch uav_mpc_bringup mission.launch.py [scenario:=FILE.yaml] [mode:=minmax] \
        [realtime:=true]

Lockstep on the simulator's /clock unless realtime:=true. Record with
``ros2 bag record -a -s mcap`` (transient-local topics: see the QoS in
uav_mpc_ros/interfaces.py). ``uav-mpc launch`` does the same with its own recorder and writes
the mission files. As there, a dead estimator or planner is started again (at most 3 times;
uav_mpc_bringup.launcher); the simulator flies on its safe command meanwhile.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

from uav_mpc.scenarios import scenario_file


def generate_launch_description():
    """The four nodes with the bring-up's config, the scenario, the mode and the time mode."""
    scenario, mode, realtime = (LaunchConfiguration(n) for n in ("scenario", "mode", "realtime"))
    lockstep = PythonExpression(["'", realtime, "'.lower() != 'true'"])
    config = PathJoinSubstitution([FindPackageShare("uav_mpc_bringup"), "config", "mission.yaml"])
    on_clock = {"scenario": scenario, "use_sim_time": lockstep}
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value=str(scenario_file()),
                              description="mission scenario YAML file"),
        DeclareLaunchArgument("mode", default_value="nominal",
                              description="planner: nominal | closed_loop | minmax"),
        DeclareLaunchArgument("realtime", default_value="false",
                              description="wall clock instead of lockstep"),
        Node(package="sim_pkg", executable="sim_node", name="sim",
             parameters=[config, {"scenario": scenario, "realtime": realtime}]),
        Node(package="enemy_pkg", executable="enemy_node", name="enemy",
             parameters=[config, on_clock]),
        Node(package="planner_pkg", executable="estimator_node", name="estimator",
             parameters=[config, on_clock], respawn=True, respawn_max_retries=3),
        Node(package="planner_pkg", executable="planner_node", name="planner",
             parameters=[config, {**on_clock, "mode": mode}], respawn=True,
             respawn_max_retries=3),
    ])
