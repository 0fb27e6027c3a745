"""Bounded inputs: what a node's own sources send is bounded too, each limit named.

One planner node fed step by step by the test, which plays the simulator, the estimator and the
enemy node (the planner trusts the test's node as all three), with ``max_platforms`` 5 and
``max_pending`` 50: a 100,000-platform picture is dropped unread (over ``max_message_bytes``), a
7-platform one keeps the 5 nearest, 400 estimates for future steps at once go over the rate
limit and the waiting limit; a diagnostics WARN names each topic and limit, and the planner
keeps answering every step.
"""

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Point
from nav_msgs.msg import Odometry
from uav_mpc_msgs.msg import EnemyArray, EnemyState

from uav_mpc.assumptions import MAX_INPUT_BURST, MAX_MESSAGE_BYTES
from uav_mpc.planners import EnemyObservation, PlannerSetup, make_planner
from uav_mpc.scenario import load_scenario
from uav_mpc_bringup.launcher import start_node, stop_nodes
from uav_mpc_ros import interfaces as ifc

from .test_faults import FIRST_COMMAND_TIMEOUT_S, THESIS, FeedsThePlanner

MAX_PLATFORMS, MAX_PENDING = 5, 50


def test_the_planner_bounds_what_its_own_sources_send_and_names_each_limit(probe, tmp_path):
    s = load_scenario(THESIS)
    me = probe.node.get_name()
    planner = start_node(
        "planner_pkg",
        "planner_node",
        "planner",
        {
            "scenario": str(THESIS),
            "source_sim": me,
            "source_estimator": me,
            "source_enemy": me,
            "max_platforms": MAX_PLATFORMS,
            "max_pending": MAX_PENDING,
        },
        tmp_path,
        {},
    )
    feed = FeedsThePlanner(probe, s)
    warns: list[str] = []
    probe.node.create_subscription(
        DiagnosticArray,
        ifc.DIAGNOSTICS,
        lambda m: warns.extend(
            d.message
            for d in m.status
            if d.name == "planner: inputs" and d.level == DiagnosticStatus.WARN
        ),
        ifc.STACK_QOS,
    )
    huge = EnemyArray(
        header=ifc.header(feed.t(1)),
        enemies=[
            EnemyState(id=f"e{i}", position=Point(x=float(i), y=0.0), range=1.0, layer=1)
            for i in range(100_000)
        ],
    )
    try:
        feed.announce(0)
        feed.command(0, FIRST_COMMAND_TIMEOUT_S)
        feed.pub[ifc.ENEMIES].publish(huge)  # before step 1's real picture: dropped unread
        feed.announce(1)
        u1 = feed.command(1)
        flood = Odometry(child_frame_id=ifc.FRAME)
        for k in range(1000, 1400):  # far-future estimates, all at once
            flood.header = ifc.header(feed.t(k))
            feed.pub[ifc.ESTIMATE].publish(flood)
        probe.spin_for(0.5)  # the rate limit's bucket refills (1000/s) before the real step 2
        feed.announce(2)
        feed.command(2)
        probe.spin_until(
            lambda: any("waiting" in w for w in warns) and any("oversized" in w for w in warns),
            10,
            f"the warnings, so far {warns}\n{planner.tail()}",
        )
    finally:
        stop_nodes([planner])
    assert planner.popen.returncode == 0, planner.tail()
    # Each step was planned against the 5 platforms nearest the UAV (of 7), never the 100,000.
    library = make_planner("nominal", PlannerSetup.from_scenario(s))  # the node's defaults
    order = [e.id for e in s.enemies]

    def nearest(p):
        near = sorted(s.enemies, key=lambda e: np.linalg.norm(e.position - p))[:MAX_PLATFORMS]
        return [
            EnemyObservation(e.id, e.position, e.range + e.buffer, 0.0)
            for e in sorted(near, key=lambda e: order.index(e.id))
        ]

    x0 = np.concatenate([feed.sent[feed.t(0)], np.zeros(2)])
    library.plan(x0, nearest(x0[:2]))
    x1 = np.concatenate([feed.sent[feed.t(1)], feed.applied[feed.t(0)]])
    np.testing.assert_allclose(u1, library.plan(x1, nearest(x1[:2])).u, rtol=0, atol=1e-6)
    text = " | ".join(warns)
    assert (
        f"{ifc.ENEMIES}: dropped" in text
        and f"1 oversized (limit {MAX_MESSAGE_BYTES} bytes)" in text
    )
    assert f"pictures truncated (limit {MAX_PLATFORMS} platforms, the nearest kept)" in text
    assert (
        f"{ifc.ESTIMATE}: dropped" in text
        and f"beyond the waiting limit (limit {MAX_PENDING} waiting)" in text
    )
    assert f"over the rate limit (limit 1000/s, burst {MAX_INPUT_BURST})" in text
