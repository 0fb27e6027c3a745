"""Runtime goals on a running stack: the FlyMission action and /goal_pose move the target.

head-on-30 in real time (dt 0.5 s, so the mission lasts long enough to be redirected): a goal
inside the blocker's range is refused with the reason; a goal beside the start is flown to, with
feedback every step, and the mission ends there (the simulator takes the planner's target).
The recording holds the action's feedback and status topics.
"""

import json

from action_msgs.msg import GoalStatus, GoalStatusArray
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.action import ActionClient
from rclpy.serialization import deserialize_message
from uav_mpc_msgs.action import FlyMission
from uav_mpc_msgs.msg import MissionStatus, PlannerStatus

from uav_mpc_bringup.recording import read
from uav_mpc_ros import interfaces as ifc

from .conftest import SCENARIOS, Launch, descendants

SCENARIO = SCENARIOS / "head-on-30.yaml"
NEAR_GOAL = (3150.0, 300.0)  # m: 335 m from the start, clear of the blocker at (3000, 1500)
WAIT_S = 90.0


def fly(tmp_path):
    return Launch(
        str(SCENARIO), "--mode", "nominal", "--realtime", "--record", str(tmp_path / "run")
    )


def send(probe, client, target, feedback=None):
    goal = FlyMission.Goal()
    goal.target.x, goal.target.y = target
    sent = client.send_goal_async(goal, feedback_callback=feedback)
    handle = probe.spin_until(lambda: sent.done() and sent.result(), WAIT_S, "the goal's answer")
    assert handle.accepted
    result = handle.get_result_async()
    return probe.spin_until(
        lambda: result.done() and result.result(), WAIT_S, "the goal's result"
    ).result


def test_the_action_refuses_a_goal_inside_a_range_flies_to_a_valid_one_and_is_recorded(
        probe, tmp_path):
    run = fly(tmp_path)
    statuses = []
    try:
        client = ActionClient(probe.node, FlyMission, ifc.FLY_MISSION)
        probe.node.create_subscription(
            PlannerStatus, ifc.PLANNER_STATUS, statuses.append, ifc.STACK_QOS
        )
        probe.spin_until(
            lambda: client.server_is_ready() and statuses,
            WAIT_S,
            f"the fly_mission action server and a running mission\n{run.output}",
        )
        refused = send(probe, client, (3000.0, 1450.0))
        assert not refused.reached
        assert refused.end_reason.startswith(
            "rejected: target (3000.0, 1450.0) m is inside the range of platform blocker"
        ), refused.end_reason
        feedback = []
        result = send(probe, client, NEAR_GOAL, lambda m: feedback.append(m.feedback))
        assert result.reached and result.end_reason == "reached_target", (result, run.output)
        assert run.wait(WAIT_S) == 0, run.output
    finally:
        if run.popen.poll() is None or descendants(run.popen.pid):
            run.kill()
    assert len(feedback) >= 3 and {f.mode for f in feedback} == {"nominal"}
    assert feedback[-1].distance < feedback[0].distance and all(f.clearance > 0 for f in feedback)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["reached_target"] and summary["time_s"] < 60
    _, messages = read(tmp_path / "run" / "recording.mcap")

    def recorded(topic, cls):
        return [deserialize_message(data, cls) for t, _, _, data in messages if t == topic]

    action = f"{ifc.FLY_MISSION}/_action"
    fed = recorded(f"{action}/feedback", FlyMission.Impl.FeedbackMessage)
    assert [f.distance for f in feedback] == [
        m.feedback.distance for m in fed][-len(feedback):], "the client's feedback, recorded"
    states = {s.status for a in recorded(f"{action}/status", GoalStatusArray)
              for s in a.status_list}
    assert {GoalStatus.STATUS_ABORTED, GoalStatus.STATUS_SUCCEEDED} <= states
    assert "not recording" not in run.output


def test_a_goal_pose_moves_the_target_and_the_mission_ends_there(probe, tmp_path):
    run = fly(tmp_path)
    ends, odom, statuses = [], [], []
    probe.node.create_subscription(
        PlannerStatus, ifc.PLANNER_STATUS, statuses.append, ifc.STACK_QOS
    )
    probe.node.create_subscription(
        MissionStatus,
        ifc.MISSION,
        lambda m: m.state != m.RUNNING and ends.append(m),
        ifc.STACK_QOS,
    )
    probe.node.create_subscription(Odometry, ifc.ODOM, odom.append, ifc.STACK_QOS)
    pub = probe.node.create_publisher(PoseStamped, ifc.GOAL_POSE, 10)
    goal = PoseStamped()
    goal.header.frame_id = ifc.FRAME
    goal.pose.position.x, goal.pose.position.y = NEAR_GOAL
    try:
        probe.spin_until(
            lambda: pub.get_subscription_count() > 0 and statuses,
            WAIT_S,
            f"/planner on /goal_pose and a running mission\n{run.output}",
        )
        pub.publish(goal)

        def final():
            return ends and [o for o in odom if o.header.stamp == ends[0].header.stamp]

        probe.spin_until(final, WAIT_S, f"the end of the mission\n{run.output}")
        assert run.wait(WAIT_S) == 0, run.output
    finally:
        if run.popen.poll() is None or descendants(run.popen.pid):
            run.kill()
    assert ends[0].state == MissionStatus.REACHED_TARGET
    p = final()[0].pose.pose.position
    assert ((p.x - NEAR_GOAL[0]) ** 2 + (p.y - NEAR_GOAL[1]) ** 2) ** 0.5 <= 25.0
    assert (
        "new target from /goal_pose: (3150.0, 300.0) m"
        in (tmp_path / "run" / "logs" / "planner.log").read_text()
    )
