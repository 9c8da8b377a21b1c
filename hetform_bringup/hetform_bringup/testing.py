"""Helpers for tests that spin hetform nodes: isolated ROS contexts, background spinning, waiting.

Every context gets its own DDS domain and localhost-only discovery, so tests never hear each
other or another ROS process on the machine, and is always shut down.
"""
from __future__ import annotations

import contextlib
import itertools
import os
import threading
import time
from typing import Callable, Iterator

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # read at rclpy.init()

import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

# Linux DDS ports are safe for domains 0..101; spread concurrent test processes by pid.
_DOMAINS = itertools.count((os.getpid() * 7) % 90)
_SPIN_SLICE_S = 0.05
"""Longest a BackgroundExecutor's thread takes to see shutdown() [s]."""


def unique_domain_id() -> int:
    """A DDS domain id (1..100) not used before by this process."""
    return next(_DOMAINS) % 100 + 1


@contextlib.contextmanager
def isolated_context(domain_id: int | None = None) -> Iterator[Context]:
    """A fresh rclpy Context on its own domain, shut down on exit."""
    context = Context()
    rclpy.init(context=context, domain_id=unique_domain_id() if domain_id is None else domain_id)
    try:
        yield context
    finally:
        context.try_shutdown()


class BackgroundExecutor:
    """A SingleThreadedExecutor spinning in a daemon thread (picks up nodes added later).

    Single-threaded on purpose: a MultiThreadedExecutor with sim-time timers starves callbacks
    in rclpy 7.1 (rclpy#1452).
    """

    def __init__(self, context: Context) -> None:
        self.executor = SingleThreadedExecutor(context=context)
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        # Slices, so that shutdown() can stop the thread before it destroys the executor: rclpy's
        # Executor.shutdown() destroys its guard conditions while a spin in another thread may still
        # be in a callback that triggers one (InvalidHandle "destruction was requested").
        with contextlib.suppress(rclpy.executors.ExternalShutdownException):
            while not self._stopping.is_set():
                self.executor.spin_once(timeout_sec=_SPIN_SLICE_S)

    def add_node(self, node) -> None:
        """Spin ``node`` from now on."""
        self.executor.add_node(node)

    def shutdown(self, timeout_s: float = 5.0) -> None:
        """Stop spinning and destroy every node; raises if the spin thread does not stop."""
        self._stopping.set()
        self._thread.join(timeout_s)
        if self._thread.is_alive():
            raise RuntimeError("executor thread did not stop")
        self.executor.shutdown(timeout_sec=timeout_s)
        for node in list(self.executor.get_nodes()):
            self.executor.remove_node(node)
            node.destroy_node()


def wait_for(predicate: Callable[[], bool], timeout_s: float = 10.0, period_s: float = 0.01) -> bool:
    """Poll ``predicate`` until it is true or ``timeout_s`` passes; returns its last value."""
    end = time.monotonic() + timeout_s
    while not predicate():
        if time.monotonic() > end:
            return bool(predicate())
        time.sleep(period_s)
    return True
