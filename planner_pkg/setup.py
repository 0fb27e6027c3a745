"""planner_pkg: the Kalman estimator and MPC planner nodes.

``pip install ./planner_pkg`` (or colcon).
"""

from glob import glob

from setuptools import setup

PKG = "planner_pkg"
setup(
    name=PKG,
    version="0.1.0",
    license="MIT",
    packages=[PKG],
    description="Kalman state estimator and robust MPC planner nodes "
                "(nominal, closed_loop, minmax)",
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PKG}"]),
        (f"share/{PKG}", ["package.xml"]),
        (f"share/{PKG}/launch", glob("launch/*.launch.py")),
        (f"share/{PKG}/config", glob("config/*.yaml")),
        (f"lib/{PKG}", ["scripts/estimator_node", "scripts/planner_node", "scripts/uav_node"]),
    ],
)
