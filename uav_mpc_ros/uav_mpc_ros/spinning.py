"""How a node of the stack runs: its process (:func:`run_node`) and its callbacks (:func:`spin`,
rclpy's EventsExecutor, around its faults).

A lockstep step is a chain of wake-ups: simulator -> estimator -> planner -> simulator, with
the enemy node and the recorder beside them. rclpy's default SingleThreadedExecutor rebuilds
its wait set in Python at every wake-up, the largest part of a node's CPU per step. The
EventsExecutor of ``rclpy.experimental`` (C++, rclpy >= 7) reacts to each event as it comes
instead: a lockstep mission runs faster, with a shorter fix-to-command latency and less CPU in
the recorder (docs/performance.md).

rclpy 7.1.5's EventsExecutor (the Jazzy wheels) has three faults, each shown with a minimal
node of nothing of ours, and each avoided here:

- ``spin()``, and ``spin_until_future_complete`` without a timeout, run no callback at all
  (timers, subscriptions, services) and ignore SIGTERM. ``spin_once`` with a timeout runs them:
  :func:`spin` calls it in a loop.
- A subscription whose callback takes the message info, ``callback(msg, info)``, fails with
  ``SystemError: null argument to internal routine`` at every sample. The stack's inputs are
  uav_mpc_ros.guarded waitables, which take their own samples with their info (the
  recorder's too, uav_mpc_bringup.recorder); the nodes' other subscriptions take the message
  alone.
- An exception raised from a callback is logged FATAL before it propagates. A node that ends
  normally calls :func:`finish` instead of raising.

A fourth fault is the signal handler's: rclpy's own (``rclpy.init``'s default) shuts the
context down from a thread of its own at SIGINT/SIGTERM, while the executor may be running a
callback. That callback then fails on its next publish, and the executor's handling of that
exception segfaults now and then (in ``spin_once``, under load). A node process therefore
handles the signals itself (:func:`run_node`): the handler only asks :func:`spin` to stop
(:func:`finish`), the running callback completes, the executor's callbacks are taken off the
node's entities, and then the node is destroyed and rclpy shut down, all in the main thread.
"""

from __future__ import annotations

import os
import sys
import threading
import weakref
from typing import Any, Callable

from .interfaces import StartupError, use_dds_profile
from .stack import LAUNCHER_PID_ENV

#: spin_once's timeout (s): how long a turn may wait for an event. Events and shutdown end a
#: turn at once; the timeout avoids the blocking call that runs no callback (above), and bounds
#: how long a stop request waits on an idle node: Python runs a signal's handler in the main
#: thread between two bytecodes, so not before the turn blocked in C++ ends.
TURN_TIMEOUT_S = 0.1

_finished: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # node -> finish text


def _executor(node, *others):
    """An EventsExecutor on ``node``'s context, serving ``node`` and ``others`` (of the same
    context)."""
    from rclpy.experimental import EventsExecutor

    executor = EventsExecutor(context=node.context)
    for n in (node, *others):
        executor.add_node(n)
    return executor


def finish(node, text: str | None) -> None:
    """End :func:`spin` of ``node`` normally once the running callback returns (it returns
    ``text``); safe to call from a signal handler."""
    _finished[node] = text


def spin(node, *others) -> str | None:
    """Run ``node``'s callbacks on an EventsExecutor until a callback (or a signal handler)
    calls :func:`finish`, or the context shuts down, as ``rclpy.spin`` would; then take the
    executor's callbacks off the node's entities (``executor.shutdown()``), while they live.

    ``others``: further nodes of the same context served by the same executor (one process,
    several nodes: a composed fleet UAV); :func:`finish` of any of them ends the spin.

    Returns:
        The text given to :func:`finish`.

    Raises:
        ExternalShutdownException: the context was shut down; whatever a callback raised.
    """
    nodes = (node, *others)
    executor = _executor(*nodes)
    try:
        while not any(n in _finished for n in nodes):
            executor.spin_once(timeout_sec=TURN_TIMEOUT_S)
    finally:
        executor.shutdown()
    return next(_finished.pop(n) for n in nodes if n in _finished)


def spin_in_thread(node, name: str, nice: int = 0) -> Callable[[], None]:
    """Run ``node``'s callbacks on an EventsExecutor in a daemon thread ``name``, while the
    calling thread goes on (the launcher's recorder).

    ``nice``: added to the thread's niceness (Linux: a thread's own; elsewhere ignored), so that
    the processes it only listens to get the CPU first.

    Returns:
        A function that stops the thread (after the callback running, if any) and joins it.
    """
    from rclpy.task import Future

    executor = _executor(node)
    stop = Future()

    def run() -> None:
        if nice and sys.platform.startswith("linux"):
            tid = threading.get_native_id()
            os.setpriority(os.PRIO_PROCESS, tid, min(19, os.getpriority(os.PRIO_PROCESS, tid)
                                                     + nice))
        while not stop.done():
            executor.spin_until_future_complete(stop, timeout_sec=TURN_TIMEOUT_S)

    thread = threading.Thread(target=run, name=name, daemon=True)
    thread.start()

    def stop_and_join() -> None:
        stop.set_result(True)
        thread.join()

    return stop_and_join


# --- a node's process -----------------------------------------------------------------------

