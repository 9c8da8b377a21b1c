"""``hetform report``: how well a recorded run formed, from the recorded ground truth.

Everything except the controller modes comes from ``/sim/ground_truth`` (the simulator's true
poses and the true formation error e_i = p_i - sum_j w_ij (p_j + d_ij(t)) of Eq. (5), with the
weights in force) and from the recording itself, never from what the agents believe:
- RMS over followers of |e_i| (position) and of its x, y, theta components (Figs. 5 and 7),
  at checkpoints; settling time = the first time after which the position RMS stays below
  0.1 m to the end; the largest |e_i| and the largest RMS, from t = 0 and after settling; the
  heading RMS;
- messages lost: for each per-step topic, the ground-truth steps whose stamp it lacks (link
  topics separately, since link faults drop those on purpose), and gaps in the publishers'
  DDS sequence numbers where a topic had one publisher;
- the real-time factor: simulated span / wall span of the ground truth as received;
- timing: the simulator's own account of the run from ``/sim/run_stats`` (achieved RTF,
  realtime overruns and lag, per agent commands on time / late / missing and their latency),
  when the bag has it (docs/realtime.md).
The time spent in each controller mode is taken from the agents' own ``/agent_<i>/status``,
and is labelled so. The fault timeline (:mod:`hetform_bringup.timeline`, docs/faults.md) lists
every death, rejoin and actuator watchdog the simulator recorded on ``/sim/agent_events``, the
agents' HOLD and DEGRADED periods, and the true speed of each vehicle involved at that instant
and at the end (a dead robot with zero input coasts: its model is frictionless).

``load_run`` turns a bag into plain numpy arrays (:class:`RunData`); the metrics are pure
functions of those arrays, shared with ``plot.py``.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import yaml
from rclpy.serialization import deserialize_message

from hetform_agent.common import EXIT_FAILED, EXIT_OK, LEADER_ID, LINK_TIMEOUT_PERIODS, stamp_to_ns
from hetform_agent.topics import (
    AGENT_EVENTS_TOPIC, CLOCK_TOPIC, GNSS_TOPIC, GROUND_TRUTH_TOPIC, RUN_STATS_TOPIC, cmd_topic, motion_topic,
    neighbor_motion_topic, relative_pose_topic, status_topic,
)
from hetform_bringup.bag import BAG_ARGUMENT_HELP, BagError, BagReader, TopicInfo, header_stamp_ns, stamp_first
from hetform_bringup.interfaces import msg_definition, type_hash
from hetform_bringup.recorder import ATTACHMENT_KEY, SCENARIO_ATTACHMENT, WALL_END_KEY, WALL_START_KEY
from hetform_bringup.timeline import AgentEventRecord, mode_periods, timeline_lines
from hetform_bringup.topic_patterns import I, J, topic_pattern
from hetform_msgs.msg import AgentEvent, FormationStatus, GroundTruth, RunStats
from hetform_sim.messages import run_timing_of
from hetform_sim.timekeeping import RunTiming

SETTLING_THRESHOLD_M = 0.1
LINK_DEBOUNCE_STEPS = int(LINK_TIMEOUT_PERIODS)  # the default link_timeout: shorter drops are packet loss
_STATUS = topic_pattern(status_topic(I))
_RELATIVE_POSE = topic_pattern(relative_pose_topic(I, J))
_LINK = topic_pattern(relative_pose_topic(I, J), neighbor_motion_topic(I, J))
_PER_STEP = topic_pattern(motion_topic(I), cmd_topic(I), status_topic(I), GNSS_TOPIC, CLOCK_TOPIC)


class ReportError(Exception):
    """A bag that has nothing to report on, or a checkpoint outside the run."""


def topic_decoder(info: TopicInfo, message_type: type) -> Callable[[bytes], Any]:
    """How to decode one recorded topic: as today's type (rclpy) when the bag's type hash is
    today's, else by the definition recorded with it (mcap_ros2): a bag of an earlier layout of
    the type, read as today's, has every later field at the wrong offset."""
    if info.type_hash and info.type_hash == type_hash(info.type_name):
        return lambda data: deserialize_message(data, message_type)
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory
    schema = Schema(id=1, name=info.type_name, encoding="ros2msg", data=info.definition.encode())
    return DecoderFactory().decoder_for("cdr", schema)


