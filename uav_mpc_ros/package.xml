<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypenamespace="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>uav_mpc_ros</name>
  <version>0.1.0</version>
  <description>The contract of the uav-mpc stack, shared by every node package: topic names and types, QoS, time stamps, parameter helpers, the default scenario and run_node.</description>
  <maintainer email="maintainers@users.noreply.uavmpc.example">uav-mpc maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- Python: the uav_mpc core library (pip install the repository root); not a rosdep key. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
