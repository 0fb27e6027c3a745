"""The recorder node ``/recorder`` of ``ros2 launch uav_mpc_bringup mission.launch.py out:=DIR``.

    ros2 run uav_mpc_bringup recorder_node --ros-args -p scenario:=FILE.yaml -p out:=DIR \
        [-p mode:=minmax] [-p realtime:=true] [-p plant:=jsbsim -p aircraft:=J3Cub]

What ``uav-mpc launch`` does in its own process, as a node of a graph someone else started
(the launch file, or ``ros2 run`` by hand): record every stack topic into
``DIR/recording.mcap`` (uav_mpc_bringup.recorder), start the mission (``sim/start``: the
simulator is started with ``autostart`` false) once every stack topic is recorded, and at the
mission's end write the headless outputs from the recording (one UAV: trajectory.csv,
enemies.csv, summary.json, mission.png; a fleet: ``DIR/<id>/trajectory.csv``, enemies.csv,
summary.json with ``uavs``, ``min_separation_m``, ``arrival_spread_s``, ``all_reached``,
mission.png), then exit 0 (the launch file then shuts the graph down). The views of the
scenario's UAVs (uav_mpc_bringup.views: ``DIR/uav_mpc.rviz``, ``DIR/foxglove-layout.json``)
are written before the flight, to open while it flies. The recording and the outputs are
:func:`uav_mpc_bringup.launcher.record`'s and
:func:`~uav_mpc_bringup.launcher.write_mission_files`': the same code, the same files.

Never loses a recording: SIGINT or SIGTERM (a Ctrl-C, or launch shutting the graph down) ends
the recording where it is, closes the file and writes the outputs of what was recorded, and
the node exits 0; the open chunk is written every 0.25 s, so even a SIGKILL leaves the
recording readable up to then. Exits 1 when the graph did not come up or nothing was recorded,
2 when a parameter is wrong (the reason printed as ``error: ...``).
"""

from __future__ import annotations

import sys
from pathlib import Path

from uav_mpc.scenario import load_scenario, with_plant
from uav_mpc_ros.interfaces import fleet_refusal

from . import launcher, views

STARTUP_FAILURE = 2  # as uav_mpc_ros.spinning.run_node: a node that cannot start
PARAMETERS = {"scenario": "", "out": "", "mode": "", "realtime": False, "plant": "",
              "aircraft": ""}


def main(args: list[str] | None = None) -> int:
    """Record one mission and write its outputs; the exit status (module docstring)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    with launcher.Interrupted() as interrupted:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        node = rclpy.create_node("recorder")
        p = {k: node.declare_parameter(k, v).value for k, v in PARAMETERS.items()}
        try:
            if not p["scenario"] or not p["out"]:
                raise ValueError("parameters scenario and out: expected a scenario file and an "
                                 f"output directory, got {p['scenario']!r} and {p['out']!r}")
            given = load_scenario(p["scenario"])
            scenario = with_plant(given, p["plant"] or None, p["aircraft"] or None)
            if fleet_refusal(scenario, p["scenario"]):
                raise ValueError(fleet_refusal(scenario, p["scenario"]))
        except (OSError, ValueError) as exc:
            print(f"error: {node.get_fully_qualified_name()}: {exc}", file=sys.stderr,
                  flush=True)
            node.destroy_node()
            rclpy.try_shutdown()
            return STARTUP_FAILURE
        out = Path(p["out"])
        out.mkdir(parents=True, exist_ok=True)
        views.write_views(scenario, out, node.get_namespace())
        bag, foreign = out / "recording.mcap", {}
        mode = p["mode"] or scenario.planner.mode
        reason, code = launcher.record(node, scenario, mode, p["realtime"], bag, interrupted,
                                       foreign)
        if interrupted.signal is not None:
            code = 0  # stopped by a signal, its outputs written: a clean end, as every node's
        # inside the handlers: a second signal (launch's SIGTERM after its SIGINT) only notes
        return launcher.write_mission_files(scenario, bag, out, reason, code, foreign, None)


if __name__ == "__main__":
    sys.exit(main())
