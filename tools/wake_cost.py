"""What a wake-up costs on this machine: the same small node's work back to back and after a pause.

Each sample builds a geometry_msgs/AccelStamped, publishes it (the stack's QoS, no subscriber)
and does two 6x6 numpy operations, then sleeps ``pause``; the median wall time per pause shows
how much slower work runs when its process has just woken (README, Performance):

    .venv/bin/python tools/wake_cost.py --samples 200
"""

import argparse
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=200, help="samples per pause")
    args = parser.parse_args()

    import rclpy
    from geometry_msgs.msg import AccelStamped

    from uav_mpc_ros import interfaces as ifc

    rclpy.init()
    node = rclpy.create_node("wake_cost")
    pub = node.create_publisher(AccelStamped, "wake_cost", ifc.STACK_QOS)
    a = np.random.default_rng(0).random((6, 6))

    def work() -> None:
        msg = AccelStamped()
        msg.accel.linear.x = 1.0
        pub.publish(msg)
        np.linalg.inv(a @ a + np.eye(6))

    try:
        for pause in (0.0, 0.0005, 0.002, 0.005, 0.02):
            wall = []
            for _ in range(args.samples):
                t = time.perf_counter()
                work()
                wall.append(1e6 * (time.perf_counter() - t))
                if pause:
                    time.sleep(pause)
            print(f"after a pause of {1e3 * pause:4.1f} ms: median {np.median(wall):5.0f} us, "
                  f"p90 {np.percentile(wall, 90):5.0f} us")
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
