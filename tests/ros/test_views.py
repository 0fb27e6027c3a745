"""The shipped views (share/uav_mpc_bringup/views): an RViz2 config and a Foxglove layout.

Both are parsed as their tools read them (YAML, JSON) and checked against the stack's contract:
every topic they show is one the stack publishes, with a display for its message type, every
plotted field exists in the message definition, and goals are published on goal_pose. RViz's
names are relative (they follow RViz's namespace); Foxglove's, the root namespace's.
"""

import json

import pytest
import yaml

from uav_mpc_bringup.recorder import typestore
from uav_mpc_ros import interfaces as ifc

VIEWS = ifc.package_share("uav_mpc_bringup") / "views"
#: RViz display class -> the message type it shows.
RVIZ_DISPLAYS = {
    "rviz_default_plugins/MarkerArray": "visualization_msgs/msg/MarkerArray",
    "rviz_default_plugins/Odometry": "nav_msgs/msg/Odometry",
    "rviz_default_plugins/Path": "nav_msgs/msg/Path",
}


@pytest.fixture(scope="module")
def rviz():
    return yaml.safe_load((VIEWS / "uav_mpc.rviz").read_text())["Visualization Manager"]


@pytest.fixture(scope="module")
def foxglove():
    return json.loads((VIEWS / "foxglove-layout.json").read_text())


def test_rviz_shows_ranges_track_and_path_in_map_with_the_stack_qos(rviz):
    assert rviz["Global Options"]["Fixed Frame"] == ifc.FRAME
    shown = {}
    for d in rviz["Displays"]:
        if "Topic" not in d:
            continue
        topic = d["Topic"]["Value"]
        assert ifc.TOPICS[topic] == RVIZ_DISPLAYS[d["Class"]], d["Name"]
        assert (
            d["Topic"]["Durability Policy"] == "Transient Local"
            and d["Topic"]["Reliability Policy"] == "Reliable"
        )
        shown[topic] = d["Enabled"]
    assert all(shown[t] for t in (ifc.ENEMY_MARKERS, ifc.ODOM, ifc.PATH))


def test_rviz_goal_tool_publishes_goal_pose(rviz):
    goal = next(t for t in rviz["Tools"] if t["Class"] == "rviz_default_plugins/SetGoal")
    assert goal["Topic"]["Value"] == ifc.GOAL_POSE


def _leaves(node) -> list[str]:
    return [node] if isinstance(node, str) else _leaves(node["first"]) + _leaves(node["second"])


def _resolve(store, typename: str, path: list[str]) -> str:
    """The type at a field path of a message type (raises KeyError naming the missing field)."""
    for name in path:
        fields = dict(store.fielddefs[typename][1])
        if name not in fields:
            raise KeyError(f"{typename} has no field {name!r}")
        kind, arg = fields[name]
        typename = arg if isinstance(arg, str) else arg[0]
    return typename


def test_foxglove_layout_panels_are_all_placed_and_configured(foxglove):
    assert sorted(_leaves(foxglove["layout"])) == sorted(foxglove["configById"])


def test_foxglove_map_shows_stack_topics_and_publishes_goal_pose(foxglove):
    scene = foxglove["configById"]["3D!map"]
    assert scene["followTf"] == ifc.FRAME
    shown = {ifc.stack_name(t) for t in scene["topics"]}
    assert shown <= set(ifc.TOPICS)
    assert {ifc.ENEMY_MARKERS, ifc.ODOM, ifc.PATH} <= shown
    assert scene["publish"]["type"] == "pose"
    assert scene["publish"]["poseTopic"] == ifc.resolve(ifc.GOAL_POSE) == "/goal_pose"


def test_foxglove_plots_name_real_numeric_fields_of_stack_topics(foxglove):
    store = typestore()
    plotted = {}
    for pid, config in foxglove["configById"].items():
        if not pid.startswith("Plot!"):
            continue
        paths = [p["value"] for p in config["paths"]] + (
            [config["xAxisPath"]["value"]] if "xAxisPath" in config else []
        )
        for value in paths:
            topic, *fields = value.split(".")
            assert _resolve(store, ifc.TOPICS[ifc.stack_name(topic)], fields) == "float64", value
            plotted[value] = pid
    assert plotted["/planner/status.clearance"] == "Plot!clearance"
    assert plotted["/planner/status.solve_time_ms"] == "Plot!solve"
    assert (
        plotted["/uav/odom.pose.pose.position.x"]
        == plotted["/uav/odom.pose.pose.position.y"]
        == "Plot!track"
    )
