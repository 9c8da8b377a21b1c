"""The simulator node: the pure :class:`~hetform_sim.world.World` as ROS topics (docs/design.md sections 1-3).

Node ``simulator`` in namespace ``/sim``; parameters in :mod:`hetform_sim.parameters`. Topics,
with names and QoS from :mod:`hetform_agent.topics` (which says why each QoS was chosen):

- ``/clock`` (rosgraph_msgs/Clock) = t_k, every step;
- ``/sim/ground_truth`` (GroundTruth, frame "world"): every vehicle, leader first, with its
  true formation error (Eq. 5, weights in force), every step and after the last one;
- per directed edge j -> i only: ``/agent_<i>/neighbors/agent_<j>/relative_pose`` and
  ``.../motion``, stamped with their sample time (older under a delay fault), nothing while
  the edge is broken or the sample is lost;
- ``/agent_0/gnss`` (PointStamped, frame "world"), vehicle leader only;
- ``/agent_<i>/motion`` (BodyMotion) of every agent with a plant, last in each step, whose
  ``links_up`` lists (lockstep) the neighbors whose two link messages were sent in this step
  (``links_stamps`` gives their stamps when one is a delayed sample older than t_k);
- ``/sim/markers`` (MarkerArray) every ``markers_rate_hz`` of simulated time;
- ``/sim/agent_events`` (AgentEvent): each agent's death, rejoin and actuator watchdog changes.
It subscribes to ``/agent_<i>/cmd`` (ControlInput; the ``actuators`` are applied, tau1/tau2
ignored), to ``/hetform/<name>/progress`` (rosgraph_msgs/Clock) of each participant and to
``/hetform/launcher/node_exits`` (AgentEvent EXITED: an agent's process ended).

Liveness (docs/faults.md): an agent is alive in lockstep while it answers (it is given up when
its cmd publisher leaves the graph, when the launcher reports its process gone, or after
``agent_timeout_s``), in realtime while its cmd publisher exists and its command is fresh. A
dead agent's broadcast is silenced in the world (its neighbors lose the link); it rejoins
when it answers again. An agent gone before the start fails the start gate at once.

Lockstep is a state machine driven by callbacks plus a short wall timer, never a blocking
loop, so it runs alone or in one executor with in-process agents:
STARTING (timer: wait until every per-agent topic is matched and every participant reported)
-> RUNNING (step k is out; the command that completes it, or the progress report that
releases it, integrates to t_{k+1} and publishes step k+1 at once; the timer re-sends
unanswered steps and gives up on dead agents and participants) -> FINISHING (the last ground
truth is out; wait for participants to report it) -> DONE (``done`` holds the RunOutcome).
Realtime (docs/realtime.md): after the same start gate, step k is due at start + k h on the
steady clock; a wall timer at ``control_rate_hz`` publishes every step that is due (catching up
after a late tick: the missed steps are integrated and recorded but get no sensor messages,
within one period of work per tick, and do not age a command for the actuator watchdog), with
the newest valid command of each agent held; a step published more than half a period late is
an overrun, counted and logged at most once per second with its lag. The same topics go out
(``links_up`` empty); participants gate only the start and the end (a wall clock cannot wait
for them).

Both modes keep a :class:`~hetform_sim.timekeeping.CommandLedger` (commands on time, late or
missing per agent, and their latency on this node's clock) and publish the run's
:class:`~hetform_sim.timekeeping.RunTiming` once on ``/sim/run_stats`` (RunStats, latched) just
before the final ground truth; ``timing`` holds it too.

Every command goes through the world's guards (non-finite or out-of-limit inputs are rejected,
counted, logged at most once per second per agent, and the last valid command is held). A
divergence publishes the ground truth of the diverged instant, then ends the run with
"diverged: agent N at t = X.XXX s" (exit code 3).
"""
from __future__ import annotations

import dataclasses
import enum
import math
import sys
import time
from dataclasses import dataclass
from typing import Any, Callable

import rclpy
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.timer import Timer
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from visualization_msgs.msg import MarkerArray

from hetform_agent import topics
from hetform_agent.common import (
    EXIT_BAD_PARAMETERS, EXIT_DIVERGED, EXIT_DOMAIN_SHARED, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK, LEADER_ID,
    stamp_to_ns,
)
from hetform_agent.executors import (
    make_executor, shutdown_errors_as_shutdown, sigint_through_rclpy_only, spin_until_done,
)
from hetform_msgs.msg import AgentEvent, BodyMotion, ControlInput, GroundTruth, RelativePose, RunStats

