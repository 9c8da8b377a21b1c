"""This machine's speed right now, for the benches to print before their figures.

The same VM ran the same code at 8.9x without ROS on one day and at 4.6x on another, so a
timing means something only next to this figure (or next to a run taken back to back).
"""
from __future__ import annotations

import time


def python_loop_s() -> float:
    """Wall seconds of 1e7 integer additions in a Python loop (in a function: locals are fast)."""
    start = time.perf_counter()
    total = 0
    for i in range(10_000_000):
        total += i
    return time.perf_counter() - start


def speed_line() -> str:
    """The line the benches print: quote it with their figures."""
    return f"machine speed: 1e7 Python additions in {python_loop_s():.2f} s (quote it with the figures)"
