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
or the timeout passes, so :func:`spin_until_done` always passes one. It checks that timeout
only when its event queue runs empty, though: with the whole graph on one executor (``hetform
run --in-process``) the queue never empties, and one spin with a 10 ms timeout lasted the whole
run. :class:`SpinSlices` checks the time after every callback instead.
"""
from __future__ import annotations

import contextlib
import os
import signal
import time
from typing import Iterator

from rclpy.context import Context
from rclpy.utilities import get_default_context
from rclpy.exceptions import InvalidHandle
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.task import Future

SPIN_POLL_S = 0.5
"""Longest one spin call may block before the loop checks again [s]."""

_SHUTDOWN_ERRORS = (_rclpy.RCLError, InvalidHandle)


@contextlib.contextmanager
def shutdown_errors_as_shutdown(context: Context | None = None) -> Iterator[None]:
    """Turn what a ROS call raises once ``context`` (default: rclpy's) has been shut down into
    ExternalShutdownException.

    A SIGINT can shut the context down while a node is being built (its parameter declarations
    publish) or while a callback runs; the next ROS call then raises ``RCLError`` ("context is
    invalid") or ``InvalidHandle``. While the context is still up, those errors have another
    cause and pass unchanged.
    """
    try:
        yield
    except _SHUTDOWN_ERRORS:
        if (context or get_default_context()).ok():
            raise
        raise ExternalShutdownException() from None


def sigint_through_rclpy_only() -> None:
    """Make rclpy's shutdown the only effect of SIGINT in a node process; call before ``rclpy.init``.

    rclpy's handler shuts the context down (the spin then ends with ExternalShutdownException)
    and then calls the handler installed before it, by default Python's, which raises
    KeyboardInterrupt wherever the main thread is at that moment, the clean-up after the
    shutdown included, where nothing catches it. A no-op Python handler, unlike SIG_IGN, is not
    inherited by a program the process executes.
    """
    signal.signal(signal.SIGINT, _no_keyboard_interrupt)


def _no_keyboard_interrupt(_signum, _frame) -> None:
    """rclpy has already shut the context down."""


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
        # A callback that was running when the shutdown came (e.g. the simulator's start gate
        # counting a publisher's subscribers) meets the dead context.
        with shutdown_errors_as_shutdown(executor.context):
            executor.spin_until_future_complete(future, timeout_sec=SPIN_POLL_S)
        if not executor.context.ok():
            raise ExternalShutdownException()


class SpinSlices:
    """Spin an executor in slices of about ``period_s`` of wall time, however busy it is.

    A supervisor loop (the launcher's) does its own checks between slices: returning after
    every event would repeat those checks for every message of every step. A slice is a loop of
    ``spin_once``, each of which returns after one callback (one subscription's ready messages,
    or one timer), with the time left checked after each: the EventsExecutor's own timeout is
    seen only when its event queue is empty, and with a whole graph on one executor it never is
    (the module docstring). Not ``spin_until_future_complete`` on a future that a timer
    completes, as before: on Jazzy's EventsExecutor each call of that leaks 32 bytes, 3 KB a
    second at 100 slices a second (docs/realtime.md#executors).

    :param executor: the executor to spin.
    :param period_s: length of a slice [s].
    """

    def __init__(self, executor: Executor, period_s: float) -> None:
        self._executor = executor
        self._period_s = period_s

    def spin(self) -> None:
        """Run callbacks for one slice, then return."""
        end = time.monotonic() + self._period_s
        remaining = self._period_s
        while remaining > 0.0:
            self._executor.spin_once(timeout_sec=remaining)
            remaining = end - time.monotonic()
