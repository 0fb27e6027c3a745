"""sim_pkg: the simulator node. ``pip install ./sim_pkg`` (or colcon).

Installs the ament layout ``ros2 run`` uses: the index marker, share/sim_pkg/package.xml and
lib/sim_pkg/sim_node.
"""

from setuptools import setup

PKG = "sim_pkg"
setup(
    name=PKG, version="0.1.0", license="MIT", packages=[PKG],
    description="UAV mission simulator node (lockstep on /clock or real time)",
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PKG}"]),
        (f"share/{PKG}", ["package.xml"]),
        (f"lib/{PKG}", ["scripts/sim_node"]),
    ],
)
