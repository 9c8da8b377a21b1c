"""The executors of a run: the EventsExecutor's finite-timeout spins (hetform_agent.executors)."""
from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future

from hetform_agent.executors import make_executor, spin_for, spin_until_done


def _ticking_node(ros_context, ticks: list):
    node = Node("ticker", context=ros_context)
    node.create_timer(0.01, lambda: ticks.append(time.monotonic()), clock=Clock(clock_type=ClockType.STEADY_TIME))
    return node


def test_spin_for_runs_every_ready_callback_then_returns(ros_context):
    ticks: list[float] = []
    executor = make_executor(ros_context)
    node = _ticking_node(ros_context, ticks)
    executor.add_node(node)
    start = time.monotonic()
    spin_for(executor, 0.2)
    took = time.monotonic() - start
    executor.remove_node(node)
    node.destroy_node()
    assert 0.19 <= took < 1.0  # bounded: the EventsExecutor's unbounded spin never returns
    assert len(ticks) >= 5  # many callbacks in one call, not one as spin_once would run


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
