"""Watching a run from the launcher: the ground-truth watch, the progress line and the summary.

The watch (node ``/hetform/launcher``) is a lockstep participant like the recorder, so its
summary misses no step; it also keeps the fault timeline (agent events, the agents' mode
changes) and announces the process exits the launcher sees.
"""
from __future__ import annotations

import sys
import threading
import time
from array import array
from dataclasses import dataclass, field
from typing import Callable, Collection, Iterable, Sequence

import numpy as np

from hetform_agent.common import EXIT_DIVERGED, EXIT_DOMAIN_SHARED, EXIT_FAILED

from .launch_plan import LAUNCHER_PARTICIPANT, RunPlan
from .report import SETTLING_THRESHOLD_M, settling_time
from .scenario import STOP_AGENT
from .timeline import AgentEventRecord, change_periods, timeline_lines


RUN_STATS_WAIT_S = 2.0
"""Longest the launcher waits for /sim/run_stats after the simulator ended [s]."""
PROGRESS_PERIOD_S = 0.5
SUPERVISE_PERIOD_S = 0.01
"""How often a launcher checks its children and the scenario's stop_agent times [s]: between
slices of spinning (``SpinSlices``) or, in process, on a timer (a 20-step participant window
lets the simulator run ahead that far)."""
UNANSWERED_START_S = 2.0
"""Wall seconds a lockstep run may stand at step 0 before the launcher restarts, once, each agent
process whose first status has not arrived on /agent_<i>/mode (docs/faults.md#deaf-start). A
healthy run answers step 0 within milliseconds; the simulator waits for an agent that has
answered nothing up to ``startup_timeout_s``."""


