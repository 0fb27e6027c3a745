<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypenamespace="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_mpc_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the uav-mpc stack: the mission launch file and its config, the launcher behind `uav-mpc launch`, the MCAP recorder and the recording reader.</description>
  <maintainer email="maintainers@users.noreply.uavmpc.example">uav-mpc maintainers</maintainer>
  <license>MIT</license>

  <!-- The packages it starts. -->
  <exec_depend>sim_pkg</exec_depend>
  <exec_depend>enemy_pkg</exec_depend>
  <exec_depend>planner_pkg</exec_depend>
  <exec_depend>uav_mpc_ros</exec_depend>
  <exec_depend>uav_mpc_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- Python: the uav_mpc core library (pip install the repository root), mcap,
       mcap-ros2-support and rosbags (pip); not rosdep keys. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
