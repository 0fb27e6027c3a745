"""Sub-commands of ``uav-mpc`` (one module each, see :mod:`uav_mpc.cli`)."""
