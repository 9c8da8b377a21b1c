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
DEFAULT_CONTROL_RATE_HZ = 100.0
"""The control rate of a run whose scenario gives none (``timing.control_rate_hz``) [Hz]."""
DEFAULT_AGENT_TIMEOUT_S = 5.0
"""How long the simulator waits for an agent's answer before it gives up on the agent [s]."""
DEFAULT_STARTUP_TIMEOUT_S = 60.0
"""How long the simulator's start gate waits for every agent and participant [s]."""
DEFAULT_RESEND_S = 0.5
"""Lockstep: how long after it went out the simulator re-sends a step that an agent left unanswered [s]."""
DEFAULT_MARKERS_RATE_HZ = 5.0
"""The rate of ``/sim/markers`` (0: none) [Hz]."""
LOCKSTEP_DELIVERIES = ("best_effort", "reliable")
"""How a lockstep step's samples reach the agents and their commands the simulator
(``timing.lockstep_delivery``, docs/design.md#qos): the first is the default."""


def is_number(value: Any) -> bool:
    """True for an int or float that is not a bool (YAML and ROS parameters give both)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)

Vec2 = tuple[float, float]
"""A planar vector (x, y) [m, m/s or m/s^2 by context]."""

LINK_TIMEOUT_PERIODS = 3.0
"""link_timeout_s defaults to this many control periods (docs/design.md#lost-links)."""
COMMAND_TIMEOUT_PERIODS = 5.0
"""command_timeout_s (the actuator watchdog, docs/faults.md) defaults to this many control periods:
a few missed commands, then the watchdog."""
PHI_PERIODS = 5.0
PHI_FLOOR = 0.01
"""Default boundary layer phi = max(PHI_FLOOR, PHI_PERIODS * h): 0.05 at 100 Hz, 0.10 at 50 Hz,
the paper's 0.01 at 1 kHz (docs/design.md#boundary-layer)."""


def default_phi(control_rate_hz: float) -> float:
    """Rate-aware default width phi of the tanh(./phi) layer replacing sign() in Eq. (21) and Remark 3.

    The sampled layer is stable only for h*k/phi < 2 (docs/design.md#boundary-layer).

    :param control_rate_hz: control rate 1/h [Hz].
    :returns: phi = max(0.01, 5 h).
    """
    return max(PHI_FLOOR, PHI_PERIODS / control_rate_hz)

EXIT_OK = 0
EXIT_FAILED = 1
"""A run or command that failed (startup timeout, a bad scenario, a node that could not start)."""
EXIT_BAD_PARAMETERS = 2
"""A node's parameters cannot make it (one line on stderr names the parameter)."""
EXIT_DIVERGED = 3
EXIT_NODE_DIED = 4
EXIT_FELL_BEHIND = 5
"""``hetform run --strict-realtime``: the run completed but did not keep real time (docs/realtime.md)."""
EXIT_DOMAIN_SHARED = 6
"""Another simulator is on the run's ROS domain: two runs mixed their topics (docs/faults.md)."""
EXIT_INTERRUPTED = 130
"""SIGINT, as a shell reports it (128 + 2)."""

NS_PER_S = 1_000_000_000


def stamp_to_ns(sec: int, nanosec: int) -> int:
    """A ROS time (sec, nanosec) as integer nanoseconds, so stamps of different topics compare exactly."""
    return sec * NS_PER_S + nanosec


def ns_to_stamp(ns: int) -> tuple[int, int]:
    """Integer nanoseconds as a ROS time (sec, nanosec)."""
    sec, nanosec = divmod(ns, NS_PER_S)
    return sec, nanosec