@dataclass
class Summary:
    """The headline numbers of a run, from the simulator's ground truth (Eq. 5)."""

    t: np.ndarray
    rms: np.ndarray
    wall_s: float
    checkpoints: list[tuple[float, float]] = field(default_factory=list)

    @property
    def settling_time_s(self) -> float | None:
        """First time after which the RMS stays below 0.1 m (None: never), as `hetform report` computes it."""
        return settling_time(self.t, self.rms, SETTLING_THRESHOLD_M) if self.t.size else None

    @property
    def max_error_m(self) -> float:
        """Largest RMS formation error of the run [m]."""
        return float(np.max(self.rms)) if self.rms.size else float("nan")

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second."""
        return float(self.t[-1] - self.t[0]) / self.wall_s if self.t.size > 1 and self.wall_s > 0 else float("nan")

    def lines(self) -> list[str]:
        """The summary as printed at the end of a run."""
        if not self.t.size:
            return ["no ground truth received"]
        out = ["RMS formation error: " + ", ".join(f"{rms:.4f} m at {t:g} s" for t, rms in self.checkpoints)]
        settle = self.settling_time_s
        out.append(f"settling time (RMS < {SETTLING_THRESHOLD_M:g} m for good): "
                   + (f"{settle:.2f} s" if settle is not None else "not settled"))
        out.append(f"max RMS error: {self.max_error_m:.4f} m; final: {self.rms[-1]:.4f} m at {self.t[-1]:.2f} s")
        out.append(f"real-time factor: {self.real_time_factor:.2f}x ({self.t[-1]:.1f} s simulated in "
                   f"{self.wall_s:.1f} s)")
        return out


def _stamp_s(stamp) -> float:
    """A message stamp as seconds, as the summary and the timeline use it."""
    return stamp.sec + stamp.nanosec * 1e-9


def checkpoint_times(duration_s: float) -> list[float]:
    """Checkpoints of the summary: 25, 30, 45, 60 s where the run reaches them, and its end."""
    times = [t for t in (5.0, 10.0, 25.0, 30.0, 45.0, 60.0) if t < duration_s - 1e-9]
    return times + [duration_s]


class GroundTruthWatch:
    """Collects the RMS formation error of every ``/sim/ground_truth`` (a monitor, no agent).

    ``report_progress`` (set by :func:`watch_node`) tells the lockstep simulator the newest
    stamp it holds, as every participant does.
    """

    def __init__(self) -> None:
        self.report_progress = lambda stamp: None
        self.announce_exit = lambda agent_id, reason: None
        self._lock = threading.Lock()
        self._events: list[AgentEventRecord] = []
        self._modes: dict[int, tuple[list[float], list[int]]] = {}
        # The summary needs every step's RMS: as doubles, 16 bytes a step instead of 64 in lists
        # of floats (a day at 100 Hz: 138 MB instead of 553).
        self._t = array("d")
        self._rms = array("d")
        self.first_wall: float | None = None
        self.last_wall: float | None = None
        self.timing = None
        """The simulator's RunTiming from /sim/run_stats (None until it arrives)."""
        self.created = time.monotonic()
        """Wall time the watch was made, before any node starts: start-up = first step - this."""

    def on_run_stats(self, msg) -> None:
        """Subscription callback of /sim/run_stats."""
        from hetform_sim.messages import run_timing_of
        self.timing = run_timing_of(msg)

    def on_ground_truth(self, msg) -> None:
        """Subscription callback."""
        errors = [(v.formation_error[0], v.formation_error[1]) for v in msg.vehicles[1:]]
        rms = float(np.sqrt(np.mean([ex * ex + ey * ey for ex, ey in errors]))) if errors else 0.0
        t = _stamp_s(msg.header.stamp)
        self.report_progress(msg.header.stamp)
        now = time.monotonic()
        with self._lock:
            if self._t and t <= self._t[-1]:
                return  # a re-sent step
            self._t.append(t)
            self._rms.append(rms)
            if self.first_wall is None:
                self.first_wall = now
            self.last_wall = now

    def on_agent_event(self, msg) -> None:
        """Subscription callback of /sim/agent_events."""
        with self._lock:
            self._events.append(AgentEventRecord(_stamp_s(msg.header.stamp), int(msg.id),
                                                 int(msg.event), msg.reason))

    def on_mode(self, agent_id: int, msg) -> None:
        """Subscription callback of /agent_<i>/mode: the mode from this stamp on (for the fault timeline)."""
        t = _stamp_s(msg.header.stamp)
        with self._lock:
            stamps, modes = self._modes.setdefault(agent_id, ([], []))
            if not stamps or t > stamps[-1]:
                stamps.append(t)
                modes.append(int(msg.mode))

    def timeline(self, dt: float) -> list[str]:
        """Every death, watchdog, HOLD and DEGRADED period so far (:mod:`hetform_bringup.timeline`)."""
        from hetform_msgs.msg import AgentEvent

        from .report import mode_names
        with self._lock:
            events = sorted(self._events, key=lambda e: (e.t, e.agent))
            changes = {i: (list(s), list(m)) for i, (s, m) in self._modes.items()}
            end = self._t[-1] if self._t else 0.0
        deaths: dict[int, list[float]] = {}
        for e in events:
            if e.event in (AgentEvent.DIED, AgentEvent.EXITED):
                deaths.setdefault(e.agent, []).append(e.t)
        # A period reaching the last step lasts "to the end": one period past it, as from statuses.
        return timeline_lines(events, change_periods(changes, deaths, end + dt, mode_names()), end, dt)

    def answered(self) -> set[int]:
        """Agents whose first status has arrived on their mode topic: each has answered a step."""
        with self._lock:
            return set(self._modes)

    @property
    def latest(self) -> tuple[float, float] | None:
        """(t, rms) of the newest ground truth."""
        with self._lock:
            return (self._t[-1], self._rms[-1]) if self._t else None

    def summary(self, duration_s: float) -> Summary:
        """The run's summary so far."""
        with self._lock:
            t, rms = np.array(self._t), np.array(self._rms)
        wall = (self.last_wall - self.first_wall) if self.first_wall is not None else 0.0
        summary = Summary(t, rms, wall)
        if t.size:
            summary.checkpoints = [(c, float(rms[int(np.argmin(np.abs(t - c)))])) for c in checkpoint_times(duration_s)
                                   if c <= t[-1] + 1e-6]
        return summary