from .lockstep import AnswerBook, ProgressGate
from .markers import build_markers
from .messages import (Stamp, clock_message, commanded_actuators, fill_gnss, fill_ground_truth, fill_motion,
                       fill_relative_pose, gnss_message, ground_truth_message, marker_poses, motion_message,
                       relative_pose_message, run_stats_message, set_stamp, stamp_of)
from .parameters import SimulatorParameterError, read_settings, read_world
from .timekeeping import DEFAULT_TOLERANCE_PERIODS, CommandLedger, Deadlines, RunTiming, run_timing
from .world import CommandRejected, Divergence, VehicleTruth, World
from .world_config import WorldConfigError

_TICK_S = 0.02
"""Wall period of the bookkeeping timer (start gate, re-sends, timeouts) [s]."""
_ALONE_CHECK_S = 1.0
"""How often the simulator looks for a second simulator on its ROS domain [s]."""
_SHARED_LINGER_S = 3.0 * _ALONE_CHECK_S
"""How long a simulator that found another stays in the graph before it ends, so that the other,
which looks at its own times and may discover it later, finds it too [s]."""
_ADVANCE_BUDGET_S = 0.015
"""Longest a callback steps on its own when nobody needs to answer (every agent dead) [s]."""
_WAIT_LOG_S = 2.0
"""Wall period of the 'waiting for ...' log while starting [s]."""
_REJECT_LOG_S = 1.0
"""At most one rejected-command warning per agent per this many wall seconds [s]."""
_OVERRUN_LOG_S = 1.0
"""At most one overrun warning per this many wall seconds [s]."""
_RESEND_LOG_S = 1.0
"""At most one re-send warning per this many wall seconds [s]."""

# The default QoS-event handlers are waitables rebuilt into every wait set; on the per-step
# topics they cost a third of the step rate, and all QoS comes from hetform_agent.topics anyway.


class Phase(enum.Enum):
    """Where a run is."""

    STARTING = "starting"
    RUNNING = "running"
    FINISHING = "finishing"
    DONE = "done"


@dataclass(frozen=True)
class RunOutcome:
    """How a run ended: the process exit code, a one-line message and how it kept time."""

    exit_code: int
    message: str
    timing: RunTiming | None = None


class _LinkOut:
    """The two publishers and pre-built messages of one directed edge."""

    __slots__ = ("pose_pub", "pose_msg", "motion_pub", "motion_msg")

    def __init__(self, node: Node, source: int, target: int, qos: QoSProfile) -> None:
        self.pose_pub = node.create_publisher(RelativePose, topics.relative_pose_topic(target, source), qos,
                                              event_callbacks=topics.NO_PUBLISHER_EVENTS)
        self.motion_pub = node.create_publisher(BodyMotion, topics.neighbor_motion_topic(target, source), qos,
                                                event_callbacks=topics.NO_PUBLISHER_EVENTS)
        self.pose_msg = relative_pose_message(target, source)
        self.motion_msg = motion_message(source)

    def publish(self) -> None:
        """Send both messages as they are filled now."""
        self.pose_pub.publish(self.pose_msg)
        self.motion_pub.publish(self.motion_msg)

    def matched(self) -> bool:
        """Both topics have a subscriber (the target agent)."""
        return self.pose_pub.get_subscription_count() > 0 and self.motion_pub.get_subscription_count() > 0


