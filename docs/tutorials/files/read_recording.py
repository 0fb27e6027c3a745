"""Open a recording of `uav-mpc launch --record DIR` with rosbags (no ROS needed) and count it."""

import sys
from collections import Counter

from rosbags.rosbag2 import Reader

with Reader(sys.argv[1]) as bag:
    counts = Counter(connection.topic for connection, _, _ in bag.messages())
    print(f"{bag.message_count} messages, {bag.duration / 1e9:.2f} s of ROS time")
    for connection in sorted(bag.connections, key=lambda c: c.topic):
        print(f"  {connection.topic:30s} {connection.msgtype:46s} {counts[connection.topic]:5d}")
