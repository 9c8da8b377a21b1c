"""The fault timeline of a run: every death, rejoin, actuator watchdog, HOLD and DEGRADED period.

Pure functions of recorded data, shared by the launcher's summary and ``hetform report``
(docs/faults.md): the simulator's ``/sim/agent_events`` (what it saw of each agent's node and
actuators) and the agents' own modes (what each controller did about it): every
``/agent_<i>/status`` in a recording, the mode changes ``/agent_<i>/mode`` in the live summary.
No ROS here: callers turn messages into :class:`AgentEventRecord` and (stamps, modes) arrays.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import numpy as np

EVENT_NAMES = {0: "died", 1: "rejoined", 2: "actuator watchdog", 3: "commands again", 4: "process exited"}
"""AgentEvent constants (hetform_msgs/msg/AgentEvent.msg) as the timeline words them."""
TIMELINE_MODES = ("DEGRADED", "HOLD")
"""The controller modes the timeline lists periods of."""
_GAP_PERIODS = 1.5
"""Status stamps further apart than this many periods end a period (the agent was silent)."""


@dataclass(frozen=True)
class AgentEventRecord:
    """One AgentEvent: at ``t`` [s] agent ``agent`` had ``event`` (an AgentEvent constant) for ``reason``."""

    t: float
    agent: int
    event: int
    reason: str


@dataclass(frozen=True)
class ModePeriod:
    """Agent ``agent`` reported ``mode`` from ``start_s`` to ``end_s`` (one period after its last such status)."""

    agent: int
    mode: str
    start_s: float
    end_s: float


def mode_periods(modes: Mapping[int, tuple[np.ndarray, np.ndarray]], dt: float, names: Mapping[int, str],
                 wanted: Iterable[str] = TIMELINE_MODES) -> list[ModePeriod]:
    """Contiguous runs of the ``wanted`` modes in each agent's status stream, in time order.

    :param modes: agent -> (status stamps [s] ascending, mode constants).
    :param dt: the control period [s]; a gap over 1.5 periods between statuses ends a run.
    :param names: mode constant -> name (FormationStatus).
    :returns: one entry per run.
    """
    wanted = set(wanted)
    periods = []
    for agent, (stamps, values) in sorted(modes.items()):
        start, current = None, ""
        for k, (t, value) in enumerate(zip(stamps, values)):
            name = names.get(int(value), str(int(value)))
            if start is not None and (name != current or t - stamps[k - 1] > _GAP_PERIODS * dt):
                periods.append(ModePeriod(agent, current, float(stamps[start]), float(stamps[k - 1]) + dt))
                start = None
            if start is None and name in wanted:
                start, current = k, name
        if start is not None:
            periods.append(ModePeriod(agent, current, float(stamps[start]), float(stamps[-1]) + dt))
    return sorted(periods, key=lambda p: (p.start_s, p.agent))


def change_periods(changes: Mapping[int, tuple[Sequence[float], Sequence[int]]], ends: Mapping[int, Sequence[float]],
                   end_s: float, names: Mapping[int, str], wanted: Iterable[str] = TIMELINE_MODES) -> list[ModePeriod]:
    """The periods of the ``wanted`` modes from each agent's mode changes, in time order.

    A period lasts from its change to the agent's next change, the agent's next death (its
    statuses end with its node), or ``end_s``, whichever comes first.

    :param changes: agent -> (stamps [s] ascending, the mode from then on).
    :param ends: agent -> the times [s] it died or its process exited.
    :param end_s: the run's last instant [s].
    """
    wanted = set(wanted)
    periods = []
    for agent, (stamps, values) in sorted(changes.items()):
        deaths = sorted(ends.get(agent, ()))
        for k, (t, value) in enumerate(zip(stamps, values)):
            name = names.get(int(value), str(int(value)))
            if name not in wanted:
                continue
            until = [float(stamps[k + 1])] if k + 1 < len(stamps) else []
            until += [d for d in deaths if d >= t][:1]
            periods.append(ModePeriod(agent, name, float(t), min(until, default=end_s)))
    return sorted(periods, key=lambda p: (p.start_s, p.agent))


def timeline_lines(events: Iterable[AgentEventRecord], periods: Iterable[ModePeriod], end_s: float,
                   dt: float) -> list[str]:
    """The timeline as lines, in time order: events at their instant, periods from their start.

    :param end_s: the run's last instant [s]; a period reaching it is said to last "to the end".
    :param dt: the control period [s] (the slack of "to the end").
    """
    entries: list[tuple[float, int, str]] = []
    for e in events:
        entries.append((e.t, e.agent, f"agent {e.agent} {EVENT_NAMES.get(e.event, str(e.event))} at t = {e.t:.2f} s"
                                      + (f" ({e.reason})" if e.reason else "")))
    for p in periods:
        until = "the end" if p.end_s >= end_s - 0.5 * dt else f"{p.end_s:.2f} s"
        entries.append((p.start_s, p.agent, f"agent {p.agent} {p.mode} from {p.start_s:.2f} s to {until}"))
    return [text for _, _, text in sorted(entries, key=lambda e: (e[0], e[1]))]
