"""ROS 2 tests: real nodes in separate processes over DDS (marker ``ros``)."""