def mode_names() -> dict[int, str]:
    """FormationStatus mode constants, value -> name, read from the message definition."""
    text = msg_definition("hetform_msgs/msg/FormationStatus")
    return {int(v): n for n, v in re.findall(r"^\s*uint8\s+([A-Z_]+)\s*=\s*(\d+)", text, flags=re.M)}


@dataclass(frozen=True)
class RunData:
    """A recorded run as arrays; K ground-truth steps, N vehicles (leader first).

    ``error`` is the true formation error (x, y, theta) of Eq. (5); ``link_up[(j, i)]`` says per
    step whether edge j -> i delivered (a relative pose stamped with that step was recorded);
    ``modes[i]`` = (stamps [s], modes) from agent i's status; ``stamps[topic]`` the header
    stamps [ns] of every recorded message of a stamped topic, ``sequences[topic]`` their DDS
    publication sequence numbers (0 = unknown), ``publishers[topic]`` how many publishers it had.
    """

    t: np.ndarray
    ids: tuple[int, ...]
    kinds: tuple[str, ...]
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    error: np.ndarray
    edges: tuple[tuple[int, int], ...]
    link_up: dict[tuple[int, int], np.ndarray]
    modes: dict[int, tuple[np.ndarray, np.ndarray]]
    stamps: dict[str, np.ndarray]
    sequences: dict[str, np.ndarray]
    publishers: dict[str, int]
    counts: dict[str, int]
    scenario_text: str | None
    custom_data: dict[str, str] = field(default_factory=dict)
    name: str = ""
    events: tuple[AgentEventRecord, ...] = ()
    timing: RunTiming | None = None
    """The simulator's /sim/run_stats, if recorded."""

    @property
    def followers(self) -> np.ndarray:
        """Column indices of the followers (every vehicle but the leader)."""
        return np.array([n for n, i in enumerate(self.ids) if i != LEADER_ID], dtype=int)

    @property
    def dt(self) -> float:
        """Step period [s] (median spacing of the ground truth)."""
        return round(float(np.median(np.diff(self.t))), 9) if len(self.t) > 1 else 0.0  # stamps are in ns

    @property
    def desired(self) -> np.ndarray:
        """Desired positions p_i* = sum_j w_ij (p_j + d_ij(t)) = p_i - e_i (Eq. 5), shape (K, N, 2)."""
        return np.stack([self.x - self.error[:, :, 0], self.y - self.error[:, :, 1]], axis=-1)

    def index(self, t_s: float) -> int:
        """The step nearest to time ``t_s``."""
        return int(np.argmin(np.abs(self.t - t_s)))


def _scenario_text(reader: BagReader) -> str | None:
    if SCENARIO_ATTACHMENT in reader.attachments:
        return reader.attachments[SCENARIO_ATTACHMENT].decode()
    return reader.custom_data.get(ATTACHMENT_KEY + SCENARIO_ATTACHMENT)


def scenario_name(text: str | None, fallback: str) -> str:
    """The ``name`` of a scenario text, or ``fallback``."""
    try:
        doc = yaml.safe_load(text) if text else None
    except yaml.YAMLError:
        doc = None
    return str(doc["name"]) if isinstance(doc, dict) and doc.get("name") else fallback


def _scenario_edges(text: str | None) -> tuple[tuple[int, int], ...]:
    """Edges from the scenario (when the bag has no link topics to show them)."""
    # Imported here: only recordings without link topics need the scenario parser.
    from hetform_bringup.scenario import ScenarioError, loads
    try:
        return tuple((j, i) for j, i, _ in loads(text).edges()) if text else ()
    except ScenarioError:
        return ()