class Progress:
    """One status line on stderr: sim time, real-time factor, live RMS error."""

    def __init__(self, duration_s: float, enabled: bool) -> None:
        self.duration_s = duration_s
        self.enabled = enabled and sys.stderr.isatty()
        self._last = 0.0

    def update(self, watch: GroundTruthWatch, force: bool = False) -> None:
        """Redraw at most every PROGRESS_PERIOD_S."""
        now = time.monotonic()
        if not self.enabled or (not force and now - self._last < PROGRESS_PERIOD_S):
            return
        self._last = now
        latest = watch.latest
        if latest is None:
            line = "waiting for every node to be ready ..."
        else:
            t, rms = latest
            wall = (watch.last_wall or now) - (watch.first_wall or now)
            rtf = t / wall if wall > 0 else 0.0
            filled = int(30 * min(1.0, t / self.duration_s))
            line = f"[{'#' * filled}{'.' * (30 - filled)}] t = {t:6.2f}/{self.duration_s:g} s  " \
                   f"RTF {rtf:4.2f}x  RMS {rms:.4f} m"
        sys.stderr.write("\r" + line.ljust(79))
        sys.stderr.flush()

    def close(self) -> None:
        """End the status line."""
        if self.enabled:
            sys.stderr.write("\n")


def watch_node(context, watch: GroundTruthWatch, agent_ids: Sequence[int] = ()):
    """Node ``/hetform/launcher``: the watch's subscriptions, its participant progress and process exits."""
    from rclpy.clock import Clock, ClockType
    from rclpy.node import Node

    from builtin_interfaces.msg import Time
    from hetform_agent.topics import (GROUND_TRUTH_TOPIC, NO_PUBLISHER_EVENTS, NO_SUBSCRIPTION_EVENTS,
                                      RUN_STATS_TOPIC, progress_topic, record_qos, run_stats_qos)
    from hetform_msgs.msg import GroundTruth, RunStats
    from rosgraph_msgs.msg import Clock as ClockMsg

    node = Node(LAUNCHER_PARTICIPANT, namespace="/hetform", context=context)
    progress = node.create_publisher(ClockMsg, progress_topic(LAUNCHER_PARTICIPANT), record_qos(),
                                     event_callbacks=NO_PUBLISHER_EVENTS)
    watch.report_progress = lambda stamp: progress.publish(ClockMsg(clock=stamp))
    subscription = node.create_subscription(GroundTruth, GROUND_TRUTH_TOPIC, watch.on_ground_truth, record_qos(),
                                            event_callbacks=NO_SUBSCRIPTION_EVENTS)
    node.create_subscription(RunStats, RUN_STATS_TOPIC, watch.on_run_stats, run_stats_qos(),
                             event_callbacks=NO_SUBSCRIPTION_EVENTS)

    def announce() -> None:
        # Ready once the ground truth is matched: the simulator starts only after this.
        if subscription.get_publisher_count() > 0:
            progress.publish(ClockMsg(clock=Time()))
            timer.cancel()

    timer = node.create_timer(0.05, announce, clock=Clock(clock_type=ClockType.STEADY_TIME))
    _watch_faults(node, watch, agent_ids)
    return node


def _watch_faults(node, watch: GroundTruthWatch, agent_ids: Sequence[int]) -> None:
    """The watch's fault side: agent events and mode changes in (the timeline), process exits out."""
    from hetform_agent.topics import (AGENT_EVENTS_TOPIC, NODE_EXITS_TOPIC, NO_PUBLISHER_EVENTS,
                                      NO_SUBSCRIPTION_EVENTS, mode_topic, record_qos)
    from hetform_msgs.msg import AgentEvent, FormationStatus

    exits = node.create_publisher(AgentEvent, NODE_EXITS_TOPIC, record_qos(), event_callbacks=NO_PUBLISHER_EVENTS)

    def announce_exit(agent_id: int, reason: str) -> None:
        exits.publish(AgentEvent(id=agent_id, event=AgentEvent.EXITED, reason=reason))

    watch.announce_exit = announce_exit
    node.create_subscription(AgentEvent, AGENT_EVENTS_TOPIC, watch.on_agent_event, record_qos(),
                             event_callbacks=NO_SUBSCRIPTION_EVENTS)
    for i in agent_ids:
        node.create_subscription(FormationStatus, mode_topic(i), lambda msg, i=i: watch.on_mode(i, msg),
                                 record_qos(), event_callbacks=NO_SUBSCRIPTION_EVENTS)


