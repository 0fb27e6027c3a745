"""enemy_pkg: the enemy defence node.

``pip install ./enemy_pkg`` (or colcon) gives the ament layout.
"""

from glob import glob

from setuptools import setup

PKG = "enemy_pkg"
setup(
    name=PKG, version="0.1.0", license="MIT", packages=[PKG],
    description="Enemy air-defence node: static and mobile platforms, layer activation, pursuit",
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PKG}"]),
        (f"share/{PKG}", ["package.xml"]),
        (f"share/{PKG}/launch", glob("launch/*.launch.py")),
        (f"lib/{PKG}", ["scripts/enemy_node"]),
    ],
)