def load_run(bag: str | Path) -> RunData:
    """Read a recording into :class:`RunData`.

    :raises BagError: not a readable bag.
    :raises ReportError: the bag has no ground truth.
    """
    with BagReader(bag) as reader:
        if reader.topics.get(GROUND_TRUTH_TOPIC) is None or not reader.topics[GROUND_TRUTH_TOPIC].message_count:
            raise ReportError(f"{reader.path}: no {GROUND_TRUTH_TOPIC} recorded, nothing to compute from")
        stamped = {t for t, info in reader.topics.items() if stamp_first(info.definition)}
        stamps: dict[str, list[int]] = {t: [] for t in stamped}
        sequences: dict[str, list[int]] = {t: [] for t in reader.topics}
        truths: list[GroundTruth] = []
        statuses: dict[int, list[tuple[int, int]]] = {}
        events: list[AgentEventRecord] = []
        timing = None
        decoders: dict[str, Callable[[bytes], Any]] = {}

        def decode(topic: str, data: bytes, message_type: type) -> Any:
            if topic not in decoders:
                decoders[topic] = topic_decoder(reader.topics[topic], message_type)
            return decoders[topic](data)

        for m in reader.messages():
            sequences[m.topic].append(m.sequence)
            if m.topic in stamped:
                stamps[m.topic].append(header_stamp_ns(m.data))
            if m.topic == GROUND_TRUTH_TOPIC:
                truths.append(decode(m.topic, m.data, GroundTruth))
            elif m.topic == RUN_STATS_TOPIC:
                timing = run_timing_of(decode(m.topic, m.data, RunStats))
            elif (match := _STATUS.match(m.topic)) is not None:
                status = decode(m.topic, m.data, FormationStatus)
                statuses.setdefault(int(match.group(1)), []).append((header_stamp_ns(m.data), status.mode))
            elif m.topic == AGENT_EVENTS_TOPIC:
                event = decode(m.topic, m.data, AgentEvent)
                events.append(AgentEventRecord(header_stamp_ns(m.data) * 1e-9, int(event.id), int(event.event),
                                               event.reason))
        text = _scenario_text(reader)
        custom, counts, name = dict(reader.custom_data), reader.counts, reader.path.name
        publishers = {t: len(info.qos) for t, info in reader.topics.items()}
    truths.sort(key=lambda g: (g.header.stamp.sec, g.header.stamp.nanosec))
    ids = tuple(int(v.id) for v in truths[0].vehicles)
    kinds = tuple(v.vehicle_type for v in truths[0].vehicles)
    column = {i: n for n, i in enumerate(ids)}
    shape = (len(truths), len(ids))
    x, y, theta = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, np.nan)
    error = np.full(shape + (3,), np.nan)
    for k, truth in enumerate(truths):
        for v in truth.vehicles:
            n = column.get(v.id)
            if n is not None:
                x[k, n], y[k, n], theta[k, n] = v.x, v.y, v.theta
                error[k, n] = v.formation_error
    gt_ns = np.array([stamp_to_ns(g.header.stamp.sec, g.header.stamp.nanosec) for g in truths], dtype=np.int64)
    link_up: dict[tuple[int, int], np.ndarray] = {}
    for topic, values in stamps.items():
        match = _RELATIVE_POSE.match(topic)
        if match is not None:
            up = np.isin(gt_ns, np.array(values, dtype=np.int64))
            if len(up) > 1:
                up[-1] = up[-2]  # the final state after the last step carries no link messages
            link_up[(int(match.group(2)), int(match.group(1)))] = up
    edges = tuple(sorted(link_up)) or _scenario_edges(text)
    modes = {i: (np.array([s for s, _ in v]) * 1e-9, np.array([m for _, m in v], dtype=int))
             for i, v in sorted(statuses.items())}
    for i in modes:
        order = np.argsort(modes[i][0], kind="stable")
        modes[i] = (modes[i][0][order], modes[i][1][order])
    return RunData(t=gt_ns * 1e-9, ids=ids, kinds=kinds, x=x, y=y, theta=theta, error=error, edges=edges,
                   link_up=link_up, modes=modes,
                   stamps={t: np.array(v, dtype=np.int64) for t, v in stamps.items()},
                   sequences={t: np.array(v, dtype=np.int64) for t, v in sequences.items()},
                   publishers=publishers, counts=counts, scenario_text=text, custom_data=custom,
                   name=scenario_name(text, name), events=tuple(sorted(events, key=lambda e: (e.t, e.agent))),
                   timing=timing)


