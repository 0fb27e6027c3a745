<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypenamespace="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>planner_pkg</name>
  <version>0.1.0</version>
  <description>Kalman state estimator and robust MPC planner nodes (nominal, closed_loop, minmax from uav_mpc) with live mode switching through parameters.</description>
  <maintainer email="maintainers@users.noreply.uavmpc.example">uav-mpc maintainers</maintainer>
  <license>MIT</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>uav_mpc_ros</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>uav_mpc_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-threadpoolctl</exec_depend>
  <!-- Python: the uav_mpc core library (pip install the repository root); not a rosdep key. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
