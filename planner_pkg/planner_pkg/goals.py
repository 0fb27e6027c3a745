"""Runtime goals of the planner node: ``/goal_pose`` and the ``fly_mission`` action (FlyMission).

The way ROS users command planners (RViz's "2D Goal Pose", Nav2's NavigateToPose):

- ``goal_pose`` (geometry_msgs/PoseStamped, frame ``map`` or empty; orientation ignored):
  the new target, with the scenario's target radius. Refused (a warning naming why) when
  uav_mpc.goals.goal_rejection refuses it or the frame is another.
- ``fly_mission`` (uav_mpc_msgs/action/FlyMission): goal = target and radius (0: the
  scenario's); feedback every control step = distance to the target, clearance to the nearest
  range, mode, solver status; result = reached and the end reason (``reached_target``,
  ``max_time``, ``canceled``, ``superseded by a new goal``). A refused target is accepted and
  aborted at once with ``end_reason`` = "rejected: <reason>", so the client sees why (the
  action protocol's own rejection carries no reason). A canceled goal leaves the target where
  it is (the UAV cannot stop: it flies on to it).

A new goal of either kind replaces the running one. ``apply(target, radius)`` (the planner)
takes each accepted target; ``check(target, radius)`` returns the refusal reason or None.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future

from uav_mpc_ros import interfaces as ifc

GOAL_TOPIC = ifc.GOAL_POSE  # /goal_pose in the root namespace: RViz's and Foxglove's default
ACTION = ifc.FLY_MISSION
CANCEL_CHECK_PERIOD_S = 0.1


class GoalServer:
    def __init__(
        self,
        node,
        check: Callable[[np.ndarray, float], str | None],
        apply: Callable[[np.ndarray, float], None],
        default_radius: float,
    ):
        from geometry_msgs.msg import PoseStamped
        from uav_mpc_msgs.action import FlyMission

        self.node, self.check, self.apply, self.default_radius = node, check, apply, default_radius
        self.Result = FlyMission.Result
        self.Feedback = FlyMission.Feedback
        self.active = None  # (goal handle, Future of its result) of the running action goal
        self.pose_topic = node.create_subscription(
            PoseStamped, GOAL_TOPIC, self.on_pose, 10).topic_name  # as the graph names it
        self.server = ActionServer(
            node,
            FlyMission,
            ACTION,
            execute_callback=self.execute,
            goal_callback=lambda request: GoalResponse.ACCEPT,
            cancel_callback=lambda handle: CancelResponse.ACCEPT,
        )
        node.create_timer(CANCEL_CHECK_PERIOD_S, self.check_cancel)

    # --- goals in -------------------------------------------------------------------------

    def on_pose(self, msg) -> None:
        p = msg.pose.position
        target = np.array([p.x, p.y])
        reason = self.check(target, self.default_radius)
        if msg.header.frame_id not in ("", ifc.FRAME):
            reason = f"frame {msg.header.frame_id!r}: expected {ifc.FRAME!r} (ENU, m)"
        if reason:
            self.node.get_logger().warning(f"{self.pose_topic} refused: {reason}")
            return
        self.end("superseded by a new goal", reached=False)
        self.accept(target, self.default_radius, self.pose_topic)

    async def execute(self, handle):
        goal = handle.request
        target = np.array([goal.target.x, goal.target.y])
        radius = goal.radius if goal.radius != 0 else self.default_radius
        reason = self.check(target, radius)
        if reason:
            self.node.get_logger().warning(f"{ACTION} goal refused: {reason}")
            handle.abort()
            return self.Result(reached=False, end_reason=f"rejected: {reason}")
        self.end("superseded by a new goal", reached=False)
        done = Future()
        self.active = (handle, done)
        self.accept(target, radius, ACTION)
        return await done

    def accept(self, target: np.ndarray, radius: float, source: str) -> None:
        self.node.get_logger().info(
            f"new target from {source}: ({target[0]:.1f}, {target[1]:.1f}) m, "
            f"radius {radius:g} m"
        )
        self.apply(target, radius)

    # --- the running action goal ----------------------------------------------------------

    def feedback(self, distance: float, clearance: float, mode: str, status: str) -> None:
        """Progress of the running action goal, once per control step."""
        if self.active is not None:
            self.active[0].publish_feedback(
                self.Feedback(
                    distance=float(distance), clearance=float(clearance), mode=mode, status=status
                )
            )

    def end(self, reason: str, reached: bool) -> None:
        """End the running action goal (the mission ended, or a new goal replaced it)."""
        if self.active is None:
            return
        (handle, done), self.active = self.active, None
        if handle.is_active:
            handle.succeed() if reached else handle.abort()
        done.set_result(self.Result(reached=reached, end_reason=reason))

    def check_cancel(self) -> None:
        if self.active is not None and self.active[0].is_cancel_requested:
            (handle, done), self.active = self.active, None
            handle.canceled()
            done.set_result(self.Result(reached=False, end_reason="canceled"))
