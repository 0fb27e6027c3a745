"""Fly one mission through the ROS 2 stack: node processes, recording, outputs, clean shutdown.

``uav-mpc launch`` (uav_mpc_bringup.command) calls :func:`run_mission`. It starts the four nodes
as separate processes through their installed ``lib/<package>/<node>`` executables, each in its
own session with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, one ``ROS_DOMAIN_ID`` and
``ROS_LOG_DIR``; records every topic into ``recording.mcap`` from this process, with a rosbag2
``metadata.yaml`` beside it (uav_mpc_bringup.bag) once the recording is closed; starts the
mission (``sim/start``) once the recorder hears every stack topic; waits for the end on
``mission/status``; stops every node (SIGINT, then SIGTERM, then SIGKILL to its process group);
and writes trajectory.csv, enemies.csv, summary.json and mission.png from the recording, and
before the flight the views of the scenario's UAVs (uav_mpc_bringup.views). The recording
(:func:`record`) and the outputs (:func:`write_mission_files`) are also those of the launch
file's recorder node (uav_mpc_bringup.recorder_node), which owns no node.

Namespaces: ``namespace`` pushes every node and the recorder into it (``-r __ns:=/uav1``, and
/clock remapped to ``/uav1/clock``: uav_mpc_ros.interfaces.namespace_arguments), so stacks in
different namespaces fly side by side in one ROS domain, each recording only its own topics
(uav_mpc_bringup.recorder).

A fleet (``uavs:``): one simulator and one enemy node for the world, and per UAV an estimator
and a planner in ``/<id>`` (uav_mpc_ros.interfaces.fleet_arguments: the UAV's own names in its
namespace, /clock, the scenario and the enemy picture the world's), each planner listening to
the others' ``<id>/planner/path``; the recorder subscribes to every UAV's topics; the outputs
are the headless fleet's (``<id>/trajectory.csv``, enemies.csv, summary.json, mission.png:
uav_mpc.outputs.write_fleet_outputs), and the launcher prints the fleet's real-time factor and
each planner's step time (p50, p99 of its solve_ms).

Faults: an estimator or planner that dies mid-mission is started again (a fresh process of the
same executable with the same arguments, as ``ros2 run`` would; log ``<name>.<n>.log``), at
most MAX_RESTARTS times each (uav_mpc_ros.stack, the node graph and its restart policy):
both rebuild their state from the latched topics (planner_pkg),
and the simulator flies the steps without a command on its safe command meanwhile
(sim_pkg.sim_node).
A parameter set at run time (``ros2 param set``) is not carried over to the new process. The
new process talks over loopback UDP only, with a Fast DDS participant id of its own (an XML
profile in FASTRTPS_DEFAULT_PROFILES_FILE, ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT so that
rmw_fastrtps keeps the profile's transports): Fast DDS 2.14's shared-memory transport does not
recover from a SIGKILLed peer (eProsima/Fast-DDS#5053, eProsima/Fast-DDS#5469): with it, a
restarted planner is discovered but may receive nothing, or its data never reach the recorder,
in about one restart of ten. A restart by hand or by a launch file's ``respawn`` is exposed to
that bug. A simulator or enemy node that dies ends the mission (the true state, the noise
streams and the platforms cannot be rebuilt from the topics), as does SIGINT or SIGTERM to the
launcher: the nodes are stopped and the outputs written from what was recorded so far.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from uav_mpc.flight_envelope import flown_scenario
from uav_mpc.mission import MissionLog
from uav_mpc.outputs import write_fleet_outputs, write_outputs
from uav_mpc.scenario import Scenario
from uav_mpc.simulation import plant_name, true_enemy_rows
from uav_mpc_ros import interfaces as ifc
from uav_mpc_ros import spinning
from uav_mpc_ros.stack import (
    COMPOSED,
    LAUNCHER_PID_ENV,
    MAX_RESTARTS,
    NODES,
    RESTARTABLE,
    WORLD,
    domain_id,
)

from . import security, views

#: Nodes up and heard by the recorder. A planner advertises its topics once its planner is
#: built (planner_pkg.planner_node), which compiles the numba code when its on-disk cache is
#: stale (the first run after an install or a change of it: 69 s at load 20, one planner).
STARTUP_TIMEOUT_S = 600.0
FINAL_GRACE_S = 5.0  # after the end status: wait this long at most for the last step's messages
STOP_GRACE_S = (5.0, 3.0)  # after SIGINT, then after SIGTERM, before the next signal
PROGRESS_PERIOD_S = 5.0
WATCH_PERIOD_S = 0.05
#: Added to the recorder thread's niceness: it is on no node's path (nothing waits for it, each
#: stack topic's history holds 10,000 samples for it), so in lockstep the nodes of a step get
#: the CPU first and it writes while they wait for each other (tools/stack_ab.py measures it).
RECORDER_NICE = 5
EXIT_INTERRUPTED = {signal.SIGINT: 130, signal.SIGTERM: 143}
#: Participant id of the first restarted node, counting down: the top of the range 0-31 that
#: rmw_fastrtps announces to on localhost, clear of the ids taken in start order from 0.
#: RESTART_PROFILE: that id, and UDP on 127.0.0.1 only (no shared memory, no multicast).
RESTART_PARTICIPANT_ID = 31
#: Added to the stack's profile (uav_mpc_ros.interfaces.dds_profile) for a restarted node.
RESTART_PROFILE = """  <transport_descriptors>
    <transport_descriptor>
      <transport_id>loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="uav_mpc_restarted" is_default_profile="true">
    <rtps>
      <participantID>{}</participantID>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports><transport_id>loopback_udp</transport_id></userTransports>
      <builtin>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