class SimulatorNode(Node):
    """Integrates every plant and plays every sensor and radio link, in lockstep or realtime.

    Constructible in-process (tests pass ``context`` and ``parameter_overrides``) or run as its
    own process by :func:`main`. After construction nothing happens until an executor spins it;
    ``done`` completes with a :class:`RunOutcome` when the run ends.

    Attributes for callers: ``phase``, ``steps`` (control periods integrated), ``rejected``
    (rejected commands per agent), ``unresponsive`` (agents ever given up), ``resends``,
    ``step_rate`` (steps per wall second), ``outcome``, ``timing`` (the run's RunTiming once it ended).

    :raises SimulatorParameterError: for missing, mistyped or inconsistent parameters.
    """

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("simulator", namespace="/sim", **node_kwargs)
        try:
            self.settings = read_settings(self)
            self.world = World(read_world(self, self.settings))
        except WorldConfigError as err:
            self.destroy_node()
            raise SimulatorParameterError(str(err)) from None
        except SimulatorParameterError:
            self.destroy_node()
            raise
        self.done = Future()
        self.outcome: RunOutcome | None = None
        self.phase = Phase.STARTING
        self.steps = 0
        self.resends = 0
        self._lockstep = self.settings.mode == "lockstep"
        self._period_ns = 1e9 / self.settings.control_rate_hz
        self._ledger = CommandLedger(self.world.agent_ids)
        self._deadlines: Deadlines | None = None
        self._next_overrun_log = 0
        self._overruns_logged = 0
        self.timing: RunTiming | None = None
        # An agent that has answered nothing yet is still starting: the start gate's timeout.
        self._answers = AnswerBook(self.world.agent_ids, self.settings.agent_timeout_s, self.settings.resend_s,
                                   first_timeout_s=max(self.settings.agent_timeout_s, self.settings.startup_timeout_s))
        self._gate = ProgressGate(self.settings.participants, self.settings.participant_window,
                                  self.settings.agent_timeout_s)
        self._pending: dict[int, tuple[float, ...]] = {}
        self._stamp = stamp_of(0.0)
        self._delivered: list[tuple[int, int]] = []
        self._fresh: set[tuple[int, int]] = set()
        self._last_reject_log: dict[int, float] = {}
        self._suppressed: dict[int, int] = {}
        self._final_outcome: RunOutcome | None = None
        self._dead: dict[int, str] = {}
        self._timed_out: set[int] = set()
        self.deaths: list[tuple[float, int, str]] = []
        """(t [s], agent, reason) of every death the simulator saw, in order."""
        self._create_endpoints()
        self._create_liveness_endpoints()
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._created_at = time.monotonic()
        self._run_started_at: float | None = None
        self._start_ns = 0
        self._ended_at: float | None = None
        self._next_wait_log = self._created_at + _WAIT_LOG_S
        self._next_alone_check = self._created_at
        self._linger_until = 0.0
        self._tick = self.create_timer(_TICK_S, self._on_tick, clock=self._steady)
        self._realtime_timer: Timer | None = None

    # -- endpoints ------------------------------------------------------------------------------

    def _create_endpoints(self) -> None:
        mode = self.settings.mode
        sensor_qos = topics.sensor_qos(mode)
        world = self.world
        self._clock_pub = self.create_publisher(ClockMsg, topics.CLOCK_TOPIC, topics.clock_qos())
        self._clock_msg = clock_message()
        self._truth_pub = self.create_publisher(GroundTruth, topics.GROUND_TRUTH_TOPIC, topics.record_qos(),
                                                event_callbacks=topics.NO_PUBLISHER_EVENTS)
        self._truth_msg = ground_truth_message(world.ground_truth())
        self._stats_pub = self.create_publisher(RunStats, topics.RUN_STATS_TOPIC, topics.run_stats_qos(),
                                                event_callbacks=topics.NO_PUBLISHER_EVENTS)
        self._markers_every = self.settings.markers_every
        self._markers_pub = (self.create_publisher(MarkerArray, topics.MARKERS_TOPIC, topics.markers_qos())
                             if self._markers_every else None)
        self._links = {(e.source, e.target): _LinkOut(self, e.source, e.target, sensor_qos)
                       for e in world.config.edges}
        self._motion_out = {i: (self.create_publisher(BodyMotion, topics.motion_topic(i), sensor_qos,
                                                      event_callbacks=topics.NO_PUBLISHER_EVENTS), motion_message(i))
                            for i in world.agent_ids}
        self._gnss_out: tuple[Any, PointStamped] | None = None
        if LEADER_ID in world.agent_ids:
            self._gnss_out = (self.create_publisher(PointStamped, topics.GNSS_TOPIC, sensor_qos,
                                                    event_callbacks=topics.NO_PUBLISHER_EVENTS), gnss_message())
        cmd_qos = topics.loop_reader_qos(topics.command_qos(mode), mode, self.settings.lockstep_delivery)
        self._cmd_subs = {i: self.create_subscription(ControlInput, topics.cmd_topic(i), self._cmd_callback(i),
                                                      cmd_qos, event_callbacks=topics.NO_SUBSCRIPTION_EVENTS)
                          for i in world.agent_ids}
        self._progress_subs = {name: self.create_subscription(ClockMsg, topics.progress_topic(name),
                                                              self._progress_callback(name), topics.record_qos())
                               for name in self.settings.participants}

    def _cmd_callback(self, agent_id: int) -> Callable[[ControlInput], None]:
        return lambda msg: self._on_cmd(agent_id, msg)

    def _progress_callback(self, name: str) -> Callable[[ClockMsg], None]:
        return lambda msg: self._on_progress(name, msg)

    # -- public state ---------------------------------------------------------------------------

    @property
    def rejected(self) -> dict[int, int]:
        """Rejected commands so far, per agent."""
        return dict(self.world.rejected)

    @property
    def unresponsive(self) -> set[int]:
        """Agents that were marked unresponsive at some point of the run."""
        return set(self._answers.ever_unresponsive)

    @property
    def step_rate(self) -> float:
        """Control periods integrated per wall second since the first step (0 before it)."""
        if self._run_started_at is None:
            return 0.0
        elapsed = (self._ended_at or time.monotonic()) - self._run_started_at
        return self.steps / elapsed if elapsed > 0.0 else 0.0

    # -- publishing -----------------------------------------------------------------------------

    def _publish_sample(self, final: bool, sensors: bool = True) -> None:
        """Publish step k: GNSS, agent by agent its links and own motion, then /clock and ground truth.

        Agent by agent, so the first agents compute (on the other core) while the simulator still
        publishes to the rest; each agent's own motion comes after its link messages
        (docs/design.md#lockstep). /clock, the ground truth and the markers go last: no agent
        waits for them, and their readers (launcher, recorder) may lag by the participant window.

        :param final: after the last step (or a divergence) only /run_stats, /clock and the
            ground truth go out.
        :param sensors: False for a realtime step skipped while catching up: /clock and the
            ground truth only (the recording keeps every step, no agent gets a stale sample).
        """
        world = self.world
        t = world.t
        stamp = stamp_of(t)
        self._stamp = stamp
        if not final:
            now_ns = time.monotonic_ns()
            if sensors:
                self._ledger.published(self.steps, now_ns)
            if self._deadlines is not None:
                self._record_lag(now_ns)
        else:
            self._publish_run_stats(stamp)
        if final or not sensors:
            self._publish_truth(stamp)
            return
        measurement = world.measure()
        links = measurement.links
        delivered, fresh = self._delivered, self._fresh
        delivered[:] = links
        fresh.clear()
        fresh.update(key for key, link in links.items() if link.t == t)  # both are k * period: exact
        if self._gnss_out is not None:
            publisher, msg = self._gnss_out
            fill_gnss(msg, measurement.gnss, stamp)
            publisher.publish(msg)
        lockstep = self._lockstep
        for agent_id, (publisher, msg) in self._motion_out.items():
            up = measurement.links_up[agent_id]
            for j in up:
                key = (j, agent_id)
                link, out = links[key], self._links[key]
                link_stamp = stamp if key in fresh else stamp_of(link.t)
                fill_relative_pose(out.pose_msg, link, link_stamp)
                fill_motion(out.motion_msg, link.motion, link_stamp)
                out.publish()
            fill_motion(msg, measurement.own[agent_id], stamp)
            if lockstep:
                msg.links_up = list(up)
                # A delayed sample is announced with its own stamp, so the agent waits for it and uses it.
                msg.links_stamps = ([] if all((j, agent_id) in fresh for j in up) else
                                    [Time(sec=sec, nanosec=nsec) for sec, nsec in
                                     (stamp_of(links[(j, agent_id)].t) for j in up)])
            publisher.publish(msg)
        truths = self._publish_truth(stamp)
        if self._markers_every and self.steps % self._markers_every == 0:
            self._markers_pub.publish(build_markers(marker_poses(truths), delivered, self._truth_msg.header.stamp))

    def _publish_truth(self, stamp: Stamp) -> list[VehicleTruth]:
        """/clock and the ground truth of the current step; returns the truths."""
        set_stamp(self._clock_msg.clock, stamp)
        self._clock_pub.publish(self._clock_msg)
        truths = self.world.ground_truth()
        fill_ground_truth(self._truth_msg, truths, stamp)
        self._truth_pub.publish(self._truth_msg)
        return truths

    def _record_lag(self, now_ns: int) -> None:
        """Realtime: the step going out now against its deadline; overruns are logged, rate-limited."""
        deadlines = self._deadlines
        lag_ns = deadlines.record(self.steps, now_ns)
        if lag_ns > deadlines.tolerance_ns and now_ns >= self._next_overrun_log:
            self._next_overrun_log = now_ns + int(_OVERRUN_LOG_S * 1e9)
            since = deadlines.overruns - self._overruns_logged
            self._overruns_logged = deadlines.overruns
            self.get_logger().warning(
                f"realtime overrun: step {self.steps} (t = {self.world.t:.3f} s) published {lag_ns * 1e-6:.1f} ms"
                f" after its deadline; {since} overrun(s) since the last report, {deadlines.overruns} in all")

    def _publish_run_stats(self, stamp: tuple[int, int]) -> None:
        """The run's timing on /sim/run_stats, once, before the final ground truth."""
        wall_ns = time.monotonic_ns() - self._start_ns
        self.timing = run_timing(self.settings.mode, self.settings.control_period_s, wall_ns, self._ledger,
                                 self._deadlines)
        self._stats_pub.publish(run_stats_message(self.timing, stamp))

    def _resend(self, agent_id: int) -> None:
        """Publish the open step's messages to one agent again (it answers with its cached command)."""
        for key in self._delivered:
            if key[1] == agent_id:
                self._links[key].publish()
        if agent_id == LEADER_ID and self._gnss_out is not None:
            self._gnss_out[0].publish(self._gnss_out[1])
        publisher, msg = self._motion_out[agent_id]
        publisher.publish(msg)
        self.resends += 1

    # -- stepping -------------------------------------------------------------------------------

    def _advance(self, sensors: bool = True) -> None:
        """Apply this step's commands (guarded), integrate to t_{k+1}, publish the next step.

        :param sensors: publish its sensor and link messages (see :meth:`_publish_sample`).
        """
        commands, self._pending = self._pending, {}
        t0 = self.world.t
        sample_sent = self._ledger.open_step_sent
        self._ledger.close()
        try:
            rejected = self.world.step(commands, sample_sent)
        except Divergence as err:
            self.steps += 1
            self._publish_sample(final=True)
            self.get_logger().error(str(err))
            self._finish(RunOutcome(EXIT_DIVERGED, str(err)))
            return
        self.steps += 1
        self._report_watchdog(t0)
        for event in rejected:
            self._log_rejection(event)
        final = self.steps >= self.settings.steps
        self._publish_sample(final, sensors)
        if final:
            self._finish(RunOutcome(EXIT_OK, "completed"))
        elif self._lockstep:
            self._answers.open(time.monotonic())

    def _try_advance(self) -> None:
        """Step while every live agent has answered and no participant is too far behind."""
        deadline = time.monotonic() + _ADVANCE_BUDGET_S
        answers, gate = self._answers, self._gate
        while (self.phase is Phase.RUNNING and answers.complete()
               and gate.allows(gate.ahead_limit(self.steps + 1))):
            self._advance()
            if time.monotonic() > deadline:
                break

    def _log_rejection(self, event: CommandRejected) -> None:
        now = time.monotonic()
        if now - self._last_reject_log.get(event.id, -math.inf) < _REJECT_LOG_S:
            self._suppressed[event.id] = self._suppressed.get(event.id, 0) + 1
            return
        more = self._suppressed.pop(event.id, 0)
        self._last_reject_log[event.id] = now
        self.get_logger().warning(
            f"agent {event.id}: command {list(event.command)} at t = {event.t:.3f} s rejected ({event.reason});"
            f" holding its last valid command" + (f" ({more} more rejected since the last report)" if more else ""))

    # -- callbacks ------------------------------------------------------------------------------

    def _on_cmd(self, agent_id: int, msg: ControlInput) -> None:
        if self.phase is not Phase.RUNNING:
            return
        stamp = msg.header.stamp
        newest = self._ledger.received(agent_id, round(stamp_to_ns(stamp.sec, stamp.nanosec) / self._period_ns),
                                       time.monotonic_ns())
        if not self._lockstep:
            # A real actuator applies whatever it received last: an on-time command, else the
            # newest late one, else (nothing new) the world holds the previous one.
            if newest:
                self._pending[agent_id] = commanded_actuators(msg)
            return
        if agent_id in self._dead and self._cmd_subs[agent_id].get_publisher_count() == 0:
            return  # still queued from a node that has left the graph: no sign of life
        counts, revived = self._answers.answer(agent_id, (stamp.sec, stamp.nanosec) == self._stamp)
        if revived:
            self._mark_alive(agent_id, "it answers again")
        if counts:
            self._pending[agent_id] = commanded_actuators(msg)
            if self._answers.complete():
                self._try_advance()

    def _on_progress(self, name: str, msg: ClockMsg) -> None:
        step = round(stamp_to_ns(msg.clock.sec, msg.clock.nanosec) / self._period_ns)
        if self._gate.report(name, step):
            self.get_logger().info(f"participant {name} is reporting again")
        if self.phase is Phase.RUNNING and self._lockstep:
            self._try_advance()
        elif self.phase is Phase.FINISHING:
            self._check_finished()

    def _on_realtime_tick(self) -> None:
        """Step to the newest due step within one period of work; only that one gets sensor messages.

        Behind by several steps (a late tick), the world integrates the missed ones with the held
        commands but sends their sensors to nobody: sensing them late would only load the agents
        with stale work. Each missed step is an overrun, and unsent: nobody's missing command, and it
        does not age a command for the actuator watchdog.
        """
        now_ns = time.monotonic_ns()
        budget_end = now_ns + self._deadlines.period_ns
        due = self._deadlines.due(now_ns)
        while self.phase is Phase.RUNNING and self.steps < due:
            self._advance(sensors=self.steps + 1 >= due)
            if time.monotonic_ns() > budget_end:
                break

    def _on_tick(self) -> None:
        now = time.monotonic()
        if self.phase in (Phase.STARTING, Phase.RUNNING) and not self._alone(now):
            return
        if self.phase is Phase.STARTING:
            self._check_ready(now)
        elif self.phase is Phase.RUNNING and self._lockstep:
            waiting = self._answers.waiting()
            gone = [i for i in waiting if self._cmd_subs[i].get_publisher_count() == 0]
            poll = self._answers.poll(now, gone)
            for agent_id, reason in poll.unresponsive:
                self._mark_dead(agent_id, reason)
            for agent_id in poll.resend:
                self._resend(agent_id)
            if poll.resend:
                self._log_resend(poll.resend)
            self._poll_participants(now, self._gate.ahead_limit(self.steps + 1))
            self._try_advance()
        elif self.phase is Phase.RUNNING:
            self._check_realtime_liveness()
        elif self.phase is Phase.FINISHING:
            self._poll_participants(now, self.steps)
            self._check_finished()

    def _alone(self, now: float) -> bool:
        """False, and the run ends, once a second node of this name is on the domain: two runs on
        one ROS domain mix their topics (each one's agents take the other's samples), so neither
        run's result would mean anything. Checked once a second."""
        if now < self._next_alone_check:
            return True
        self._next_alone_check = now + _ALONE_CHECK_S
        me = (self.get_name(), self.get_namespace())
        if self.get_node_names_and_namespaces().count(me) < 2:
            return True
        message = (f"another {self.get_fully_qualified_name()} is on ROS domain {self.context.get_domain_id()}:"
                   f" two runs on one domain mix their topics, give each its own (--domain)")
        if self.phase is Phase.RUNNING:
            self._publish_run_stats(self._stamp)
        # Ending at once could leave the other run, which had not found this one yet, going on with
        # agents that took this run's samples.
        self._linger_until = now + _SHARED_LINGER_S
        self._finish(RunOutcome(EXIT_DOMAIN_SHARED, message))
        return False

    def _log_resend(self, agents: list[int]) -> None:
        text = (f"step {self.steps} (t = {self.world.t:.3f} s): no answer from agent(s) {agents} within"
                f" {self._answers.resend_period_s:g} s, re-sent their samples ({self.resends} re-sends in all)")
        # One call site per severity: rclpy's throttled logging refuses a call site that changes it.
        if self.steps == 0:  # expected: an agent's reader may match just after step 0 went out
            self.get_logger().info(text, throttle_duration_sec=_RESEND_LOG_S)
        else:
            self.get_logger().warning(text, throttle_duration_sec=_RESEND_LOG_S)

    def _poll_participants(self, now: float, required: int) -> None:
        gone = [n for n, sub in self._progress_subs.items() if sub.get_publisher_count() == 0]
        for name, reason in self._gate.poll(now, required, gone).unresponsive:
            self.get_logger().warning(f"participant {name} unresponsive ({reason}): no longer waiting for it")

    # -- liveness (docs/faults.md) ---------------------------------------------------------------

    def _create_liveness_endpoints(self) -> None:
        self._events_pub = self.create_publisher(AgentEvent, topics.AGENT_EVENTS_TOPIC, topics.record_qos(),
                                                 event_callbacks=topics.NO_PUBLISHER_EVENTS)
        self._exits_sub = self.create_subscription(AgentEvent, topics.NODE_EXITS_TOPIC, self._on_node_exit,
                                                   topics.record_qos(), event_callbacks=topics.NO_SUBSCRIPTION_EVENTS)

    def _publish_event(self, agent_id: int, event: int, reason: str, t: float) -> None:
        msg = AgentEvent(id=agent_id, event=event, reason=reason)
        set_stamp(msg.header.stamp, stamp_of(t))
        self._events_pub.publish(msg)

    def _mark_dead(self, agent_id: int, reason: str) -> None:
        """Agent j's node is gone: silence its broadcast (its radio died with it) and record the death."""
        if agent_id in self._dead:
            return
        t = self.world.t
        self._dead[agent_id] = reason
        self.deaths.append((t, agent_id, reason))
        self.world.set_silent(agent_id, True)
        self._publish_event(agent_id, AgentEvent.DIED, reason, t)
        self.get_logger().warning(f"agent {agent_id} dead at t = {t:.3f} s ({reason}): no longer waiting for it,"
                                  f" its broadcast is silenced, its actuators go to the watchdog")

    def _mark_alive(self, agent_id: int, reason: str) -> None:
        """Agent j's node is back: relay its broadcast again from the next step."""
        if self._dead.pop(agent_id, None) is None:
            return
        t = self.world.t
        self.world.set_silent(agent_id, False)
        self._publish_event(agent_id, AgentEvent.REJOINED, reason, t)
        self.get_logger().info(f"agent {agent_id} rejoined at t = {t:.3f} s ({reason})")

    def _on_node_exit(self, msg: AgentEvent) -> None:
        """The launcher saw agent j's process end: act at once instead of after agent_timeout_s."""
        agent_id = int(msg.id)
        if msg.event != AgentEvent.EXITED or agent_id not in self._cmd_subs:
            return
        reason = f"its process ended: {msg.reason}"
        if self.phase is Phase.STARTING:
            self._complete(RunOutcome(EXIT_FAILED, f"agent {agent_id} is gone before the start ({reason}):"
                                                   f" not starting without it"))
        elif self.phase is Phase.RUNNING:
            if self._lockstep:
                self._answers.give_up(agent_id)
            self._mark_dead(agent_id, reason)
            if self._lockstep:
                self._try_advance()

    def _check_realtime_liveness(self) -> None:
        """Realtime: j is alive while its cmd publisher exists and its command is fresh (no watchdog)."""
        for agent_id, sub in self._cmd_subs.items():
            gone = sub.get_publisher_count() == 0
            stale = agent_id in self.world.timed_out
            if gone or stale:
                self._mark_dead(agent_id, "its cmd publisher left the graph" if gone else
                                f"no command for {self.world.config.command_timeout_s:g} s")
            elif agent_id in self._dead:
                self._mark_alive(agent_id, "its commands are fresh again")

    def _report_watchdog(self, t0: float) -> None:
        """Publish the actuator watchdog's changes of the step that started at t0."""
        now = self.world.timed_out
        if now == self._timed_out:
            return
        action = self.world.config.on_command_timeout
        timeout = self.world.config.command_timeout_s
        for agent_id in sorted(now - self._timed_out):
            self._publish_event(agent_id, AgentEvent.COMMAND_TIMEOUT,
                                f"no valid command for more than {timeout:g} s: {action}", t0)
        for agent_id in sorted(self._timed_out - now):
            self._publish_event(agent_id, AgentEvent.COMMAND_RESUMED, "a valid command arrived", t0)
        self._timed_out = set(now)

    # -- start and end --------------------------------------------------------------------------

    def _missing(self) -> list[str]:
        """What the start gate still waits for, e.g. ['agent 3 (motion, cmd)', 'participant recorder']."""
        missing = []
        for agent_id in sorted(set(self.world.agent_ids) | {target for _, target in self._links}):
            what = []
            if agent_id in self._motion_out and self._motion_out[agent_id][0].get_subscription_count() == 0:
                what.append("motion")
            what += [f"link {j}->{i}" for (j, i), out in self._links.items() if i == agent_id and not out.matched()]
            if agent_id == LEADER_ID and self._gnss_out is not None and self._gnss_out[0].get_subscription_count() == 0:
                what.append("gnss")
            if agent_id in self._cmd_subs and self._cmd_subs[agent_id].get_publisher_count() == 0:
                what.append("cmd")
            if what:
                missing.append(f"agent {agent_id} ({', '.join(what)})")
        return missing + [f"participant {name}" for name in self._gate.missing()]

    def _check_ready(self, now: float) -> None:
        missing = self._missing()
        waited = now - self._created_at
        if not missing:
            self.get_logger().info(
                f"all {len(self._motion_out)} agents and {len(self._gate.names)} participants matched after"
                f" {waited:.2f} s: starting ({self.settings.mode}, {self.settings.steps} steps of"
                f" {self.settings.control_period_s:g} s)")
            self._start(now)
        elif waited >= self.settings.startup_timeout_s:
            self._complete(RunOutcome(EXIT_FAILED, f"startup timeout after {self.settings.startup_timeout_s:g} s:"
                                                   f" still waiting for {', '.join(missing)}"))
        elif now >= self._next_wait_log:
            self._next_wait_log = now + _WAIT_LOG_S
            self.get_logger().info(f"waiting for {', '.join(missing)}")

    def _start(self, now: float) -> None:
        self.phase = Phase.RUNNING
        self._run_started_at = now
        self._start_ns = time.monotonic_ns()
        self._publish_sample(final=False)
        if self._lockstep:
            self._answers.open(now)
            self._try_advance()
            return
        # Realtime: the schedule starts once step 0's sample is out. Fast DDS's first writes to
        # a run's readers took 9 ms, or 340 ms in about one run of three, which made step 1 late
        # by that much (docs/realtime.md#start). The timer's phase is taken when it is created,
        # just after: tick k is never before step k's deadline, so it always finds that step due.
        self._start_ns = time.monotonic_ns()
        period_ns = round(self._period_ns)
        self._deadlines = Deadlines(period_ns, self._start_ns, round(DEFAULT_TOLERANCE_PERIODS * period_ns))
        self._realtime_timer = self.create_timer(self.settings.control_period_s, self._on_realtime_tick,
                                                 clock=self._steady)

    def _finish(self, outcome: RunOutcome) -> None:
        """The last ground truth is out: wait for the participants to report it, then complete."""
        self.phase = Phase.FINISHING
        self._ended_at = time.monotonic()
        self._final_outcome = outcome
        if self._realtime_timer is not None:
            self._realtime_timer.cancel()
        self._check_finished()

    def _check_finished(self) -> None:
        """Complete once the participants have the last step (no step was published before the
        start) and a found second simulator has had its time to find this one."""
        if (self.phase is Phase.FINISHING and time.monotonic() >= self._linger_until
                and (self._run_started_at is None or self._gate.allows(self.steps))):
            self._complete(self._final_outcome)

    def _summary(self, outcome: RunOutcome) -> str:
        rejected = ", ".join(f"agent {i}: {n}" for i, n in self.world.rejected.items() if n) or "none"
        unresponsive = ", ".join(f"agent {i}" for i in sorted(self.unresponsive)) or "none"
        deaths = ", ".join(f"agent {i} at t = {t:.2f} s ({why})" for t, i, why in self.deaths) or "none"
        return (f"run {outcome.message}: {self.steps} steps to t = {self.world.t:.3f} s at {self.step_rate:.1f}"
                f" steps per wall second; rejected commands: {rejected}; unresponsive: {unresponsive};"
                f" deaths: {deaths}; re-sends: {self.resends}")

    def _complete(self, outcome: RunOutcome) -> None:
        self.phase = Phase.DONE
        self._tick.cancel()
        if self._ended_at is None:
            self._ended_at = time.monotonic()
        if self.timing is not None:
            outcome = dataclasses.replace(outcome, timing=self.timing)
        if outcome.exit_code == EXIT_OK or outcome.exit_code == EXIT_DIVERGED:
            self.get_logger().info(self._summary(outcome))
            for line in self.timing.lines() if self.timing is not None else ():
                self.get_logger().info(line)
        else:
            self.get_logger().error(outcome.message)
        self.outcome = outcome
        self.done.set_result(outcome)


