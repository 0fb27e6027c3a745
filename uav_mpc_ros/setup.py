"""uav_mpc_ros: the stack's contract (topics, QoS, parameters) and how its nodes run.

``pip install ./uav_mpc_ros`` (or colcon).

Installs the ament index marker and share/uav_mpc_ros/package.xml, so ``ros2 pkg`` and colcon
see it; it has no executables.
"""

from setuptools import setup

PKG = "uav_mpc_ros"
setup(
    name=PKG,
    version="0.1.0",
    license="MIT",
    packages=[PKG],
    description="The uav-mpc stack's contract: topic names, QoS, time stamps, parameters; "
                "how its nodes run (run_node)",
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PKG}"]),
        (f"share/{PKG}", ["package.xml", "fastdds.xml"]),
    ],
)