"""


def restart_profile(participant_id: int, lockstep: bool = False) -> str:
    """The Fast DDS profile of a restarted node: the stack's (a lockstep stack's: ``lockstep``,
    uav_mpc_ros.interfaces.dds_profile_text), on loopback UDP with its own id."""
    stack = ifc.dds_profile_text(lockstep)
    return stack[: stack.rindex("</profiles>")] + RESTART_PROFILE.format(participant_id)


def executable(package: str, name: str) -> Path:
    path = ifc.package_prefix(package) / "lib" / package / name
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(
            f"{path}: executable of {package} not installed (run `make setup`)"
        )
    return path


def ros_environment(log_dir: Path) -> dict[str, str]:
    """The environment of this process and its nodes: loopback, one domain, logs in log_dir."""
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONUNBUFFERED": "1",
           "ROS_DOMAIN_ID": domain_id(),
           "ROS_LOG_DIR": os.environ.get("ROS_LOG_DIR") or str(log_dir / "ros"),
           LAUNCHER_PID_ENV: str(os.getpid())}
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(
        prefixes if sys.prefix in prefixes else [sys.prefix, *prefixes]
    )
    return env


@dataclass
class NodeProcess:
    name: str
    popen: subprocess.Popen
    log: Path
    command: list[str]
    env: dict[str, str]
    restarts: int = 0

    def tail(self, lines: int = 15) -> str:
        text = self.log.read_text(errors="replace").splitlines() if self.log.exists() else []
        return "\n".join("    " + line for line in text[-lines:])

    def restarted(self, participant_id: int) -> "NodeProcess":
        """The same node in a fresh process with its own Fast DDS participant id.

        It logs into <name>.<restarts>.log.
        """
        n = self.restarts + 1
        log = self.log.with_name(f"{self.log.stem}.{n}.log")  # a fleet UAV's: <id>.<name>
        profile = log.with_suffix(".fastdds.xml")
        lockstep = Path(self.env.get(ifc.DDS_PROFILE_ENV, "")).name == ifc.LOCKSTEP_PROFILE
        profile.write_text(restart_profile(participant_id, lockstep))
        env = {
            **self.env,
            ifc.DDS_PROFILE_ENV: str(profile),
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT",
        }  # the profile's loopback UDP, no SHM
        return NodeProcess(
            self.name, _spawn(self.command, env, log), log, self.command, self.env, n
        )


def _spawn(command: list[str], env: dict, log: Path) -> subprocess.Popen:
    with open(log, "wb") as out:
        return subprocess.Popen(
            command,
            env={**os.environ, **env},
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )


def start_node(
    package: str, exe: str, name: str, params: dict, log_dir: Path, env: dict,
    namespace: str = "/", uav: str | None = None, named: bool = True,
) -> NodeProcess:
    """Start one node in its own session in ``namespace``, output into log_dir/<name>.log.

    ``uav``: a fleet UAV's node, in ``/<namespace>/<uav>`` on the world's clock, scenario and
    enemy picture (uav_mpc_ros.interfaces.fleet_arguments), logging into <uav>.<name>.log.
    ``named``: renamed ``name`` (``__node``); a process of several nodes keeps their names.
    """
    where = (ifc.namespace_arguments(namespace) if uav is None
             else ifc.fleet_arguments(uav, namespace))
    rename = ["-r", f"__node:={name}"] if named else []  # not: a process of several nodes
    args = [str(executable(package, exe)), "--ros-args", *rename, *where]
    if "ROS_SECURITY_KEYSTORE" in env:
        args += ["--enclave", security.enclave(name)]
    config = ifc.package_share("uav_mpc_bringup") / "config" / "mission.yaml"
    args += ["--params-file", str(config)]
    for key, value in params.items():
        args += ["-p", f"{key}:={json.dumps(value) if isinstance(value, bool) else value}"]
    label = name if uav is None else f"{uav}/{name}"
    log = log_dir / f"{label.replace('/', '.')}.log"
    return NodeProcess(label, _spawn(args, env, log), log, args, env)


def stop_nodes(nodes: list[NodeProcess]) -> None:
    """SIGINT each node's process group, then SIGTERM, then SIGKILL, waiting between; reap all."""
    for sig, grace in (
        (signal.SIGINT, STOP_GRACE_S[0]),
        (signal.SIGTERM, STOP_GRACE_S[1]),
        (signal.SIGKILL, 5.0),
    ):
        alive = [n for n in nodes if n.popen.poll() is None]
        for n in alive:
            try:
                os.killpg(n.popen.pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + grace
        for n in alive:
            try:
                n.popen.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
    for n in nodes:  # a node's own children, if it left any in its group
        try:
            os.killpg(n.popen.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


@dataclass
class MissionWatch:
    """What the launcher follows of the mission: latest status, the end, last stamps heard."""

    status: object = None
    end_stamp: int | None = None
    latest: dict[str, int] = field(default_factory=dict)
    uavs: tuple[str, ...] = ()  # a fleet's ids: each UAV's last estimate is waited for too

    def followed(self) -> tuple[str, ...]:
        """The topics whose last stamps tell that the last step is recorded."""
        if not self.uavs:
            return (ifc.ODOM, ifc.ESTIMATE, ifc.ENEMIES)
        return (ifc.ENEMIES, *(f"{i}/{t}" for i in self.uavs for t in (ifc.MISSION, ifc.ESTIMATE)))

    def listeners(self) -> dict:
        from rclpy.serialization import deserialize_message

        from .recorder import message_class

        status_class = message_class(ifc.TOPICS[ifc.MISSION])

        def follow(topic):
            def on_message(data: bytes) -> None:
                stamp = ifc.header_stamp_ns(data)  # the status alone is read whole
                self.latest[topic] = max(stamp, self.latest.get(topic, stamp))
                if topic == ifc.MISSION:
                    self.status = msg = deserialize_message(data, status_class)
                    if msg.state != msg.RUNNING:
                        self.end_stamp = stamp
            return on_message

        return {t: follow(t) for t in (ifc.MISSION, *self.followed())}

    def complete(self) -> bool:
        """The end was announced and the last step's state, estimate and platforms recorded
        (a fleet: every UAV's estimate of its last status)."""
        if self.end_stamp is None or self.latest.get(ifc.ENEMIES, -1) < self.end_stamp:
            return False
        if not self.uavs:
            return all(self.latest.get(t, -1) >= self.end_stamp for t in (ifc.ODOM, ifc.ESTIMATE))
        return all(self.latest.get(f"{i}/{ifc.ESTIMATE}", -1)
                   >= self.latest.get(f"{i}/{ifc.MISSION}", 0) for i in self.uavs)


class Interrupted:
    """SIGINT/SIGTERM handlers that only note the signal, restored on exit."""

    def __init__(self):
        self.signal: int | None = None
        self.previous = {}

    def __enter__(self):
        for sig in EXIT_INTERRUPTED:
            self.previous[sig] = signal.signal(sig, self.note)
        return self

    def note(self, sig, frame) -> None:
        self.signal = sig

    def __exit__(self, *exc):
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)


def aircraft(log: MissionLog, scenario: Scenario) -> None:
    """The plant's part of a recorded mission: its name, the planner's disturbance bound, and
    each row's airspeed (the odometry's ground velocity less the scenario's steady wind).
    """
    flown = flown_scenario(scenario)
    log.plant, log.disturbance_bound = plant_name(scenario), flown.disturbance_bound
    wx, wy = flown.wind.velocity
    for r in log.trajectory:
        r["airspeed_mps"] = float(np.hypot(r["vx"] - wx, r["vy"] - wy))


def run_mission(scenario: Scenario, mode: str, out: Path, realtime: bool = False,
                foxglove_port: int | None = None, step_timeout: float | None = None,
                keystore: str | None = None, namespace: str = "/", compose: bool = False) -> int:
    """Fly ``scenario`` through the stack with planner ``mode``; recording and outputs in ``out``.

    ``foxglove_port``: also serve the stack's topics live to Foxglove on that port
    (uav_mpc_bringup.foxglove_bridge; 0: any free port, printed).

    Returns the exit status: 0 when the mission ran to its end (target or max_time), 1 when a
    node died or the nodes did not start, 130/143 when interrupted by SIGINT/SIGTERM.
    ``keystore``: run under SROS2 (:mod:`.security`); raises SecurityUnavailable, before anything
    starts, where that cannot be honoured. ``compose``: the simulator and the enemy node in
    one process, the (each fleet UAV's) estimator and planner in one (:func:`start_nodes`).
    ``namespace``: the stack's (module docstring); raises ValueError naming the problem if it
    is not a valid ROS namespace, or if given with
    ``keystore`` (the SROS2 policy grants the root namespace's names only), and ``compose``
    with ``keystore`` (it has an enclave per node process).
    """
    namespace = ifc.namespace_of(namespace)
    if keystore and (namespace != "/" or scenario.is_fleet):
        what = f"--namespace {namespace}" if namespace != "/" else "a fleet (its UAVs' /<id>)"
        raise ValueError(f"--secure with {what}: the SROS2 policy "
                         "(docker/sros2_policy.xml) grants the root namespace's names only")
    if keystore and compose:
        raise ValueError("--secure with --compose: the SROS2 policy (docker/sros2_policy.xml) "
                         "has an enclave per node process, none for two nodes in one")
    secure = security.prepare(keystore) if keystore else {}
    out = Path(out)
    log_dir = out / "logs"
    log_dir.mkdir(parents=True, exist_ok=True)
    env = {**ros_environment(log_dir), **ifc.stack_profile_env(log_dir, realtime), **secure}
    os.environ.update(env)
    bag = out / "recording.mcap"
    print(
        f"uav-mpc launch: {scenario.name}, mode {mode}, "
        f"{'real time' if realtime else 'lockstep on ' + ifc.resolve(ifc.CLOCK, namespace)}, "
        f"namespace {namespace}, ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}",
        flush=True,
    )
    views.write_views(scenario, out, namespace)  # to open while it flies
    foreign: dict[str, int] = {}
    with Interrupted() as interrupted:
        reason, code = _fly(scenario, mode, realtime, bag, log_dir, env, interrupted,
                            foxglove_port, foreign, step_timeout, namespace, compose)
    return write_mission_files(scenario, bag, out, reason, code, foreign, log_dir)


def write_mission_files(scenario: Scenario, bag: Path, out: Path, reason: str | None, code: int,
                        foreign: dict, log_dir: Path | None) -> int:
    """Write the mission's outputs from its recording ``bag`` into ``out`` and print its summary:
    trajectory.csv, enemies.csv, summary.json and mission.png (a fleet's: :func:`_fleet_outputs`).

    ``reason``: the early end (None: the mission ran to its end), ``code`` the exit status so far,
    ``foreign``: messages from outside the stack, by topic. Returns the exit status (1 if no step
    was recorded). ``uav-mpc launch`` and the launch file's recorder node
    (uav_mpc_bringup.recorder_node) both end this way.
    """
    if scenario.is_fleet:
        return _fleet_outputs(scenario, bag, out, reason, code, foreign, log_dir)
    from .recording import mission_log

    log = mission_log(bag, end_reason=reason)
    if not log.trajectory:
        print(f"no mission step was recorded ({reason}); recording: {bag}", file=sys.stderr)
        return code or 1
    log.enemies = true_enemy_rows(scenario, log.trajectory)  # the truth, not what was published
    log.foreign_messages = foreign
    aircraft(log, scenario)
    if foreign or log.rejected_commands:
        print(f"refused: {sum(log.rejected_commands.values())} commands "
              f"{log.rejected_commands or ''}; "
              f"not recorded, from outside the stack: {foreign}", file=sys.stderr, flush=True)
    summary = write_outputs(log, out, scenario)
    print(
        json.dumps(
            {
                k: summary[k]
                for k in (
                    "scenario",
                    "mode",
                    "seed",
                    "reached_target",
                    "time_s",
                    "min_clearance_m",
                    "violation_steps",
                    "infeasible_steps",
                    "end_reason",
                )
            }
        )
    )
    print(_where(bag, out, log_dir), flush=True)
    return code


def _where(bag: Path, out: Path, log_dir: Path | None) -> str:
    """The lines naming the recording, the summary, the plot and the nodes' logs."""
    logs = log_dir or os.environ.get("ROS_LOG_DIR") or "~/.ros/log"
    return (f"recording: {bag}\nsummary:   {out / 'summary.json'}\n"
            f"plot:      {out / 'mission.png'}\nlogs:      {logs}")


def _fleet_outputs(scenario: Scenario, bag: Path, out: Path, reason: str | None, code: int,
                   foreign: dict, log_dir: Path | None) -> int:
    """Write a fleet's outputs from its recording; print its summary, real-time factor and
    each planner's step time. Returns the exit status."""
    from .recording import fleet_log

    log = fleet_log(bag, scenario, end_reason=reason)
    if not any(u.trajectory for u in log.uavs.values()):
        print(f"no mission step was recorded ({reason}); recording: {bag}", file=sys.stderr)
        return code or 1
    for i, uav in enumerate(log.uavs.values()):
        uav.foreign_messages = foreign if i == 0 else {}
        aircraft(uav, scenario.member(i))
    if foreign or any(u.rejected_commands for u in log.uavs.values()):
        print(f"refused commands: {log.uavs[scenario.members[0].id].rejected_commands}; "
              f"not recorded, from outside the stack: {foreign}", file=sys.stderr, flush=True)
    summary = write_fleet_outputs(log, out, scenario)
    print(json.dumps({k: summary[k] for k in ("scenario", "mode", "seed", "all_reached",
                                              "min_separation_m", "arrival_spread_s",
                                              "separation_violations", "min_clearance_m",
                                              "violation_steps")}))
    print(fleet_timing(log), flush=True)
    print(_where(bag, out, log_dir), flush=True)
    return code


def fleet_timing(log) -> str:
    """The fleet's real-time factor (the longest UAV's mission time over its wall time) and each
    planner's step time p50 / p99 (ms, of the solve_ms it recorded), as lines of text."""
    longest = max(log.uavs.values(), key=lambda u: u.time_s)
    lines = [f"fleet of {len(log.uavs)}: real-time factor "
             f"{longest.stack.get('real_time_factor')} (mission {longest.time_s:g} s in "
             f"{longest.stack.get('wall_time_s')} s of wall time)"]
    for uav_id, uav in log.uavs.items():
        ms = np.array([r["solve_ms"] for r in uav.trajectory
                       if np.isfinite(r.get("solve_ms", np.nan))], float)
        p50, p99 = (np.percentile(ms, (50, 99)) if ms.size else (np.nan, np.nan))
        lines.append(f"  {uav_id}: planner step p50 {p50:.2f} ms, p99 {p99:.2f} ms, "
                     f"{ms.size} steps, {uav.stack.get('safe_command_steps')} on the safe command")
    return "\n".join(lines)


def _chained(*listeners: dict) -> dict:
    """Topic -> one function calling every given listener of that topic, in order.

    A listener that raises does not keep the message from the next ones; the first exception
    is raised again after them (the recorder logs and counts it).
    """
    def calling(fns: list[Callable[[bytes], None]]) -> Callable[[bytes], None]:
        def call(data: bytes) -> None:
            error = None
            for f in fns:
                try:
                    f(data)
                except Exception as exc:  # the others still get it (docstring)
                    error = error or exc
            if error is not None:
                raise error
        return call

    topics = dict.fromkeys(t for ls in listeners for t in ls)
    return {t: calling([ls[t] for ls in listeners if t in ls]) for t in topics}


def stack_parameters(scenario: Scenario, mode: str, realtime: bool, namespace: str = "/",
                     step_timeout: float | None = None) -> dict[str, dict]:
    """The parameters of each node of ``scenario``'s stack (by node name) as the launcher starts
    them: the mission waits for ``sim/start`` (the recorder's call); a fleet UAV's nodes trust
    the world's simulator and enemy node."""
    # on /clock in lockstep: the nodes that say so (uav_mpc_ros.stack.NODES); the scenario
    # goes to /sim alone
    clock = {n.name: {"use_sim_time": n.on_clock and not realtime} for n in NODES}
    timeout = {} if step_timeout is None else {"step_timeout": step_timeout}
    params = {
        "sim": {"scenario": str(Path(scenario.path).resolve()), "realtime": realtime,
                "autostart": False, **timeout},
        "enemy": clock["enemy"],
        "estimator": clock["estimator"],
        "planner": {**clock["planner"], "mode": mode},
    }
    if scenario.is_fleet:
        world = {f"source_{r}": ifc.resolve(r, namespace) for r in ("sim", "enemy")}
        params["estimator"] = {**params["estimator"], "source_sim": world["source_sim"]}
        params["planner"] = {**params["planner"], **world}
    return params


def start_nodes(scenario: Scenario, params: dict[str, dict], log_dir: Path, env: dict,
                namespace: str = "/", compose: bool = False) -> list[NodeProcess]:
    """Start the stack's nodes (uav_mpc_ros.stack.NODES; a fleet's estimator and planner once
    per UAV) with ``params`` (:func:`stack_parameters`), printing each one's pid and log.

    ``compose``: the simulator and the enemy node in one process (stack.WORLD, named
    ``world``, given the simulator's parameters), and the (each fleet UAV's) estimator and
    planner in one (stack.COMPOSED, named ``uav``, a fleet's ``<id>/uav``, given both nodes'
    parameters: they agree on those they share)."""
    uavs = tuple(u.id for u in scenario.members) if scenario.is_fleet else ()
    specs = list(NODES)
    if compose:
        specs = [WORLD, COMPOSED]
        params = {**params, WORLD.name: params["sim"],
                  COMPOSED.name: {k: v for n in ifc.UAV_NODES for k, v in params[n].items()}}
    nodes = []
    for spec in specs:
        per_uav = uavs and (spec.name in ifc.UAV_NODES or spec is COMPOSED)
        for uav in (uavs if per_uav else (None,)):
            nodes.append(start_node(spec.package, spec.executable, spec.name,
                                    params[spec.name], log_dir, env, namespace, uav,
                                    named=spec not in (COMPOSED, WORLD)))
            print(f"  {ifc.resolve(nodes[-1].name, namespace):<20} "
                  f"pid {nodes[-1].popen.pid:<7} log {nodes[-1].log}", flush=True)
    return nodes


def _fly(scenario: Scenario, mode: str, realtime: bool, bag: Path, log_dir: Path, env: dict,
         interrupted: Interrupted, foxglove_port: int | None, foreign: dict,
         step_timeout: float | None, namespace: str, compose: bool = False
         ) -> tuple[str | None, int]:
    """Start the recorder's node, then the stack's nodes, and record until the mission ends
    (:func:`record`). Returns (the early end reason or None, the exit status)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    secure = "ROS_SECURITY_KEYSTORE" in env
    enclave = ["--enclave", security.enclave("recorder")] if secure else []
    ifc.use_dds_profile()  # the recorder's participant, and the nodes' (their environment)
    rclpy.init(args=["--ros-args", *ifc.namespace_arguments(namespace), *enclave],
               signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("recorder")

    def start_stack() -> list[NodeProcess]:
        return start_nodes(scenario, stack_parameters(scenario, mode, realtime, namespace,
                                                      step_timeout), log_dir, env, namespace,
                           compose)

    return record(node, scenario, mode, realtime, bag, interrupted, foreign, foxglove_port,
                  start_stack)


def record(node, scenario: Scenario, mode: str, realtime: bool, bag: Path,
           interrupted: Interrupted, foreign: dict, foxglove_port: int | None = None,
           start_stack: Callable[[], list[NodeProcess]] = list) -> tuple[str | None, int]:
    """Record the stack's topics into ``bag`` with ``node`` (named ``recorder``, in the stack's
    namespace) until the mission ends, an owned node dies or a signal comes (``interrupted``).

    Returns (the early end reason or None, the exit status); ``foreign`` gets the messages from
    outside the stack, by topic. ``start_stack`` starts the nodes this process owns (stopped in
    the end; the launch file's recorder node owns none: launch does). The node spins in a thread
    of its own; this thread starts the mission (``sim/start``) once every stack topic is
    recorded, watches the processes, the signals and the mission, and in the end stops the
    nodes and closes the file once the recorder has taken everything queued. rclpy is shut
    down on return.
    """
    import rclpy
    from std_srvs.srv import Trigger

    from .bag import write_metadata
    from .recorder import Recorder, typestore
    from .recording import METADATA

    uavs = tuple(u.id for u in scenario.members) if scenario.is_fleet else ()
    watch = MissionWatch(uavs=uavs)
    meta = {
        "scenario": scenario.name,
        "scenario_path": str(Path(scenario.path).resolve()),
        "scenario_yaml": Path(scenario.path).read_text(),
        "mode": mode,
        "seed": str(scenario.seed),
        "dt": repr(scenario.planner.dt),
        "realtime": str(realtime).lower(),
        "namespace": node.get_namespace(),
    }
    bridge = None
    if foxglove_port is not None:
        from .foxglove_bridge import FoxgloveBridge

        bridge = FoxgloveBridge(node, typestore(), port=foxglove_port,
                                topics=ifc.fleet_topics(list(uavs)) if uavs else None)
        print(f"  Foxglove live view: {bridge.url} (Open connection -> Foxglove WebSocket)",
              flush=True)
    listeners = _chained(watch.listeners(), bridge.listeners() if bridge else {})
    recorder = Recorder(node, bag, METADATA, meta, listeners, uavs=uavs)
    start = node.create_client(Trigger, ifc.START)
    spinning.without_event_handlers(node)
    stop_spinning = spinning.spin_in_thread(node, "recorder", nice=RECORDER_NICE)
    nodes: list[NodeProcess] = []
    try:
        nodes.extend(start_stack())
        return _watch(nodes, recorder, start, watch, interrupted)
    finally:
        # Let the recorder take what the nodes sent before they go (a sample in a dead writer's
        # shared memory is lost, and one whose publisher the graph has not named yet is never
        # written once it has gone), stop them, and take what came during the shutdown.
        recorder.settle()
        recorder.drain(limit_s=1.0)
        stop_nodes(nodes)
        recorder.drain()
        stop_spinning()
        foreign.update(recorder.foreign())
        if recorder.listener_errors():  # the messages were recorded all the same
            print("warning: the launcher's listeners raised on recorded messages: "
                  f"{recorder.listener_errors()} (by topic)", file=sys.stderr, flush=True)
        recorder.close()
        write_metadata(bag, {k: v for k, v in meta.items() if k != "scenario_yaml"})
        if bridge is not None:
            bridge.stop()
        node.destroy_node()
        rclpy.try_shutdown()


def _watch(nodes: list[NodeProcess], recorder, start, watch: MissionWatch,
           interrupted: Interrupted) -> tuple[str | None, int]:
    """Start the mission once the recorder is ready (:meth:`.recorder.Recorder.ready`); wait for
    end, dead node or signal."""
    from std_srvs.srv import Trigger

    started_at = time.monotonic()
    start_call = None
    next_progress = started_at + PROGRESS_PERIOD_S
    final_deadline = None
    while True:
        time.sleep(WATCH_PERIOD_S)
        if interrupted.signal is not None:
            name = signal.Signals(interrupted.signal).name
            return f"interrupted ({name})", EXIT_INTERRUPTED[interrupted.signal]
        for i, n in enumerate(nodes):
            if n.popen.poll() is None or watch.complete():
                continue
            reason = f"/{n.name} exited with code {n.popen.returncode}"
            role = n.name.rsplit("/", 1)[-1]  # a fleet UAV's node: <id>/<name>
            if start_call is None or role not in RESTARTABLE or n.restarts >= MAX_RESTARTS:
                print(
                    f"aborted: {reason}; last lines of {n.log}:\n{n.tail()}",
                    file=sys.stderr,
                    flush=True,
                )
                return f"aborted: {reason}", 1
            nodes[i] = n.restarted(RESTART_PARTICIPANT_ID - sum(m.restarts for m in nodes))
            print(
                f"{reason}: restarted it ({nodes[i].restarts} of at most {MAX_RESTARTS}), pid "
                f"{nodes[i].popen.pid}, log {nodes[i].log}; "
                "the simulator flies on its safe command meanwhile",
                file=sys.stderr,
                flush=True,
            )
        if start_call is None:
            if recorder.ready() and start.service_is_ready():
                start_call = start.call_async(Trigger.Request())
            elif time.monotonic() - started_at > STARTUP_TIMEOUT_S:
                reason = f"aborted: the nodes did not come up within {STARTUP_TIMEOUT_S:.0f} s"
                print(reason, file=sys.stderr, flush=True)
                return reason, 1
            continue
        if watch.end_stamp is not None:
            final_deadline = final_deadline or time.monotonic() + FINAL_GRACE_S
            if watch.complete() or time.monotonic() > final_deadline:
                st = watch.status
                print(
                    f"mission ended at t = {st.time_s:g} s (step {st.step}): {st.message}",
                    flush=True,
                )
                return None, 0
        elif time.monotonic() > next_progress and watch.status is not None:
            next_progress += PROGRESS_PERIOD_S
            print(f"  t = {watch.status.time_s:g} s (step {watch.status.step})", flush=True)
