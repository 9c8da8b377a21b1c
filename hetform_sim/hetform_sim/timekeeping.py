"""How a run keeps time, on the simulator's own wall clock, without ROS (docs/realtime.md).

:class:`Deadlines`: in realtime, step k is due at ``start + k h``; a step published more than
``tolerance`` after its deadline is an overrun, counted, never absorbed.
:class:`CommandLedger`: per agent, whether the command stamped t_k reached the simulator
before step k was integrated (on time), after it (late) or never (missing), and the latency
from publishing the sample of step k to receiving that command. Both modes keep the ledger;
in lockstep every live agent is on time by construction. The latencies go into a
:class:`LatencyHistogram` per agent, whose size does not grow with the run.
:class:`RunTiming`: the figures of a finished run, as the summary, the report and
``/sim/run_stats`` carry them. Wall times are passed in as integer nanoseconds of one
monotonic clock, so everything here is deterministic to test and needs no clock sync.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

MIN_REALTIME_FACTOR = 0.99
"""A realtime run kept up if it achieved at least this real-time factor ..."""
MAX_OVERRUN_FRACTION = 0.005
"""... and fewer than this fraction of its steps were overruns."""
DEFAULT_TOLERANCE_PERIODS = 0.5
"""Default overrun tolerance in control periods: half a period late is a missed deadline."""
_HISTORY = 1024
"""Publication times kept for latency (a command older than this many steps has none)."""


class Deadlines:
    """Realtime deadlines: step k is due at ``start_ns + k * period_ns``.

    :param period_ns: the control period h [ns].
    :param start_ns: wall time of step 0 [ns].
    :param tolerance_ns: a step published later than its deadline by more than this is an overrun [ns].
    """

    def __init__(self, period_ns: int, start_ns: int, tolerance_ns: int) -> None:
        self.period_ns = period_ns
        self.start_ns = start_ns
        self.tolerance_ns = tolerance_ns
        self.overruns = 0
        self.max_lag_ns = 0

    def due(self, now_ns: int) -> int:
        """The newest step whose deadline has passed at ``now_ns`` (0 before the first period ends)."""
        return max(0, (now_ns - self.start_ns) // self.period_ns)

    def record(self, step: int, now_ns: int) -> int:
        """Step ``step`` is being published at ``now_ns``; returns its lag behind the deadline [ns].

        A lag beyond the tolerance counts one overrun.
        """
        lag = now_ns - (self.start_ns + step * self.period_ns)
        if lag > self.tolerance_ns:
            self.overruns += 1
        if lag > self.max_lag_ns:
            self.max_lag_ns = lag
        return lag


class LatencyHistogram:
    """Latencies [ns] as counts per bucket: exact below 1024 ns, at most 1/512 of the value wide above.

    A run keeps one per agent for as long as it runs, so its size must not grow with the run: a
    list of every latency grew the simulator by about 36 bytes per agent and step, 140 MB per
    hour of Example 1 in real time. An agent's latencies fill at most 512 buckets per doubling
    of the latency, a few thousand in all. Each bucket keeps its count and its sum, so a latency
    counts at the mean of its bucket (within 0.2 % of it; exact when a bucket holds one value),
    and the maximum is kept exactly.
    """

    def __init__(self) -> None:
        self.buckets: dict[int, list[int]] = {}
        """Bucket key -> [count, sum of its latencies in ns]."""
        self.count = 0
        self.max_ns = 0

    def add(self, latency_ns: int) -> None:
        """Count one latency (a negative one, a clock step, counts as 0)."""
        value = latency_ns if latency_ns > 0 else 0
        key = _bucket(value)
        bucket = self.buckets.get(key)
        if bucket is None:
            self.buckets[key] = [1, value]
        else:
            bucket[0] += 1
            bucket[1] += value
        self.count += 1
        if value > self.max_ns:
            self.max_ns = value

    def percentiles(self) -> tuple[float, float, float]:
        """(p50, p99, max) in seconds, interpolated as :func:`latency_percentiles` does; NaNs when empty."""
        if not self.count:
            return (float("nan"),) * 3
        keys = sorted(self.buckets)
        ends = np.cumsum([self.buckets[k][0] for k in keys])  # samples up to and including each bucket

        def at_rank(rank: int) -> float:
            count, total = self.buckets[keys[int(np.searchsorted(ends, rank, side="right"))]]
            return total / count

        def percentile(q: float) -> float:
            position = q * (self.count - 1)
            low = math.floor(position)
            high = min(low + 1, self.count - 1)
            return (at_rank(low) + (position - low) * (at_rank(high) - at_rank(low))) * 1e-9

        return percentile(0.5), percentile(0.99), self.max_ns * 1e-9


_SIGNIFICANT_BITS = 10
"""Bits of a latency its bucket keeps: 2**(10 - 1) = 512 buckets per doubling, each at most 0.2 % wide."""


def _bucket(value_ns: int) -> int:
    """The bucket key of a latency: monotonic in it, the value itself below 2**_SIGNIFICANT_BITS."""
    shift = value_ns.bit_length() - _SIGNIFICANT_BITS
    if shift <= 0:
        return value_ns
    return (shift << (_SIGNIFICANT_BITS - 1)) + (value_ns >> shift)


class CommandLedger:
    """Per agent: commands on time, late or missing, and their latency.

    :param agent_ids: every agent that answers steps.
    """

    def __init__(self, agent_ids: Iterable[int]) -> None:
        self.agent_ids = tuple(sorted(agent_ids))
        self.on_time = dict.fromkeys(self.agent_ids, 0)
        self.late = dict.fromkeys(self.agent_ids, 0)
        self.latencies = {i: LatencyHistogram() for i in self.agent_ids}
        self.closed = 0
        """Steps integrated so far."""
        self.unsent = 0
        """Of those, steps whose sample was never published (realtime, catching up): no agent could
        answer them, so they are nobody's missing command."""
        self._newest: dict[int, int] = {}
        self._answered: set[int] = set()
        self._published = [-1] * _HISTORY
        self._published_at = [0] * _HISTORY

    def published(self, step: int, now_ns: int) -> None:
        """The sample of ``step`` started going out at ``now_ns``: it is the open step."""
        slot = step % _HISTORY
        self._published[slot], self._published_at[slot] = step, now_ns

    def received(self, agent_id: int, step: int, now_ns: int) -> bool:
        """Agent ``agent_id``'s command stamped t_``step`` arrived at ``now_ns``.

        :returns: True if it is the agent's newest command so far (the one to hold), False for a
            repeat or an out-of-order one (not counted again).
        """
        if step <= self._newest.get(agent_id, -1):
            return False
        self._newest[agent_id] = step
        slot = step % _HISTORY
        if self._published[slot] == step:
            self.latencies[agent_id].add(now_ns - self._published_at[slot])
        if step >= self.closed:
            self._answered.add(agent_id)
        else:
            self.late[agent_id] += 1
        return True

    def close(self) -> None:
        """The open step is integrated now: whoever answered it was on time."""
        for agent_id in self._answered:
            self.on_time[agent_id] += 1
        self._answered.clear()
        if not self.open_step_sent:
            self.unsent += 1
        self.closed += 1

    @property
    def open_step_sent(self) -> bool:
        """Whether the sample of the open step (the next to be closed) was published."""
        return self._published[self.closed % _HISTORY] == self.closed

    def missing(self, agent_id: int) -> int:
        """Steps whose sample went out but whose command from ``agent_id`` never arrived (so far)."""
        return self.closed - self.unsent - self.on_time[agent_id] - self.late[agent_id]


