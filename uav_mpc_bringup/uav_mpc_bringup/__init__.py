"""uav_mpc_bringup: the whole stack started, recorded and read back (see package.xml)."""
