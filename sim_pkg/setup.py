"""sim_pkg: the simulator node, the stack's shared conventions, the MCAP recorder and the launcher.

``pip install ./sim_pkg`` (or colcon) installs the ament layout ``ros2 run``/``ros2 launch`` use:
the index marker, share/sim_pkg/{package.xml, launch, config, scenarios} and lib/sim_pkg/sim_node.
"""

from glob import glob

from setuptools import setup

PKG = "sim_pkg"
setup(
    name=PKG, version="0.1.0", license="MIT", packages=[PKG],
    description="UAV mission simulator node (lockstep on /clock or real time), MCAP recorder and launcher",
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PKG}"]),
        (f"share/{PKG}", ["package.xml"]),
        (f"share/{PKG}/launch", glob("launch/*.launch.py")),
        (f"share/{PKG}/config", glob("config/*.yaml")),
        (f"share/{PKG}/views", glob("views/*")),  # RViz2 config and Foxglove layout
        (f"share/{PKG}/scenarios", glob("scenarios/*.yaml")),  # scenarios/ links to the repository's
        (f"lib/{PKG}", ["scripts/sim_node"]),
    ],
)
