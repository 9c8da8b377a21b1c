"""The executors of a run: the EventsExecutor's finite-timeout spins and wall-time slices (hetform_agent.executors)."""
from __future__ import annotations

import os
import signal
import time

import pytest

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future
from std_msgs.msg import Int64

from hetform_agent.executors import SpinSlices, make_executor, sigint_through_rclpy_only, spin_until_done


def _ticking_node(ros_context, ticks: list):
    node = Node("ticker", context=ros_context)
    node.create_timer(0.01, lambda: ticks.append(time.monotonic()), clock=Clock(clock_type=ClockType.STEADY_TIME))
    return node


def test_a_slice_runs_every_ready_callback_then_returns(ros_context):
    ticks: list[float] = []
    executor = make_executor(ros_context)
    node = _ticking_node(ros_context, ticks)
    executor.add_node(node)
    slices = SpinSlices(executor, 0.2)
    start = time.monotonic()
    slices.spin()
    took = time.monotonic() - start
    executor.remove_node(node)
    node.destroy_node()
    assert took < 1.0  # bounded: the EventsExecutor's unbounded spin never returns
    assert len(ticks) >= 5  # many callbacks in one call, not one as spin_once would run


def test_a_slice_ends_while_the_event_queue_never_empties(ros_context):
    """Two nodes ping-pong on one executor, as a whole in-process graph does: a spin's own
    timeout is never seen (the queue is never empty), the slice's own clock still ends it."""
    executor = make_executor(ros_context)
    ping, pong = Node("ping", context=ros_context), Node("pong", context=ros_context)
    to_pong, to_ping = ping.create_publisher(Int64, "ping", 10), pong.create_publisher(Int64, "pong", 10)
    trips, limit = [0], [5000]
    pong.create_subscription(Int64, "ping", to_ping.publish, 10)

    def on_pong(msg: Int64) -> None:
        trips[0] += 1
        if trips[0] < limit[0]:
            to_pong.publish(msg)

    ping.create_subscription(Int64, "pong", on_pong, 10)
    for n in (ping, pong):
        executor.add_node(n)
    slices = SpinSlices(executor, 0.01)
    slices.spin()  # discovery of the two endpoints
    try:
        to_pong.publish(Int64(data=1))
        start = time.monotonic()
        while trips[0] == 0 and time.monotonic() - start < 10.0:
            slices.spin()
        lengths = []
        for _ in range(3):
            start = time.monotonic()
            slices.spin()
            lengths.append(time.monotonic() - start)
        assert 0 < trips[0] < limit[0], "the ping-pong ran out before the slices were measured"
        assert max(lengths) < 0.2, lengths  # about 10 ms each; a timeout-only spin lasts the whole ping-pong
    finally:
        limit[0] = 0
        for n in (ping, pong):
            executor.remove_node(n)
            n.destroy_node()


def _rss_kib() -> int:
    with open("/proc/self/status", encoding="ascii") as status:
        return int(next(line for line in status if line.startswith("VmRSS:")).split()[1])


def test_slices_do_not_grow_the_process(ros_context):
    """A launcher spins 100 slices a second for the whole run. Ending each slice through
    spin_until_future_complete grew the process by 32 bytes a slice (Jazzy's EventsExecutor):
    30000 slices, about five minutes of a run, were 940 KiB."""
    ticks: list[float] = []
    executor = make_executor(ros_context)
    node = _ticking_node(ros_context, ticks)
    executor.add_node(node)
    slices = SpinSlices(executor, 1e-5)
    try:
        for _ in range(2000):
            slices.spin()
        before = _rss_kib()
        for _ in range(30000):
            slices.spin()
        grown = _rss_kib() - before
    finally:
        executor.remove_node(node)
        node.destroy_node()
    assert ticks, "the node's timer never ran in a slice"
    assert grown < 300, f"30000 slices grew the process by {grown} KiB"


def test_spin_until_done_returns_once_the_future_completes(ros_context):
    ticks: list[float] = []
    executor = make_executor(ros_context)
    node = _ticking_node(ros_context, ticks)
    future = Future()
    node.create_timer(0.05, lambda: future.done() or future.set_result(True),
                      clock=Clock(clock_type=ClockType.STEADY_TIME))
    executor.add_node(node)
    start = time.monotonic()
    spin_until_done(executor, future)
    executor.remove_node(node)
    node.destroy_node()
    assert future.result() is True and time.monotonic() - start < 0.45  # well before SPIN_POLL_S


def test_after_sigint_through_rclpy_only_a_sigint_raises_no_keyboard_interrupt():
    pytest_sigint = signal.getsignal(signal.SIGINT)
    try:
        sigint_through_rclpy_only()
        os.kill(os.getpid(), signal.SIGINT)  # with Python's default handler: KeyboardInterrupt here
        time.sleep(0.05)
    finally:
        signal.signal(signal.SIGINT, pytest_sigint)


def test_a_callback_that_meets_the_shutdown_ends_the_spin_as_a_shutdown(ros_context):
    from rclpy.executors import ExternalShutdownException

    node = Node("gate", context=ros_context)
    publisher = node.create_publisher(Int64, "counted", 1)

    def tick():
        ros_context.shutdown()  # what rclpy's SIGINT handler does, here while this callback runs
        publisher.get_subscription_count()  # RCLError: the publisher's context is invalid

    node.create_timer(0.01, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
    executor = make_executor(ros_context)
    executor.add_node(node)
    with pytest.raises(ExternalShutdownException):
        spin_until_done(executor, Future())
