"""Reading a stack recording (MCAP) back: raw messages, and the mission as a uav_mpc MissionLog.

A recording whose writer was killed has no summary section; it is read sequentially up to the
last complete record, so everything flushed before the kill is available.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from mcap.records import Channel, Message, Metadata, Schema
from rclpy.serialization import deserialize_message

from uav_mpc import verdict
from uav_mpc.mission import MissionLog, TrajectoryRow
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros.guard import REJECTED_DIAGNOSTICS

from .bag import records
from .recorder import GAPS_METADATA, message_class

#: Name of the MCAP metadata record the launcher writes, with the keys scenario (its name),
#: scenario_path, scenario_yaml (the file's text), mode, seed, dt (s), realtime (true|false) and
#: namespace (the stack's, ``/`` if none; older recordings lack it: ``/``).
METADATA = "uav_mpc"

#: Status of a step the simulator flew on its safe command (zero acceleration, sim_pkg.sim_node)
#: because no command came in time. The value is a trajectory.csv interface, kept as it was.
HELD_STATUS = "held"


def read(path: str | Path, publish_time: bool = False
         ) -> tuple[dict[str, str], list[tuple[str, str, int, bytes]]]:
    """The launcher's metadata and every message as (topic, type, time ns, cdr), in order.

    The topic is the stack's name (uav_mpc_ros.interfaces: ``uav/odom``, ``/clock``) of the
    recorded channel, whatever namespace the stack flew in (metadata ``namespace``); a topic
    outside it keeps its recorded name. The time is the log time (arrival at the recorder), or
    with ``publish_time`` the time the publisher sent it.
    """
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    meta: dict[str, str] = {}
    messages = []
    for r in records(Path(path)):
        if isinstance(r, Schema):
            schemas[r.id] = r.name
        elif isinstance(r, Channel):
            name = ifc.stack_name(r.topic, meta.get("namespace", "/"))
            channels[r.id] = (name or r.topic, schemas.get(r.schema_id, ""))
        elif isinstance(r, Metadata) and r.name == METADATA:
            meta = dict(r.metadata)
        elif isinstance(r, Message) and r.channel_id in channels:
            topic, typename = channels[r.channel_id]
            sent = r.publish_time if publish_time else r.log_time
            messages.append((topic, typename, sent, r.data))
    return meta, messages


def gaps(path: str | Path) -> dict[str, int]:
    """Samples of the stack's publishers that never reached the recorder, by topic (recorder)."""
    found: dict[str, int] = {}
    for r in records(Path(path)):
        if isinstance(r, Metadata) and r.name == GAPS_METADATA:
            found = {t: int(n) for t, n in r.metadata.items()}
    return found


def decode(messages, topic: str) -> list:
    """The messages of ``topic`` deserialised, in arrival order."""
    cls = message_class(ifc.TOPICS[topic])
    return [deserialize_message(data, cls) for t, _, _, data in messages if t == topic]


def by_stamp(msgs) -> dict[int, object]:
    """Messages keyed by header stamp (ns); the first of equal stamps wins."""
    out: dict[int, object] = {}
    for m in msgs:
        out.setdefault(ifc.stamp_ns(m.header.stamp), m)
    return out


def mission_log(path: str | Path, end_reason: str | None = None) -> MissionLog:
    """The mission in a recording as the MissionLog ``uav-mpc simulate`` would have produced.

    One trajectory row per step the simulator announced on /mission/status: the true state at
    t_k, the command applied from t_k with its disturbance, the estimate at t_k, and the planner's
    status for t_k (``held`` if the simulator flew the step on its safe command). The last row is
    the state where the mission ended (status ``done``, no command). The end reason is the
    simulator's, reported by :func:`uav_mpc.verdict.end_reason` as ``uav-mpc simulate`` does
    (``no_safe_path`` for a mission out of time after a step without a safe plan);
    ``end_reason`` overrides it (the launcher passes why it stopped a mission early).
    """
    meta, messages = _read_mission(path)
    return _mission(meta, messages, int(meta["seed"]), end_reason)


def _read_mission(path: str | Path) -> tuple[dict[str, str], list]:
    """The metadata and messages (publish times) of a launcher's recording, else ValueError."""
    meta, messages = read(path, publish_time=True)
    missing = [k for k in ("scenario", "mode", "seed", "dt") if k not in meta]
    if missing:
        raise ValueError(
            f"{path}: not a uav-mpc recording (metadata {METADATA!r} lacks {', '.join(missing)})"
        )
    return meta, messages