def stop_due_agents(stops: dict[int, float], watch: GroundTruthWatch, stop: Callable[[int], None], report) -> None:
    """Carry out the scenario's ``stop_agent`` faults that are due at the newest ground truth.

    Each due agent is stopped with ``stop(agent)`` (a process is killed, an in-process node
    destroyed), announced as EXITED (docs/faults.md), reported, and removed from ``stops``.

    :param stops: agent id -> simulated time of its stop [s] (``Scenario.agent_stops``), consumed.
    """
    latest = watch.latest
    if latest is None:
        return
    for agent, at_s in list(stops.items()):
        if latest[0] >= at_s:
            stop(agent)
            watch.announce_exit(agent, f"stopped by the scenario ({STOP_AGENT})")
            report(f"stopped agent {agent} at t = {latest[0]:.2f} s (scenario fault {STOP_AGENT})")
            del stops[agent]


def unanswered_at_start(now: float, latest_t: float | None, latest_wall: float | None, answered: Collection[int],
                        candidates: Iterable[int], after_s: float = UNANSWERED_START_S) -> list[int]:
    """The ``candidates`` that have not answered a step while the run has stood at step 0 for
    ``after_s`` (none otherwise: a run that moves on has had every live agent's answer).

    :param now: wall time [s], the clock of ``latest_wall``.
    :param latest_t: simulated time of the newest ground truth (None: none yet) [s].
    :param latest_wall: wall time it arrived [s].
    :param answered: agents known to have answered a step.
    """
    if latest_t is None or latest_t > 0.0 or latest_wall is None or now - latest_wall < after_s:
        return []
    return sorted(set(candidates) - set(answered))


def await_run_stats(executor, watch: GroundTruthWatch) -> None:
    """Spin until /sim/run_stats is in (it goes out just before the final ground truth), bounded."""
    deadline = time.monotonic() + RUN_STATS_WAIT_S
    while watch.timing is None and watch.latest is not None and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)



def failed_run_code(simulator_code: int) -> int:
    """The run's exit code when the simulator ended with ``simulator_code`` != 0: a divergence
    and a shared domain keep their own, anything else is EXIT_FAILED."""
    return simulator_code if simulator_code in (EXIT_DIVERGED, EXIT_DOMAIN_SHARED) else EXIT_FAILED


def print_summary(plan: RunPlan, watch: GroundTruthWatch, report, timings: list | None = None,
                  mixed: bool = False) -> None:
    """Print the run's summary; the simulator's RunTiming, if it came, is appended to ``timings``.

    :param mixed: another run shared the domain: what the watch took came from both, so only the
        recording is listed.
    """
    if mixed:
        report("no formation summary: the ground truth on this domain came from two runs")
    else:
        if timings is not None and watch.timing is not None:
            timings.append(watch.timing)
        for line in watch.summary(plan.scenario.timing.duration_s).lines():
            report(line)
        timeline = watch.timeline(plan.scenario.timing.period_s)
        report("faults: " + ("none" if not timeline else f"{len(timeline)} entries (docs/faults.md)"))
        for line in timeline:
            report(f"  {line}")
        if watch.first_wall is not None:
            report(f"start-up: first step {watch.first_wall - watch.created:.2f} s after the launch")
        for line in watch.timing.lines() if watch.timing is not None else ["timing: no /sim/run_stats received"]:
            report(line)
    if plan.bag is not None and (plan.bag / "metadata.yaml").exists():
        import yaml
        info = yaml.safe_load((plan.bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
        report(f"recorded {info['message_count']} messages on {len(counts)} topics into {plan.bag}")
        for topic in sorted(counts):
            report(f"  {counts[topic]:8d}  {topic}")
    report(f"run folder: {plan.run_dir}")
