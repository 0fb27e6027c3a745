"""How the stack's nodes run their callbacks: rclpy's EventsExecutor, around its faults.

A lockstep step is a chain of wake-ups: simulator -> estimator -> planner -> simulator, with
the enemy node and the recorder beside them. rclpy's default SingleThreadedExecutor rebuilds
its wait set in Python at every wake-up, the largest part of a node's CPU per step. The
EventsExecutor of ``rclpy.experimental`` (C++, rclpy >= 7) reacts to each event as it comes
instead: a lockstep mission runs faster, with a shorter fix-to-command latency and less CPU in
the recorder (docs/performance.md).

rclpy 7.1.5's EventsExecutor (the Jazzy wheels) has three faults, each shown with a minimal
node of nothing of ours, and each avoided here:

- ``spin()``, and ``spin_until_future_complete`` without a timeout, run no callback at all
  (timers, subscriptions, services) and ignore SIGTERM. ``spin_once`` with a timeout runs them,
  and returns at SIGINT/SIGTERM: :func:`spin` calls it in a loop.
- A subscription whose callback takes the message info, ``callback(msg, info)``, fails with
  ``SystemError: null argument to internal routine`` at every sample. The stack's inputs are
  uav_mpc_ros.guarded waitables, which take their own samples with their info (the
  recorder's too, uav_mpc_bringup.recorder); the nodes' other subscriptions take the message
  alone.
- An exception raised from a callback is logged FATAL before it propagates. A node that ends
  normally calls :func:`finish` instead of raising.

A fourth fault is the signal handler's: rclpy's own (``rclpy.init``'s default) shuts the context
down from a thread of its own at SIGINT/SIGTERM, while the executor may be running a callback.
That callback then fails on its next publish, and the executor's handling of that exception
segfaults now and then (in ``spin_once``, under load: the stack's nodes when their launcher was
killed, 5 of 6 missions). A node process therefore handles the signals itself
(uav_mpc_ros.interfaces.run_node): the handler only asks :func:`spin` to stop (:func:`finish`),
the running callback completes, the executor's callbacks are taken off the node's entities,
and then the node is destroyed and rclpy shut down, all in the main thread.
"""

from __future__ import annotations

import threading
import weakref
from typing import Callable

#: spin_once's timeout (s): how long a turn may wait for an event. Events and shutdown end a
#: turn at once; the timeout avoids the blocking call that runs no callback (above), and bounds
#: how long a stop request waits on an idle node: Python runs a signal's handler in the main
#: thread between two bytecodes, so not before the turn blocked in C++ ends.
TURN_TIMEOUT_S = 0.1

_finished: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # node -> finish text


def _executor(node):
    """An EventsExecutor on ``node``'s context, serving ``node``."""
    from rclpy.experimental import EventsExecutor

    executor = EventsExecutor(context=node.context)
    executor.add_node(node)
    return executor


def finish(node, text: str | None) -> None:
    """End :func:`spin` of ``node`` normally once the running callback returns (it returns
    ``text``); safe to call from a signal handler."""
    _finished[node] = text


def spin(node) -> str | None:
    """Run ``node``'s callbacks on an EventsExecutor until a callback (or a signal handler)
    calls :func:`finish`, or the context shuts down, as ``rclpy.spin`` would; then take the
    executor's callbacks off the node's entities (``executor.shutdown()``), while they live.

    Returns:
        The text given to :func:`finish`.

    Raises:
        ExternalShutdownException: the context was shut down; whatever a callback raised.
    """
    executor = _executor(node)
    try:
        while node not in _finished:
            executor.spin_once(timeout_sec=TURN_TIMEOUT_S)
    finally:
        executor.shutdown()
    return _finished.pop(node)


def spin_in_thread(node, name: str) -> Callable[[], None]:
    """Run ``node``'s callbacks on an EventsExecutor in a daemon thread ``name``, while the
    calling thread goes on (the launcher's recorder).

    Returns:
        A function that stops the thread (after the callback running, if any) and joins it.
    """
    from rclpy.task import Future

    executor = _executor(node)
    stop = Future()

    def run() -> None:
        while not stop.done():
            executor.spin_until_future_complete(stop, timeout_sec=TURN_TIMEOUT_S)

    thread = threading.Thread(target=run, name=name, daemon=True)
    thread.start()

    def stop_and_join() -> None:
        stop.set_result(True)
        thread.join()

    return stop_and_join