def fleet_log(path: str | Path, scenario, end_reason: str | None = None):
    """A fleet's mission in a recording as the FleetLog ``uav-mpc simulate`` would have made.

    One :func:`mission_log` per UAV from its topics (``<id>/...``; its planner's diagnostics;
    the simulator's refused commands are the fleet's, on the first UAV's log), the platforms
    from the enemy node's pictures at the fleet's steps. ``scenario``: the fleet file's.
    """
    from uav_mpc.fleet import FleetLog

    meta, messages = _read_mission(path)
    f = scenario.fleet
    log = FleetLog(meta["scenario"], meta["mode"], int(meta["seed"]), float(meta["dt"]),
                   f.separation_m, f.arrival)
    times = {stamp: round(st.time_s, 9)
             for stamp, st in by_stamp(decode(messages, ifc.MISSION)).items()}
    for stamp, msg in sorted(by_stamp(decode(messages, ifc.ENEMIES)).items()):
        if stamp in times:
            log.enemies.extend(_enemy_rows(times[stamp], msg))
    for i, u in enumerate(scenario.members):
        prefix = f"{u.id}/"
        own = [(t[len(prefix):], *rest) for t, *rest in messages if t.startswith(prefix)]
        own += [m for m in messages if m[0] == ifc.DIAGNOSTICS]
        uav = _mission(meta, own, int(meta["seed"]) + i, end_reason, planner=f"/{u.id}/planner")
        uav.enemies = log.enemies
        if i:
            uav.rejected_commands = {}
        log.uavs[u.id] = uav
    if f.arrival == "together":
        log.agreed_arrival_s = agreed_arrival(messages, [u.id for u in scenario.members])
    return log


def agreed_arrival(messages, ids: list[str]) -> float | None:
    """The fleet's last T* (s) in a recording: at the last step any UAV planned, that of the
    first of them in the fleet's order (``ids``), as uav_mpc.fleet logs it; None if none told
    one (their ``<id>/planner/fleet_plan``, uav_mpc_msgs/FleetPlan)."""
    cls = message_class(ifc.FLEET_TOPICS[ifc.FLEET_PLAN])
    told: dict[int, dict[int, float]] = {}  # stamp -> rank -> T*
    for rank, uav in enumerate(ids):
        topic = f"{uav}/{ifc.FLEET_PLAN}"
        for msg in (deserialize_message(d, cls) for t, _, _, d in messages if t == topic):
            if len(msg.path_xy) and math.isfinite(msg.agreed_arrival_s):
                told.setdefault(ifc.stamp_ns(msg.header.stamp), {})[rank] = msg.agreed_arrival_s
    if not told:
        return None
    last = told[max(told)]
    return float(last[min(last)])


def _mission(meta: dict[str, str], messages: list, seed: int, end_reason: str | None,
             planner: str | None = None) -> MissionLog:
    """The MissionLog of one UAV's ``messages`` (stack names); ``planner``: whose diagnostics
    say whether a step had no safe plan (None: any planner's)."""
    log = MissionLog(meta["scenario"], meta["mode"], seed, float(meta["dt"]))
    steps = sorted(by_stamp(decode(messages, ifc.MISSION)).items(), key=lambda kv: kv[1].step)
    odom, applied, dist, est, status, enemies = (
        by_stamp(decode(messages, t)) for t in
        (ifc.ODOM, ifc.APPLIED, ifc.DISTURBANCE, ifc.ESTIMATE, ifc.PLANNER_STATUS, ifc.ENEMIES))
    mode = log.mode
    for stamp, st in steps:
        if stamp not in odom:
            break
        t = round(st.time_s, 9)
        if stamp in enemies:
            log.enemies.extend(_enemy_rows(t, enemies[stamp]))
        final = st.state != st.RUNNING or stamp not in applied
        state = _state(t, odom[stamp], est.get(stamp))
        if final:
            log.trajectory.append(TrajectoryRow(**state, mode=mode).as_dict())
            log.reached_target = st.state == st.REACHED_TARGET
            log.end_reason = st.message if st.state != st.RUNNING else "aborted"
            break
        u, w = applied[stamp].accel.linear, dist[stamp].accel.linear if stamp in dist else None
        command = dict(ux=u.x, uy=u.y, wx=w.x if w else 0.0, wy=w.y if w else 0.0)
        ps = status.get(stamp)
        if ps is not None and np.allclose([u.x, u.y], list(ps.first_input), rtol=0, atol=1e-12):
            mode = ps.mode
            g = list(ps.first_decision) or [0.0, 0.0]
            command.update(status=ps.solver_status, solve_ms=ps.solve_time_ms, cost=ps.cost,
                           slack=ps.slack, g_x=g[0], g_y=g[1])
        else:
            command.update(status=HELD_STATUS)
        log.trajectory.append(TrajectoryRow(**state, **command, mode=mode).as_dict())
    log.end_reason = verdict.end_reason(log.end_reason, _unsafe(messages, log.trajectory, planner))
    if end_reason:
        log.end_reason = end_reason
    log.stack = stack_timing(messages, float(meta["dt"]), meta.get("realtime") == "true")
    log.stack["safe_command_steps"] = sum(r["status"] == HELD_STATUS for r in log.trajectory)
    log.time_s = log.trajectory[-1]["t"] if log.trajectory else 0.0
    log.rejected_commands = rejected_commands(messages)
    return log


