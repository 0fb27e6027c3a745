"""The views of one mission's stack: the shipped RViz2 config and Foxglove layout, for its UAVs.

The shipped files (share/uav_mpc_bringup/views) show one UAV: RViz's by relative names, which
follow RViz's namespace, Foxglove's by the root namespace's. A fleet needs a display per UAV:
:func:`rviz_config` and :func:`foxglove_layout` make them from the shipped files, every display
of a UAV topic (interfaces.UAV_TOPICS: odometry, estimate, path, markers, ...) repeated for each
UAV under the graph's absolute name (``/uav1/uav/odom``, in the stack's namespace if any) with a
colour of its own, and the world's (``/enemies/markers``, ``/mission/status``, /diagnostics)
once. For one UAV they are the shipped views with absolute names in the stack's namespace.
``uav-mpc launch --record DIR`` and the launch file's recorder node (``out:=DIR``) write them
into DIR before the flight (:func:`write_views`):

    rviz2 -d DIR/uav_mpc.rviz    # Foxglove: Layouts -> Import from file -> foxglove-layout.json
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import yaml

from uav_mpc.scenario import Scenario
from uav_mpc_ros import interfaces as ifc

RVIZ = "uav_mpc.rviz"
FOXGLOVE = "foxglove-layout.json"
#: A colour per UAV (RGB 0-255), in the fleet's order, repeated past the last.
COLOURS = ((255, 255, 0), (0, 200, 255), (255, 80, 200), (120, 255, 80), (255, 150, 0),
           (180, 120, 255), (255, 255, 255), (0, 255, 170), (255, 90, 90), (150, 150, 255))
#: A UAV's own names besides its topics: its planner's goal_pose (interfaces.GOAL_POSE).
UAV_NAMES = (*ifc.UAV_TOPICS, ifc.GOAL_POSE)
HEADER = ("# RViz2 view of a uav-mpc mission's stack, every UAV (uav_mpc_bringup.views), made\n"
          "# from the shipped views/uav_mpc.rviz: rviz2 -d THIS_FILE\n")


def shipped(name: str) -> Path:
    """The installed shipped view ``name`` (share/uav_mpc_bringup/views/)."""
    return ifc.package_share("uav_mpc_bringup") / "views" / name


def uav_ids(scenario: Scenario) -> list[str | None]:
    """The scenario's UAVs as the graph names them: a fleet's ids, or None for the one UAV."""
    return [u.id for u in scenario.members] if scenario.is_fleet else [None]


def topic_of(name: str, uav: str | None, namespace: str) -> str:
    """The graph's name of stack topic ``name`` (relative, as interfaces names it) of UAV
    ``uav`` (None: the single stack's) in a stack pushed into ``namespace``."""
    per_uav = uav is not None and name in UAV_NAMES
    return ifc.resolve(f"{uav}/{name}" if per_uav else name, namespace)


def _colour(i: int) -> tuple[int, int, int]:
    return COLOURS[i % len(COLOURS)]


def rviz_config(uavs: list[str | None], namespace: str = "/") -> str:
    """The RViz2 config (YAML text) showing each of ``uavs`` (:func:`uav_ids`) in ``namespace``.

    Each display of a UAV topic in the shipped config becomes one per UAV, named
    ``<id>: <name>``, on that UAV's topic, coloured :data:`COLOURS` ``[i]`` (a fleet); the
    others (grid, the ranges) stay once, their topics absolute. The goal tool publishes the
    first UAV's ``goal_pose``.
    """
    config = yaml.safe_load(shipped(RVIZ).read_text())
    manager = config["Visualization Manager"]
    displays = []
    for d in manager["Displays"]:
        name = d.get("Topic", {}).get("Value")
        if name is None or name not in ifc.UAV_TOPICS:
            if name is not None:
                d["Topic"]["Value"] = topic_of(name, None, namespace)
            displays.append(d)
            continue
        for i, uav in enumerate(uavs):
            one = copy.deepcopy(d)
            one["Topic"]["Value"] = topic_of(name, uav, namespace)
            if uav is not None:
                one["Name"] = f"{uav}: {d['Name']}"
                for part in (one, one.get("Shape")):  # a Path's colour, an Odometry arrow's
                    if isinstance(part, dict) and "Color" in part:
                        part["Color"] = "; ".join(map(str, _colour(i)))
            displays.append(one)
    manager["Displays"] = displays
    for tool in manager["Tools"]:
        if "Topic" in tool:
            tool["Topic"]["Value"] = topic_of(tool["Topic"]["Value"], uavs[0], namespace)
    return HEADER + yaml.safe_dump(config, sort_keys=False)


def _foxglove_path(value: str, uav: str | None, namespace: str) -> str:
    """A Foxglove message path ``/topic.field`` of the shipped layout, for UAV ``uav``."""
    topic, dot, field = value.partition(".")
    return topic_of(topic.lstrip("/"), uav, namespace) + dot + field


def foxglove_layout(uavs: list[str | None], namespace: str = "/") -> str:
    """The Foxglove layout (JSON text) showing each of ``uavs`` in ``namespace``: the 3D
    panel's UAV topics and the plots' UAV series once per UAV (a fleet: labelled with its id and
    coloured :data:`COLOURS` ``[i]``), the rest as shipped with the graph's names."""
    layout = json.loads(shipped(FOXGLOVE).read_text())
    for panel in layout["configById"].values():
        if "topics" in panel:
            topics = {}
            for key, settings in panel["topics"].items():
                name = key.lstrip("/")
                for i, uav in enumerate(uavs if name in ifc.UAV_TOPICS else [None]):
                    one = dict(settings)
                    if uav is not None:  # an arrow's colour, a path's gradient
                        colour = "#%02x%02x%02x" % _colour(i)
                        one.update({k: colour for k in ("color",) if k in one})
                        one.update({k: [colour, colour + "40"] for k in ("gradient",)
                                    if k in one})
                    topics[topic_of(name, uav, namespace)] = one
            panel["topics"] = topics
        if "paths" in panel:
            paths = []
            # an x-y plot: one UAV's y against its own x (xAxisPath), the first UAV's
            shown = uavs[:1] if "xAxisPath" in panel else uavs
            for p in panel["paths"]:
                name = p["value"].partition(".")[0].lstrip("/")
                for uav in shown if name in ifc.UAV_TOPICS else [None]:
                    one = {**p, "value": _foxglove_path(p["value"], uav, namespace)}
                    if uav is not None:
                        one["label"] = f"{uav}: {p.get('label', '')}"
                    paths.append(one)
            panel["paths"] = paths
        if "xAxisPath" in panel:
            x = panel["xAxisPath"]
            panel["xAxisPath"] = {**x, "value": _foxglove_path(x["value"], uavs[0], namespace)}
        for key in ("topicPath", "topicToRender"):
            if key in panel:
                panel[key] = _foxglove_path(panel[key], None, namespace)
        if "publish" in panel:
            panel["publish"]["poseTopic"] = topic_of(ifc.GOAL_POSE, uavs[0], namespace)
    return json.dumps(layout, indent=1) + "\n"


def write_views(scenario: Scenario, out: Path, namespace: str = "/") -> list[Path]:
    """Write :func:`rviz_config` and :func:`foxglove_layout` of ``scenario``'s UAVs in the stack
    ``namespace`` into ``out`` (uav_mpc.rviz, foxglove-layout.json); returns their paths."""
    uavs = uav_ids(scenario)
    files = {out / RVIZ: rviz_config(uavs, namespace),
             out / FOXGLOVE: foxglove_layout(uavs, namespace)}
    for path, text in files.items():
        path.write_text(text)
    return list(files)
