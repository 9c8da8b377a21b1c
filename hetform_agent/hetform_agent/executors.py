"""The executors of a run: rclpy's EventsExecutor wherever it can host the nodes.

The SingleThreadedExecutor rebuilds its wait set from every entity on each wake-up: py-spy
puts 50-60 % of an agent process and a quarter of the simulator's in
``Executor._wait_for_ready_callbacks`` (docs/realtime.md). The EventsExecutor (experimental in
Jazzy) dispatches from an event queue instead. Its limits decide where it is not used: no
message-info callbacks (the recorder takes raw bytes with MessageInfo, so a recorded in-process
run falls back), and ``HETFORM_EXECUTOR=single`` forces the single-threaded one.

Jazzy's EventsExecutor never returns from ``spin()`` or ``spin_until_future_complete()`` when
no timeout is given: its event loop then waits on an unbounded deadline and spins without
reaching the stop request (the future's done-callback) nor Python's signal handling, so a
process hangs, busy, until SIGKILL. With a finite timeout it returns when the future completes
or the timeout passes, so :func:`spin_until_done` always passes one.
"""
from __future__ import annotations

import os

from rclpy.context import Context
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.task import Future

SPIN_POLL_S = 0.5
"""Longest one spin call may block before the loop checks again [s]."""


def make_executor(context: Context | None = None, message_info: bool = False) -> Executor:
    """The executor for a node (or a set of nodes) of a run.

    :param message_info: some node has callbacks that take MessageInfo (the recorder).
    """
    if not message_info and os.environ.get("HETFORM_EXECUTOR", "events") != "single":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def spin_until_done(executor: Executor, future: Future) -> None:
    """Spin ``executor`` until ``future`` is done; raises ExternalShutdownException on shutdown.

    Every call has a finite timeout (see the module docstring), so shutdown and signals are
    noticed within SPIN_POLL_S.
    """
    while not future.done():
        executor.spin_until_future_complete(future, timeout_sec=SPIN_POLL_S)
        if not executor.context.ok():
            from rclpy.executors import ExternalShutdownException
            raise ExternalShutdownException()


def spin_for(executor: Executor, seconds: float) -> None:
    """Run every callback that becomes ready within ``seconds``, then return.

    A supervisor loop (the launcher's) does its own checks between calls: one call per event
    (``spin_once``) would repeat those checks for every message of every step.
    """
    executor.spin_until_future_complete(Future(), timeout_sec=seconds)