# --- metrics: pure functions of arrays --------------------------------------------------------

def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def rms_series(error: np.ndarray, followers: np.ndarray) -> dict[str, np.ndarray]:
    """RMS over followers of the formation error, RMS([.]_i) of Sec. 6 (Figs. 5, 7).

    :param error: (K, N, 3) formation error x, y, theta (Eq. 5).
    :param followers: column indices to average over.
    :returns: ``x``, ``y``, ``theta`` (wrapped) and ``p`` = RMS of |(e_x, e_y)|, each (K,).
    """
    e = error[:, followers, :]
    ex, ey, eth = e[..., 0], e[..., 1], wrap_angle(e[..., 2])
    return {"x": np.sqrt(np.mean(ex**2, axis=1)), "y": np.sqrt(np.mean(ey**2, axis=1)),
            "theta": np.sqrt(np.mean(eth**2, axis=1)), "p": np.sqrt(np.mean(ex**2 + ey**2, axis=1))}


def error_norms(error: np.ndarray) -> np.ndarray:
    """|e_i| = |(e_x, e_y)| per step and vehicle, shape (K, N)."""
    return np.hypot(error[..., 0], error[..., 1])


def settling_time(t: np.ndarray, rms: np.ndarray, threshold: float = SETTLING_THRESHOLD_M) -> float | None:
    """First time after which ``rms`` stays below ``threshold`` to the end; None if it never does."""
    above = np.flatnonzero(~(rms < threshold))
    if len(above) == 0:
        return float(t[0])
    return None if above[-1] == len(t) - 1 else float(t[above[-1] + 1])


@dataclass(frozen=True)
class LinkEvent:
    """Edge source -> target went down (``up`` False) or came back at ``t`` [s]."""

    t: float
    source: int
    target: int
    up: bool


def link_events(t: np.ndarray, link_up: dict[tuple[int, int], np.ndarray],
                debounce: int = LINK_DEBOUNCE_STEPS) -> list[LinkEvent]:
    """Changes of each edge's delivery that last at least ``debounce`` steps, in time order.

    An edge that never delivered is not an event; single lost packets are not either.
    """
    events = []
    for (j, i), up in sorted(link_up.items()):
        state = bool(up[0])
        for k in np.flatnonzero(up[1:] != up[:-1]) + 1:
            if bool(up[k]) != state and np.all(up[k:k + debounce] == up[k]):
                state = bool(up[k])
                events.append(LinkEvent(float(t[k]), j, i, state))
    return sorted(events, key=lambda e: (e.t, e.source, e.target))


def time_in_modes(modes: np.ndarray, dt: float, names: dict[int, str]) -> dict[str, float]:
    """Seconds spent in each controller mode: one control period per reported step."""
    return {names.get(int(m), str(int(m))): float(np.count_nonzero(modes == m) * dt) for m in np.unique(modes)}


def missing_steps(gt_ns: np.ndarray, stamps: np.ndarray) -> int:
    """Ground-truth steps whose stamp a per-step topic lacks.

    The last ground truth is the final state after the last step: nothing else is due for it.
    """
    expected = gt_ns[:-1]
    return int(len(expected) - np.count_nonzero(np.isin(expected, stamps)))


def sequence_gaps(sequences: np.ndarray) -> int | None:
    """Messages missing between a single publisher's first and last DDS sequence number; None if unknown."""
    if len(sequences) == 0 or np.any(sequences == 0):
        return None
    unique = np.unique(sequences)
    return int(unique[-1] - unique[0] + 1 - len(unique))


def real_time_factor(t: np.ndarray, custom_data: dict[str, str]) -> float | None:
    """Simulated span / wall span of the ground truth as the recorder received it."""
    try:
        wall_s = (int(custom_data[WALL_END_KEY]) - int(custom_data[WALL_START_KEY])) * 1e-9
    except (KeyError, ValueError):
        return None
    return float((t[-1] - t[0]) / wall_s) if wall_s > 0 else None