@dataclass(frozen=True)
class AgentTiming:
    """One agent's punctuality and latency (latencies [s], NaN without any sample)."""

    id: int
    on_time: int
    late: int
    missing: int
    latency_p50_s: float
    latency_p99_s: float
    latency_max_s: float


@dataclass(frozen=True)
class RunTiming:
    """How a run kept time: the figures of ``/sim/run_stats``, the summary and the report."""

    mode: str
    steps: int
    control_period_s: float
    wall_s: float
    real_time_factor: float
    overruns: int
    overrun_tolerance_s: float
    max_lag_s: float
    agents: tuple[AgentTiming, ...]
    unsent: int = 0
    """Realtime: steps integrated while catching up, whose sample went to no agent."""

    @property
    def kept_up(self) -> bool:
        """Realtime: RTF >= MIN_REALTIME_FACTOR and overruns < MAX_OVERRUN_FRACTION of the steps.

        Lockstep never has to keep up with a wall clock: always True.
        """
        if self.mode != "realtime":
            return True
        return (self.real_time_factor >= MIN_REALTIME_FACTOR
                and self.overruns < MAX_OVERRUN_FRACTION * max(self.steps, 1))

    def lines(self) -> list[str]:
        """The figures as the run summary and ``hetform report`` print them."""
        out = [f"{self.mode}: {self.steps} steps of {self.control_period_s * 1e3:g} ms in {self.wall_s:.2f} s wall,"
               f" achieved real-time factor {self.real_time_factor:.3f}x"]
        if self.mode == "realtime":
            out.append(f"overruns (> {self.overrun_tolerance_s * 1e3:g} ms behind start + k h): {self.overruns}"
                       f" ({100.0 * self.overruns / max(self.steps, 1):.2f} % of steps), max lag"
                       f" {self.max_lag_s * 1e3:.1f} ms")
            if self.unsent:
                out.append(f"{self.unsent} of them integrated while catching up, their samples sent to no agent"
                           f" (so no command could answer them: not counted below)")
            if not self.kept_up:
                out.append(f"realtime NOT kept: needs RTF >= {MIN_REALTIME_FACTOR:g} and overruns <"
                           f" {100 * MAX_OVERRUN_FRACTION:g} % of steps")
        out.append(f"  {'agent':>5} {'on time':>8} {'late':>6} {'missing':>8} {'p50 [ms]':>9} {'p99 [ms]':>9}"
                   f" {'max [ms]':>9}   (command latency: sample out -> command in, simulator clock)")
        out += [f"  {a.id:>5} {a.on_time:>8} {a.late:>6} {a.missing:>8} {a.latency_p50_s * 1e3:>9.2f}"
                f" {a.latency_p99_s * 1e3:>9.2f} {a.latency_max_s * 1e3:>9.2f}" for a in self.agents]
        return out

    def as_dict(self) -> dict:
        """JSON-ready: every field, ``kept_up`` and one entry per agent."""
        return {"mode": self.mode, "steps": self.steps, "control_period_s": self.control_period_s,
                "wall_s": self.wall_s, "real_time_factor": self.real_time_factor, "overruns": self.overruns,
                "overrun_tolerance_s": self.overrun_tolerance_s, "max_lag_s": self.max_lag_s,
                "unsent": self.unsent, "kept_up": self.kept_up,
                "agents": {str(a.id): {"on_time": a.on_time, "late": a.late, "missing": a.missing,
                                       **{key: _json_float(getattr(a, key)) for key in _LATENCY_KEYS}}
                           for a in self.agents}}

    @classmethod
    def from_dict(cls, data: dict) -> RunTiming:
        """The inverse of :meth:`as_dict` (``kept_up`` is recomputed)."""
        agents = tuple(AgentTiming(int(i), a["on_time"], a["late"], a["missing"],
                                   *(math.nan if a[key] is None else a[key] for key in _LATENCY_KEYS))
                       for i, a in data["agents"].items())
        return cls(data["mode"], data["steps"], data["control_period_s"], data["wall_s"], data["real_time_factor"],
                   data["overruns"], data["overrun_tolerance_s"], data["max_lag_s"], agents, data.get("unsent", 0))


