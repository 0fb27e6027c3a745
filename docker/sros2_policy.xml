<?xml version="1.0" encoding="UTF-8"?>
<!-- SROS2 access policy of the uav-mpc stack: who may publish and subscribe what.
     `ros2 security generate_artifacts -k KEYSTORE -p docker/sros2_policy.xml` (docker/sros2.sh)
     makes one enclave per node with these permissions, signed by the keystore's permissions CA.
     Everything not granted is denied: only /uav_mpc/planner may write /uav/accel_cmd, only
     /uav_mpc/sim the state, fixes and /mission/status, only /uav_mpc/enemy /enemies. -->
<policy version="0.2.0">
  <enclaves>
    <enclave path="/uav_mpc/sim">
      <profiles>
        <profile ns="/" node="sim">
          <topics publish="ALLOW">
            <topic>clock</topic><topic>uav/odom</topic><topic>uav/position</topic>
            <topic>uav/accel_applied</topic><topic>sim/disturbance</topic><topic>mission/status</topic>
            <topic>diagnostics</topic><topic>rosout</topic>
          </topics>
          <topics subscribe="ALLOW"><topic>uav/accel_cmd</topic></topics>
          <topics publish="ALLOW" subscribe="ALLOW"><topic>parameter_events</topic></topics>
          <services reply="ALLOW">
            <service>~/start</service>
            <service>~/describe_parameters</service><service>~/get_parameter_types</service>
            <service>~/get_parameters</service><service>~/list_parameters</service>
            <service>~/set_parameters</service><service>~/set_parameters_atomically</service>
            <service>~/get_type_description</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/uav_mpc/enemy">
      <profiles>
        <profile ns="/" node="enemy">
          <topics publish="ALLOW">
            <topic>enemies</topic><topic>enemies/markers</topic><topic>diagnostics</topic>
            <topic>rosout</topic>
          </topics>
          <topics subscribe="ALLOW"><topic>uav/odom</topic><topic>clock</topic></topics>
          <topics publish="ALLOW" subscribe="ALLOW"><topic>parameter_events</topic></topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service><service>~/get_parameter_types</service>
            <service>~/get_parameters</service><service>~/list_parameters</service>
            <service>~/set_parameters</service><service>~/set_parameters_atomically</service>
            <service>~/get_type_description</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/uav_mpc/estimator">
      <profiles>
        <profile ns="/" node="estimator">
          <topics publish="ALLOW">
            <topic>uav/estimate</topic><topic>diagnostics</topic><topic>rosout</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>mission/status</topic><topic>uav/position</topic><topic>uav/accel_applied</topic>
            <topic>clock</topic>
          </topics>
          <topics publish="ALLOW" subscribe="ALLOW"><topic>parameter_events</topic></topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service><service>~/get_parameter_types</service>
            <service>~/get_parameters</service><service>~/list_parameters</service>
            <service>~/set_parameters</service><service>~/set_parameters_atomically</service>
            <service>~/get_type_description</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/uav_mpc/planner">
      <profiles>
        <profile ns="/" node="planner">
          <topics publish="ALLOW">
            <topic>uav/accel_cmd</topic><topic>planner/status</topic><topic>planner/path</topic>
            <topic>planner/markers</topic><topic>diagnostics</topic><topic>rosout</topic>
          </topics>
          <topics subscribe="ALLOW">
            <topic>uav/estimate</topic><topic>enemies</topic><topic>mission/status</topic>
            <topic>uav/accel_applied</topic><topic>clock</topic>
          </topics>
          <topics publish="ALLOW" subscribe="ALLOW"><topic>parameter_events</topic></topics>
          <services reply="ALLOW">
            <service>~/describe_parameters</service><service>~/get_parameter_types</service>
            <service>~/get_parameters</service><service>~/list_parameters</service>
            <service>~/set_parameters</service><service>~/set_parameters_atomically</service>
            <service>~/get_type_description</service>
          </services>
        </profile>
      </profiles>
    </enclave>
    <enclave path="/uav_mpc/recorder">
      <profiles>
        <profile ns="/" node="recorder">
          <topics subscribe="ALLOW"><topic>*</topic></topics>
          <topics publish="ALLOW"><topic>rosout</topic><topic>parameter_events</topic></topics>
          <services request="ALLOW"><service>sim/start</service></services>
          <services reply="ALLOW">
            <service>~/describe_parameters</service><service>~/get_parameter_types</service>
            <service>~/get_parameters</service><service>~/list_parameters</service>
            <service>~/set_parameters</service><service>~/set_parameters_atomically</service>
            <service>~/get_type_description</service>
          </services>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>