def default_checkpoints(t0: float, t1: float) -> list[float]:
    """Every 5 s from the start and the end (0, mid and end for runs under 10 s)."""
    if t1 - t0 < 10.0:
        return [t0, 0.5 * (t0 + t1), t1]
    points = list(np.arange(t0, t1, 5.0))
    return [float(p) for p in points] + ([t1] if t1 - points[-1] > 1e-9 else [])


def check_times(run: RunData, times: Sequence[float]) -> list[float]:
    """The times, validated against the run's span.

    :raises ReportError: for a time outside the run.
    """
    half = 0.5 * run.dt
    outside = [t for t in times if not run.t[0] - half <= t <= run.t[-1] + half]
    if outside:
        raise ReportError(f"time {outside[0]:g} s is outside the run ({run.t[0]:g} to {run.t[-1]:g} s)")
    return list(times)


def speed(run: RunData, agent: int, t_s: float) -> float:
    """The true speed of ``agent``'s vehicle [m/s] at the step nearest ``t_s`` (backward difference of positions)."""
    n, k = run.ids.index(agent), max(1, run.index(t_s))
    return float(math.hypot(run.x[k, n] - run.x[k - 1, n], run.y[k, n] - run.y[k - 1, n]) / (run.t[k] - run.t[k - 1]))


def fault_timeline(run: RunData) -> dict:
    """Deaths, rejoins, watchdogs (simulator) and HOLD / DEGRADED periods (agents), with the vehicles' speeds."""
    periods = mode_periods(run.modes, run.dt, mode_names())
    involved = {e.agent: e.t for e in reversed(run.events)} | {p.agent: p.start_s for p in reversed(periods)}
    speeds = {str(i): {"at_s": t, "speed_mps": speed(run, i, t), "end_speed_mps": speed(run, i, float(run.t[-1]))}
              for i, t in sorted(involved.items()) if i in run.ids and len(run.t) > 1}
    return {"source": f"{AGENT_EVENTS_TOPIC} (the simulator) and the agents' own status (modes)",
            "events": [{"t_s": e.t, "agent": e.agent, "event": int(e.event), "reason": e.reason} for e in run.events],
            "periods": [{"agent": p.agent, "mode": p.mode, "start_s": p.start_s, "end_s": p.end_s} for p in periods],
            "lines": timeline_lines(run.events, periods, float(run.t[-1]), run.dt),
            "vehicle_speed": speeds}


# --- the report -----------------------------------------------------------------------------

