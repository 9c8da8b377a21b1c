"""Names, defaults and small helpers that several packages share (no ROS import).

Each constant here has this one definition; the agent, the simulator and the bringup tools
import it, so a scenario, a node parameter and a report cannot disagree on it.
"""
from __future__ import annotations

from typing import Any

LEADER_ID = 0
"""The leader's agent id: it alone tracks the path reference (docs/design.md#graph)."""
MODES = ("lockstep", "realtime")
"""Timing modes of a run (docs/design.md#time)."""


def is_number(value: Any) -> bool:
    """True for an int or float that is not a bool (YAML and ROS parameters give both)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)
