<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The Fast DDS profile every uav-mpc process loads (uav_mpc_ros.interfaces.use_dds_profile),
  unless FASTRTPS_DEFAULT_PROFILES_FILE already names another one.

  A reliable reader that loses a sample (its transport queue overflowed: a flood from another
  participant on a loaded machine) gets it again only when the writer next announces what it
  holds (heartbeat), and holds back every later sample of that writer until then. Fast DDS's
  default heartbeat period is 3 s: under a flood of 3 kHz on every stack topic, the estimator or
  the planner went silent for 1.5-3.3 s (3-11 of 30 steps flown on the safe command). With 50 ms
  a lost sample is repaired within a fraction of the sample period (0 of 30, 3 runs).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="uav_mpc_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>1000000</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="uav_mpc_reader" is_default_profile="true">
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>1000000</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>
</profiles>