#: A directory: each node run by :func:`run_node` profiles its spin (cProfile on the main
#: thread's CPU time, ``time.thread_time``) and writes ``<namespace>.<node>.<pid>.prof`` there.
PROFILE_ENV = "UAV_MPC_PROFILE"


def profiled(node, *others) -> str | None:
    """:func:`spin` under cProfile, counting the CPU time of this thread (PROFILE_ENV)."""
    import cProfile
    import time
    from pathlib import Path

    out = Path(os.environ[PROFILE_ENV])
    out.mkdir(parents=True, exist_ok=True)
    name = node.get_fully_qualified_name().strip("/").replace("/", ".")
    profile = cProfile.Profile(time.thread_time)
    try:
        return profile.runcall(spin, node, *others)
    finally:
        profile.dump_stats(out / f"{name}.{os.getpid()}.prof")

def _die_with_launcher() -> None:
    """With LAUNCHER_PID_ENV set (uav_mpc_ros.stack), die with the launcher (SIGTERM)."""
    pid = os.environ.get(LAUNCHER_PID_ENV)
    if not pid or not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    PR_SET_PDEATHSIG = 1
    ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != int(pid):  # the launcher died before prctl took effect
        sys.exit(1)


def without_event_handlers(node) -> None:
    """Remove the QoS event handlers rclpy gives each of ``node``'s publishers and subscriptions.

    rclpy attaches two by default to every endpoint (they log an incompatible QoS or type of a
    peer): waitables the default executor visits at every wake-up. A node of the stack has 10-20
    endpoints and wakes several times per lockstep step; these visits are the largest part of
    the default executor's overhead (the events executor, uav_mpc_ros.spinning, serves a
    waitable only when it has an event, but a node spun otherwise still pays them). The stack's
    inputs (uav_mpc_ros.guarded) never had them; a peer with an incompatible QoS is still
    reported by its own side (``ros2 topic echo`` warns). Call it once the node has made its
    endpoints; endpoints made later keep theirs.
    """
    for endpoint in (*node.publishers, *node.subscriptions):
        for handler in endpoint.event_handlers:
            node.remove_waitable(handler)
            handler.destroy()
        endpoint.event_handlers = []


def run_node(factory: Callable[[], Any], argv: list[str] | None = None,
             *others: Callable[[], Any]) -> int:
    """Init rclpy, build the node, spin it (uav_mpc_ros.spinning) until SIGINT/SIGTERM or its
    ``finish`` (the text is printed); exit 0, or 2 if it cannot start.

    ``others``: the factories of further nodes built after it in the same process and spun by
    the same executor (:func:`spin`), destroyed in the reverse order.

    The signals are this function's, not rclpy's (``SignalHandlerOptions.NO``; why: the
    spinning module): while the node is being built, SIGINT or SIGTERM raise KeyboardInterrupt;
    once it spins, they end the spin after the running callback (also in a process started
    with SIGINT ignored, e.g. in the background of a non-interactive shell). Then, in this
    order, the executor lets go of the node, the node is destroyed and rclpy shut down. Once
    stopping, further SIGINT/SIGTERM (``ros2 launch`` and the terminal both send one) are
    ignored, so cleanup never ends in a traceback.

    A bad parameter or a conflicting scenario (StartupError, mission_scenario.ScenarioConflict)
    prints ``error: <reason>`` and exits 2, at start-up or later. A callback that finds the
    context shut down under it (someone called ``rclpy.shutdown()``) fails on its next publish:
    that is the shutdown, not a failure of the node, and it exits 0.

    Once the node is built, everything made so far (modules, the scenario, the planner) is
    moved out of the garbage collector's reach (``gc.freeze``): it lives as long as the
    process, and a full collection does not walk it. In a planner node at the end of
    thesis-7.1, a full collection takes 56.5 ms without the freeze and 0.25 ms with it; one
    that falls due during a mission holds a lockstep step that long.
    """
    import gc
    import signal

    import rclpy
    from rclpy._rclpy_pybind11 import RCLError
    from rclpy.executors import ExternalShutdownException
    from rclpy.signals import SignalHandlerOptions

    spinning = None  # the first node, once they may spin
    built: list = []  # every node built so far

    def on_signal(signum: int, frame) -> None:
        if spinning is None:
            raise KeyboardInterrupt  # still building the node: none of its callbacks runs yet
        finish(spinning, None)

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, on_signal)
    _die_with_launcher()
    use_dds_profile()
    rclpy.init(args=sys.argv if argv is None else argv,
               signal_handler_options=SignalHandlerOptions.NO)
    code = 0
    try:
        for make in (factory, *others):
            built.append(make())
            without_event_handlers(built[-1])
        gc.freeze()  # the start-up's objects (docstring)
        spinning = built[0]
        text = (profiled if os.environ.get(PROFILE_ENV) else spin)(*built)
        if text is not None:
            print(text, flush=True)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        if rclpy.ok():  # the context is still valid: a real failure of the node
            raise
    except StartupError as exc:  # a ScenarioConflict (mission_scenario) is one too
        print(f"error: {exc}", file=sys.stderr, flush=True)
        code = 2
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
        for n in reversed(built):
            n.destroy_node()
        rclpy.try_shutdown()
    return code
