<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypenamespace="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>sim_pkg</name>
  <version>0.1.0</version>
  <description>UAV mission simulator node: the uav_mpc plant, noise and mission clock, lockstep on /clock or real time.</description>
  <maintainer email="maintainers@users.noreply.uavmpc.example">uav-mpc maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>uav_mpc_ros</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>uav_mpc_msgs</exec_depend>
  <!-- Python: the uav_mpc core library (pip install the repository root); not a rosdep key. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
