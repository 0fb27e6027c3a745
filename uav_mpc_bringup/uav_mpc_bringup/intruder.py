"""An intruder on the stack's ROS domain, for the tests and ``uav-mpc soak``.

    python -m uav_mpc_bringup.intruder ATTACK [--rate HZ] [--duration S] [--name NODE]
                                              [--join-at-step K] [--platforms N]

It follows the mission on ``/mission/status`` (as anyone on the domain can) and publishes, with
the stack's QoS, for the step being flown:

- ``commands``: the acceleration limit (+a_max, +a_max) stamped t_k on /uav/accel_cmd;
- ``enemies``: an EnemyArray stamped t_k of ``--platforms`` junk platforms around the UAV;
- ``status``: /mission/status saying REACHED_TARGET at t_k (and junk RUNNING steps ahead);
- ``fixes``: position fixes 1 km off, stamped t_k and t_{k+1}, on /uav/position;
- ``junk``: all of the above and junk estimates, round robin, on every stack topic it can type.

at ``--rate`` messages per second (as fast as it can if that is more than it manages), for
``--duration`` seconds of wall time (default: until SIGINT/SIGTERM). ``--name planner`` poses as
the planner (the node name is not authenticated without SROS2); ``--join-at-step K`` creates the
publishing node only when the simulator announces step K (it listens as node ``intruder``), so
that it joins a mission in flight. On exit it prints one JSON line, its last:
{"attack", "published", "seconds", "rate_hz"}.

SIGINT and SIGTERM only set a flag that the loop reads (rclpy's own handlers are not installed):
rclpy's handler shuts the context down from another thread, and a loop that enters spin_once
just then fails with RCLError ("the given context is not valid"), its traceback printed after
the report.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
import time

import numpy as np

from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.stack import ATTACKS


def _messages(
    attack: str, k: int, stamp: int, dt: float, accel_max: float, uav: np.ndarray, platforms: int
):
    """(topic, message) pairs the attack publishes for step k at stamp t_k."""
    from geometry_msgs.msg import AccelStamped, Point, PointStamped, Vector3
    from nav_msgs.msg import Odometry
    from uav_mpc_msgs.msg import EnemyArray, EnemyState, MissionStatus

    h = ifc.header(stamp)
    out = []
    if attack in ("commands", "junk"):
        cmd = AccelStamped(header=h)
        cmd.accel.linear.x = cmd.accel.linear.y = float(accel_max)
        out.append((ifc.COMMAND, cmd))
    if attack in ("enemies", "junk"):
        rng = np.random.default_rng(k)
        pos = uav + rng.uniform(-500, 500, (platforms, 2))
        out.append(
            (
                ifc.ENEMIES,
                EnemyArray(
                    header=h,
                    enemies=[
                        EnemyState(
                            id=f"junk{i}",
                            position=Point(x=float(p[0]), y=float(p[1])),
                            velocity=Vector3(),
                            range=100.0,
                            buffer=0.0,
                            layer=1,
                        )
                        for i, p in enumerate(pos)
                    ],
                ),
            )
        )
    if attack in ("status", "junk"):
        out.append(
            (
                ifc.MISSION,
                MissionStatus(
                    header=h,
                    state=MissionStatus.REACHED_TARGET,
                    time_s=k * dt,
                    step=k,
                    message="reached_target",
                ),
            )
        )
        ahead = stamp + ifc.step_ns(1, dt)
        out.append(
            (
                ifc.MISSION,
                MissionStatus(
                    header=ifc.header(ahead),
                    state=MissionStatus.RUNNING,
                    time_s=(k + 1) * dt,
                    step=k + 1,
                ),
            )
        )
    if attack in ("fixes", "junk"):
        for s in (stamp, stamp + ifc.step_ns(1, dt)):
            out.append(
                (
                    ifc.POSITION,
                    PointStamped(
                        header=ifc.header(s),
                        point=Point(x=float(uav[0]) + 1000.0, y=float(uav[1])),
                    ),
                )
            )
    if attack == "junk":
        est = Odometry(header=h, child_frame_id=ifc.FRAME)
        est.pose.pose.position.x, est.pose.pose.position.y = float(uav[0]) + 1000.0, float(uav[1])
        out.append((ifc.ESTIMATE, est))
    return out


def main(argv: list[str] | None = None) -> int:
    import rclpy
    from geometry_msgs.msg import AccelStamped, PointStamped
    from nav_msgs.msg import Odometry
    from rclpy.signals import SignalHandlerOptions
    from uav_mpc_msgs.msg import EnemyArray, MissionStatus

    from uav_mpc.scenario import load_scenario

    parser = argparse.ArgumentParser(
        prog="python -m uav_mpc_bringup.intruder", description=__doc__.splitlines()[0]
    )
    parser.add_argument("attack", choices=ATTACKS)
    parser.add_argument(
        "--scenario", default=ifc.default_scenario(), help="for dt and the acceleration limit"
    )
    parser.add_argument("--rate", type=float, default=100.0, help="messages per second (wall)")
    parser.add_argument("--duration", type=float, default=math.inf, help="seconds (wall)")
    parser.add_argument(
        "--name", default="intruder", help="node name (planner: pose as the planner)"
    )
    parser.add_argument("--platforms", type=int, default=100, help="platforms per junk EnemyArray")
    parser.add_argument(
        "--join-at-step", type=int, default=0, help="create the publishing node at this step"
    )
    args = parser.parse_args(argv)
    s = load_scenario(args.scenario)
    stopping = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stopping.set())
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("intruder")
    from uav_mpc_ros.guarded import GuardedSubscription

    def publishers() -> dict:
        n = node if args.name == "intruder" else rclpy.create_node(args.name)
        return {
            topic: n.create_publisher(cls, topic, ifc.STACK_QOS)
            for topic, cls in (
                (ifc.COMMAND, AccelStamped),
                (ifc.ENEMIES, EnemyArray),
                (ifc.MISSION, MissionStatus),
                (ifc.POSITION, PointStamped),
                (ifc.ESTIMATE, Odometry),
            )
        }

    step: list[MissionStatus] = (
        []
    )  # the simulator's, not our own (the status attack publishes some)
    uav = s.uav.position.copy()

    def on_odom(m, info) -> None:
        uav[:] = m.pose.pose.position.x, m.pose.pose.position.y

    GuardedSubscription(
        node,
        MissionStatus,
        ifc.MISSION,
        ifc.STACK_QOS,
        lambda m, info: step.append(m) if m.state == MissionStatus.RUNNING else None,
        ("sim",),
    )
    GuardedSubscription(node, Odometry, ifc.ODOM, ifc.STACK_QOS, on_odom, ("sim",))
    published, start = 0, time.monotonic()
    batch: list = []
    current = None
    pubs = None
    try:
        while not stopping.is_set() and time.monotonic() - start < args.duration:
            rclpy.spin_once(node, timeout_sec=0.0)
            if step and (current is None or step[-1].header.stamp != current.header.stamp):
                current = max(step, key=lambda m: m.step)
                del step[:-1]
                batch = _messages(
                    args.attack,
                    current.step,
                    ifc.stamp_ns(current.header.stamp),
                    s.planner.dt,
                    s.uav.accel_max,
                    uav,
                    args.platforms,
                )
            if not batch or current.step < args.join_at_step:
                time.sleep(0.001)
                continue
            if pubs is None:
                pubs, start, published = publishers(), time.monotonic(), 0
            due = start + published / args.rate
            wait = due - time.monotonic()
            if wait > 0:
                time.sleep(min(0.01, wait))
                continue
            topic, msg = batch[published % len(batch)]
            pubs[topic].publish(msg)
            published += 1
    finally:
        seconds = time.monotonic() - start
        node.destroy_node()
        rclpy.try_shutdown()
        print(
            json.dumps(
                {
                    "attack": args.attack,
                    "published": published,
                    "seconds": round(seconds, 3),
                    "rate_hz": round(published / seconds, 1) if seconds > 0 else 0.0,
                }
            ),
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