def make_report(run: RunData, checkpoints: Sequence[float] | None = None,
                threshold_m: float = SETTLING_THRESHOLD_M) -> dict:
    """Every number of ``hetform report`` as a JSON-ready dict."""
    t, followers = run.t, run.followers
    rms = rms_series(run.error, followers)
    norms = error_norms(run.error)[:, followers]
    at = check_times(run, checkpoints) if checkpoints else default_checkpoints(float(t[0]), float(t[-1]))
    settled = settling_time(t, rms["p"], threshold_m)

    def worst(mask: np.ndarray) -> dict | None:
        if not np.any(mask):
            return None
        k, n = np.unravel_index(np.nanargmax(np.where(mask[:, None], norms, -np.inf)), norms.shape)
        return {"m": float(norms[k, n]), "agent": run.ids[followers[n]], "t_s": float(t[k])}

    after = t >= settled if settled is not None else np.zeros_like(t, dtype=bool)
    heading = np.abs(wrap_angle(run.error[:, followers, 2]))
    names = mode_names()
    gt_ns = run.stamps[GROUND_TRUTH_TOPIC]
    expected_steps = int(round((t[-1] - t[0]) / run.dt)) + 1 if run.dt > 0 else len(t)
    per_topic = {}
    for topic in sorted(run.counts):
        entry: dict = {"recorded": run.counts[topic]}
        kind = ("ground_truth" if topic == GROUND_TRUTH_TOPIC else "link" if _LINK.match(topic)
                else "per_step" if _PER_STEP.match(topic) else "other")
        entry["kind"] = kind
        if topic == GROUND_TRUTH_TOPIC:
            entry["missing_steps"] = expected_steps - len(np.unique(gt_ns))
        elif kind != "other" and topic in run.stamps:
            entry["missing_steps"] = missing_steps(gt_ns, run.stamps[topic])
        if run.publishers.get(topic) == 1:
            entry["sequence_gaps"] = sequence_gaps(run.sequences[topic])
        per_topic[topic] = entry
    return {
        "bag": run.name,
        "steps": len(t), "dt_s": run.dt, "start_s": float(t[0]), "end_s": float(t[-1]),
        "followers": [run.ids[n] for n in followers],
        "source": "recorded /sim/ground_truth (true formation error, Eq. 5)",
        "rms_at": [{"t_s": float(t[run.index(c)]), "rms_m": float(rms["p"][run.index(c)]),
                    "x_m": float(rms["x"][run.index(c)]), "y_m": float(rms["y"][run.index(c)]),
                    "theta_rad": float(rms["theta"][run.index(c)])} for c in at],
        "settling": {"threshold_m": threshold_m, "time_s": settled},
        "max_error": {"from_start": worst(np.ones_like(t, dtype=bool)), "after_settling": worst(after)},
        "max_rms_m": {"from_start": float(np.max(rms["p"])),
                      "after_settling": float(np.max(rms["p"][after])) if np.any(after) else None},
        "heading_error": {"final_rms_rad": float(rms["theta"][-1]),
                          "max_after_settling_rad": float(np.max(heading[after])) if np.any(after) else None},
        "final_rms_m": float(rms["p"][-1]),
        "link_events": [{"t_s": e.t, "source": e.source, "target": e.target, "up": e.up}
                        for e in link_events(t, run.link_up)],
        "faults": fault_timeline(run),
        "modes_s": {"source": "the agents' own /agent_<i>/status (self-reported)",
                    "agents": {str(i): time_in_modes(m, run.dt, names) for i, (_, m) in run.modes.items()}},
        "messages": {
            "per_topic": per_topic,
            "lost": sum(e.get("missing_steps", 0) for e in per_topic.values()
                        if e["kind"] in ("ground_truth", "per_step")),
            "links_not_delivered": sum(e.get("missing_steps", 0) for e in per_topic.values() if e["kind"] == "link"),
            "sequence_gaps": sum(e.get("sequence_gaps") or 0 for e in per_topic.values()),
        },
        "real_time_factor": real_time_factor(t, run.custom_data),
        "timing": run.timing.as_dict() if run.timing is not None else None,
    }