_LATENCY_KEYS = ("latency_p50_s", "latency_p99_s", "latency_max_s")


def _json_float(value: float) -> float | None:
    return None if math.isnan(value) else value


def latency_percentiles(latencies: Sequence[float] | np.ndarray, unit_s: float = 1e-9) -> tuple[float, float, float]:
    """(p50, p99, max) of latencies, in seconds; NaNs for no sample.

    :param latencies: the latencies in units of ``unit_s``: the ledger's ns by default.
    :param unit_s: seconds per unit (1.0 for latencies already in seconds, as a bag's).
    """
    values = np.asarray(latencies, dtype=np.float64) * unit_s
    if not values.size:
        return (float("nan"),) * 3
    p50, p99 = np.percentile(values, [50.0, 99.0])
    return float(p50), float(p99), float(values.max())


def run_timing(mode: str, period_s: float, wall_ns: int, ledger: CommandLedger,
               deadlines: Deadlines | None) -> RunTiming:
    """The figures of a finished run.

    :param mode: lockstep | realtime.
    :param period_s: the control period h [s].
    :param wall_ns: wall time from step 0 to the last step [ns].
    :param ledger: the run's command ledger (its ``closed`` steps are the run's steps).
    :param deadlines: realtime deadlines; None in lockstep (no overruns, no lag).
    """
    steps = ledger.closed
    wall_s = wall_ns * 1e-9
    agents = tuple(AgentTiming(i, ledger.on_time[i], ledger.late[i], ledger.missing(i),
                               *ledger.latencies[i].percentiles()) for i in ledger.agent_ids)
    return RunTiming(mode, steps, period_s, wall_s, steps * period_s / wall_s if wall_s > 0 else float("nan"),
                     deadlines.overruns if deadlines else 0,
                     deadlines.tolerance_ns * 1e-9 if deadlines else 0.0,
                     deadlines.max_lag_ns * 1e-9 if deadlines else 0.0, agents, ledger.unsent)