def main(args: list[str] | None = None) -> int:
    """Run the simulator as its own process until the run ends.

    :param args: command line (``--ros-args ...``); None means ``sys.argv``.
    :returns: exit code 0 (completed), 1 (could not start), 2 (bad parameters), 3 (diverged),
        6 (another simulator on the domain), 130 (interrupted); for non-zero codes the one-line
        reason goes to stderr.
    """
    sigint_through_rclpy_only()
    try:
        rclpy.init(args=args)
    except _rclpy.RCLError as err:  # e.g. an unreadable --params-file
        print(f"hetform_sim: {str(err).split(', at ')[0]}", file=sys.stderr)
        return EXIT_BAD_PARAMETERS
    try:
        with shutdown_errors_as_shutdown():
            node = SimulatorNode()
    except SimulatorParameterError as err:
        print(f"hetform_sim: {err}", file=sys.stderr)
        rclpy.try_shutdown()
        return EXIT_BAD_PARAMETERS
    except ExternalShutdownException:
        print("interrupted", file=sys.stderr)  # a SIGINT while the node was being built
        rclpy.try_shutdown()
        return EXIT_INTERRUPTED
    executor = make_executor()
    executor.add_node(node)
    try:
        spin_until_done(executor, node.done)
        outcome = node.outcome or RunOutcome(EXIT_INTERRUPTED, "interrupted")
    except (KeyboardInterrupt, ExternalShutdownException):
        outcome = RunOutcome(EXIT_INTERRUPTED, "interrupted")
    finally:
        executor.remove_node(node)
        node.destroy_node()
        # Before the context goes: otherwise the executor's SIGINT guard condition is destroyed by
        # its __del__ at interpreter exit, after the context, and that prints a traceback.
        executor.shutdown()
        rclpy.try_shutdown()
    if outcome.exit_code != EXIT_OK:
        print(outcome.message, file=sys.stderr)
    return outcome.exit_code


if __name__ == "__main__":
    sys.exit(main())