def format_report(report: dict) -> str:
    """The report as text for a terminal."""
    def num(v: float | None, unit: str, fmt: str = ".4f") -> str:
        return "n/a" if v is None else f"{v:{fmt}} {unit}"
    lines = [f"{report['bag']}: {report['steps']} steps of {report['dt_s'] * 1e3:.1f} ms, "
             f"{report['start_s']:g} to {report['end_s']:g} s; followers {report['followers']}",
             f"from {report['source']}", "", "formation error RMS over followers:",
             f"  {'t [s]':>8} {'|p| [m]':>10} {'x [m]':>10} {'y [m]':>10} {'theta [rad]':>12}"]
    lines += [f"  {r['t_s']:8.2f} {r['rms_m']:10.4f} {r['x_m']:10.4f} {r['y_m']:10.4f} {r['theta_rad']:12.4f}"
              for r in report["rms_at"]]
    s = report["settling"]
    lines.append(f"settling time (RMS stays below {s['threshold_m']:g} m): "
                 + ("never" if s["time_s"] is None else f"{s['time_s']:.2f} s"))
    for label, key in (("max |e_i| from t=0", "from_start"), ("max |e_i| after settling", "after_settling")):
        w = report["max_error"][key]
        where = "n/a" if w is None else f"{w['m']:.4f} m (agent {w['agent']}, t = {w['t_s']:.2f} s)"
        lines.append(f"{label}: {where}")
    m = report["max_rms_m"]
    lines.append(f"max RMS from t=0: {num(m['from_start'], 'm')}, after settling: {num(m['after_settling'], 'm')}")
    h = report["heading_error"]
    lines.append(f"heading error: final RMS {num(h['final_rms_rad'], 'rad')}, "
                 f"max after settling {num(h['max_after_settling_rad'], 'rad')}")
    for e in report["link_events"]:
        lines.append(f"link {e['source']} -> {e['target']} {'back' if e['up'] else 'lost'} at {e['t_s']:.2f} s")
    faults = report["faults"]
    lines += ["", f"faults ({faults['source']}):"] + [f"  {line}" for line in faults["lines"] or ["none"]]
    for agent, v in faults["vehicle_speed"].items():
        lines.append(f"  agent {agent} speed: {v['speed_mps']:.3f} m/s at {v['at_s']:.2f} s, "
                     f"{v['end_speed_mps']:.3f} m/s at the end")
    lines += ["", f"time in controller mode ({report['modes_s']['source']}):"]
    for agent, modes in report["modes_s"]["agents"].items():
        lines.append(f"  agent {agent}: " + ", ".join(f"{m} {v:.2f} s" for m, v in modes.items()))
    msgs = report["messages"]
    lines += ["", f"messages lost: {msgs['lost']} steps missing on per-step topics, "
                  f"{msgs['sequence_gaps']} DDS sequence gaps; link messages not delivered: "
                  f"{msgs['links_not_delivered']} (link faults drop these on purpose)"]
    for topic, e in msgs["per_topic"].items():
        extra = f", {e['missing_steps']} steps missing" if e.get("missing_steps") else ""
        lines.append(f"  {topic:<56} {e['recorded']:>8}{extra}")
    lines.append(f"real-time factor: {num(report['real_time_factor'], 'x', '.2f')}")
    lines += ["", "timing (the simulator's /sim/run_stats):"]
    timing = report["timing"]
    lines += [f"  {line}" for line in (RunTiming.from_dict(timing).lines() if timing is not None else ["not recorded"])]
    return "\n".join(lines)


def parse_times(text: str) -> list[float]:
    """``"0,25,45"`` -> [0.0, 25.0, 45.0].

    :raises ReportError: for anything that is not a comma-separated list of numbers.
    """
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ReportError(f"--at wants comma-separated seconds like 0,25,45, got '{text}'") from None
    if not values or not all(math.isfinite(v) for v in values):
        raise ReportError(f"--at wants comma-separated seconds like 0,25,45, got '{text}'")
    return values


def add_report_arguments(subparsers) -> argparse.ArgumentParser:
    """Add ``hetform report`` to the CLI's subparsers; returns its parser."""
    parser = subparsers.add_parser(
        "report", help="formation metrics of a recording (from its ground truth)",
        description="RMS formation error at checkpoints, settling time, max and heading error, time per "
                    "controller mode, messages lost and real-time factor of a recorded run.")
    parser.add_argument("bag", help=BAG_ARGUMENT_HELP)
    parser.add_argument("--json", action="store_true", help="print JSON instead of text")
    parser.add_argument("--at", metavar="T1,T2,...", help="checkpoint times [s] (default: every 5 s and the end)")
    parser.add_argument("--threshold", type=float, default=SETTLING_THRESHOLD_M, metavar="M",
                        help=f"settling threshold on the RMS [m] (default {SETTLING_THRESHOLD_M:g})")
    parser.set_defaults(handler=run_report)
    return parser


def run_report(args: argparse.Namespace) -> int:
    """``hetform report``: prints the report; 1 (one line on stderr) for a bad bag or option."""
    try:
        at = parse_times(args.at) if args.at else None
        if not (math.isfinite(args.threshold) and args.threshold > 0.0):
            raise ReportError(f"--threshold must be a positive number of metres, got {args.threshold:g}")
        report = make_report(load_run(args.bag), at, args.threshold)
    except (BagError, ReportError) as exc:
        print(f"hetform report: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return EXIT_OK
