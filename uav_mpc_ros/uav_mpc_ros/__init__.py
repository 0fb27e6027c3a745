"""uav_mpc_ros: the contract every node of the stack shares (see package.xml)."""