def _unsafe(messages, trajectory: list[dict], planner: str | None = None) -> bool:
    """Whether some step had no safe plan: a planner (``planner``'s node, if given: its name
    ends so) said so in its diagnostics (its running verdict, uav_mpc.verdict), or a recorded
    planner status is one of no safe plan."""
    said = any(kv.key == verdict.DIAGNOSTIC_KEY and kv.value == "true"
               for arr in decode(messages, ifc.DIAGNOSTICS) for st in arr.status
               if st.name == "planner" and (planner is None or st.hardware_id.endswith(planner))
               for kv in st.values)
    return said or any(r["status"] in verdict.UNSAFE_STATUSES for r in trajectory)


def rejected_commands(messages) -> dict[str, int]:
    """The simulator's last count of refused commands, by reason (its diagnostics), or {}."""
    counts: dict[str, int] = {}
    for arr in decode(messages, ifc.DIAGNOSTICS):
        for st in arr.status:
            if st.name == REJECTED_DIAGNOSTICS:
                counts = {kv.key: int(kv.value) for kv in st.values if kv.key != "total"}
    return counts


def _state(t: float, odom, est) -> dict:
    """The state fields of a TrajectoryRow: true state (odometry) and estimate (or nan) at t."""
    heading = ifc.quaternion_yaw(odom.pose.pose.orientation)
    speed, side = odom.twist.twist.linear.x, odom.twist.twist.linear.y
    p = odom.pose.pose.position
    c, s = np.cos(heading), np.sin(heading)
    row = dict(
        t=t,
        x=p.x,
        y=p.y,
        vx=speed * c - side * s if side else speed * c,
        vy=speed * s + side * c if side else speed * s,
        heading=heading,
        speed=speed,
        roll_deg=math.degrees(ifc.quaternion_roll(odom.pose.pose.orientation)),
        altitude_m=p.z,
    )
    if est is None:
        row.update(est_x=np.nan, est_y=np.nan, est_vx=np.nan, est_vy=np.nan)
    else:
        q, v = est.pose.pose.position, est.twist.twist.linear
        row.update(est_x=q.x, est_y=q.y, est_vx=v.x, est_vy=v.y)
    return row


def _enemy_rows(t: float, msg) -> list[dict]:
    return [
        dict(
            t=t,
            id=e.id,
            x=e.position.x,
            y=e.position.y,
            range=e.range,
            buffer=e.buffer,
            vx=e.velocity.x,
            vy=e.velocity.y,
            active=int(e.active),
        )
        for e in msg.enemies
    ]


def _first_sent(messages, topic: str) -> dict[int, int]:
    """Header stamp -> publish time (ns) of the first message of ``topic`` with that stamp."""
    out: dict[int, int] = {}
    for m, (_, _, sent, _) in zip(decode(messages, topic),
                                  (x for x in messages if x[0] == topic)):
        out.setdefault(ifc.stamp_ns(m.header.stamp), sent)
    return out


def _percentiles_ms(ns: list[int]) -> dict[str, float | None]:
    a = np.asarray(ns, float) * 1e-6
    if not a.size:
        return {"p50": None, "p99": None, "max": None}
    return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)),
            "max": float(a.max())}


def stack_timing(messages, dt: float, realtime: bool) -> dict:
    """How fast the stack flew (messages read with publish times, on this machine's clock).

    ``wall_time_s``: from the simulator's status of step 0 to its last status;
    ``real_time_factor``: mission time over that wall time (lockstep runs faster than 1);
    ``fix_to_command_ms`` {p50, p99, max}: per step k >= 1, from the simulator sending the fix
    stamped t_k to the planner sending the command stamped t_k (estimator, planner and both
    hops; the enemy node runs in parallel); ``step_wall_ms``: wall time per step, same keys.
    """
    status = _first_sent(messages, ifc.MISSION)
    fixes, commands = _first_sent(messages, ifc.POSITION), _first_sent(messages, ifc.COMMAND)
    sent = [status[s] for s in sorted(status)]
    wall_s = (sent[-1] - sent[0]) * 1e-9 if len(sent) > 1 else 0.0
    mission_s = (len(sent) - 1) * dt
    return {
        "realtime": realtime,
        "wall_time_s": round(wall_s, 6),
        "real_time_factor": round(mission_s / wall_s, 3) if wall_s > 0 else None,
        "fix_to_command_ms": _percentiles_ms(
            [commands[s] - fixes[s] for s in fixes if s in commands]),
        "step_wall_ms": _percentiles_ms(np.diff(sent).tolist()),
    }
