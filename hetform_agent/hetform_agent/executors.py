"""The executor of an in-process run: rclpy's EventsExecutor in lockstep, else single-threaded.

Measured on Example 1 in-process (11 agents + simulator, 10 s, 2 cores): the EventsExecutor runs
the lockstep graph about 1.5x faster than the SingleThreadedExecutor, whose wait set is rebuilt
from every entity on each wake-up. It is experimental in Jazzy and has two limits that decide
where it is used: no message-info callbacks (the recorder takes raw bytes only), and ROS-time
(``/clock``) timers are not its strength — realtime mode, whose agents run a sim-time timer,
keeps the SingleThreadedExecutor (a MultiThreadedExecutor starves sim-time timers, rclpy#1452).
``HETFORM_EXECUTOR=single`` forces the single-threaded one. The node processes of a
process-per-node run keep the SingleThreadedExecutor: the simulator's
``spin_until_future_complete`` did not make progress under the EventsExecutor.
"""
from __future__ import annotations

import os

from rclpy.context import Context
from rclpy.executors import Executor, SingleThreadedExecutor


def make_executor(mode: str, context: Context | None = None, message_info: bool = False) -> Executor:
    """The executor for a node (or a set of nodes) of a run in ``mode`` (lockstep|realtime).

    :param message_info: some node has callbacks that take MessageInfo (the recorder).
    """
    if mode == "lockstep" and not message_info and os.environ.get("HETFORM_EXECUTOR", "events") != "single":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)
