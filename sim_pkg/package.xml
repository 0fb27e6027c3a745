<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypenamespace="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sim_pkg</name>
  <version>0.1.0</version>
  <description>UAV mission simulator node (uav_mpc plant and noise, lockstep on /clock or real time), the stack's shared topic, QoS and parameter conventions, an MCAP recorder and the mission launcher.</description>
  <maintainer email="maintainers@users.noreply.uavmpc.example">uav-mpc maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>uav_mpc_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <!-- Python: the uav_mpc core library (pip install the repository root); not a rosdep key. -->
  <!-- The launcher and launch/mission.launch.py also start enemy_pkg and planner_pkg, which depend on this
       package; they are not listed here to keep the dependency graph acyclic. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
