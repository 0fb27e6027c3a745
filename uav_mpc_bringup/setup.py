"""uav_mpc_bringup: launcher, recorder, recording reader, mission launch file and its config.

``pip install ./uav_mpc_bringup`` (or colcon) installs the ament layout ``ros2 launch`` uses
(share/uav_mpc_bringup/{package.xml, launch, config, views}) and registers ``uav-mpc launch``,
``uav-mpc replay`` and ``uav-mpc soak`` with the core's command line (entry point group
``uav_mpc.commands``).
"""

from glob import glob

from setuptools import setup

PKG = "uav_mpc_bringup"
setup(
    name=PKG,
    version="0.1.0",
    license="MIT",
    packages=[PKG],
    description="Bring-up of the uav-mpc stack: mission launcher and launch file, "
                "MCAP recorder and reader",
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PKG}"]),
        (f"share/{PKG}", ["package.xml"]),
        (f"share/{PKG}/launch", glob("launch/*.launch.py")),
        (f"share/{PKG}/config", glob("config/*.yaml")),
        (f"share/{PKG}/views", glob("views/*")),  # RViz2 config and Foxglove layout
        # the launch file's recorder (out:=DIR); the simulator and enemy node in one process
        (f"lib/{PKG}", ["scripts/recorder_node", "scripts/world_node"]),
    ],
    entry_points={"uav_mpc.commands": [f"launch = {PKG}.command:register",
                                       f"replay = {PKG}.command:register_replay",
                                       f"soak = {PKG}.soak_command:register"]},
)
