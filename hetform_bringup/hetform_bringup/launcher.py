"""`hetform run` and `hetform node`: start a scenario's graph, watch it, summarise it.

A run is a folder (``runs/<scenario>-<time>/``) holding the scenario, the generated
``ros__parameters`` file of every node, each process's log and the bag. By default every node
is its own OS process (the simulator, one per agent, the recorder); ``--in-process`` puts them
all in this process on one executor. Start is readiness-gated by the simulator (docs/design.md#lockstep,
step 5), never by sleeps.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from hetform_agent.common import (
    EXIT_DIVERGED, EXIT_FAILED, EXIT_FELL_BEHIND, EXIT_INTERRUPTED, EXIT_NODE_DIED, EXIT_OK,
)

from .check import load_checked
from .params import SIMULATOR_NODE, agent_node_name, write_parameter_files
from .report import SETTLING_THRESHOLD_M, settling_time
from .scenario import STOP_AGENT, Scenario, ScenarioError, load, resolve
from .timeline import AgentEventRecord, mode_periods, timeline_lines

RUNS_DIR = Path("runs")
RUN_STATS_WAIT_S = 2.0
"""Longest the launcher waits for /sim/run_stats after the simulator ended [s]."""
PROGRESS_PERIOD_S = 0.5
SUPERVISE_PERIOD_S = 0.01
"""How often the process-per-node launcher checks its children and the scenario's stop_agent
times between callbacks [s] (a 20-step participant window lets the simulator run ahead that far)."""
RECORDER_NICENESS = 10
"""The recorder process's nice value in a realtime run (docs/realtime.md#recording)."""
LAUNCHER_PARTICIPANT = "launcher"
"""The launcher's ground-truth watch is a lockstep participant: its summary misses no step."""


class LaunchError(Exception):
    """A run that cannot start or ends badly; the message is one line."""


@dataclass
class RunPlan:
    """What a run needs before any node starts."""

    scenario: Scenario
    scenario_path: Path
    run_dir: Path
    param_files: dict[str, Path]
    bag: Path | None
    topics: list[tuple[str, str]]
    domain_id: int


def apply_overrides(scenario: Scenario, *, duration_s: float | None = None, realtime: bool = False,
                    record: bool | None = None, controller_preset: str | None = None) -> Scenario:
    """The scenario with the command line's overrides (duration, mode, recording, preset) applied.

    ``controller_preset`` replaces the preset of every controller; options the scenario sets
    explicitly over its preset stay.
    """
    if controller_preset is not None:
        from hetform_agent.controller import CONTROLLER_PRESETS
        if controller_preset not in CONTROLLER_PRESETS:
            raise LaunchError(f"--controller-preset must be one of {', '.join(CONTROLLER_PRESETS)}, "
                              f"got {controller_preset!r}")
        agents = tuple(dataclasses.replace(a, controller=dataclasses.replace(a.controller, preset=controller_preset))
                       for a in scenario.agents)
        leader = scenario.leader
        if leader.controller is not None:
            leader = dataclasses.replace(leader, controller=dataclasses.replace(leader.controller,
                                                                               preset=controller_preset))
        scenario = dataclasses.replace(scenario, agents=agents, leader=leader)
    timing = scenario.timing
    if duration_s is not None:
        if not duration_s > 0:
            raise LaunchError(f"--duration must be positive, got {duration_s:g}")
        timing = dataclasses.replace(timing, duration_s=float(duration_s))
    if realtime:
        timing = dataclasses.replace(timing, mode="realtime")
    recording = scenario.record if record is None else dataclasses.replace(scenario.record, enabled=record)
    return dataclasses.replace(scenario, timing=timing, record=recording)


def plan_run(scenario_arg: str, *, run_dir: Path | None = None, bag: Path | None = None,
             record: bool | None = None, topics: Sequence[str] = (), duration_s: float | None = None,
             realtime: bool = False, domain_id: int | None = None, controller_preset: str | None = None) -> RunPlan:
    """Validate the scenario, create the run folder and write every node's parameter file.

    :raises ScenarioError: the scenario has errors (each a line).
    :raises LaunchError: bad command-line values.
    """
    from .recorder import RecorderError, scenario_topics, select_topics

    path = resolve(scenario_arg)
    scenario = load_checked(path)
    want_record = record if record is not None else (True if bag is not None else None)
    scenario = apply_overrides(scenario, duration_s=duration_s, realtime=realtime, record=want_record,
                               controller_preset=controller_preset)
    if run_dir is None:
        run_dir = RUNS_DIR / f"{scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    run_dir = Path(run_dir)
    if run_dir.exists() and any(run_dir.iterdir()):
        raise LaunchError(f"run folder {run_dir} exists and is not empty")
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / "logs").mkdir(exist_ok=True)
    shutil.copyfile(path, run_dir / "scenario.yaml")
    participants = [LAUNCHER_PARTICIPANT] + (["recorder"] if scenario.record.enabled else [])
    param_files = write_parameter_files(scenario, run_dir, participants)
    try:
        selected = select_topics(scenario_topics(scenario), topics) if topics else scenario_topics(scenario)
    except RecorderError as err:
        raise LaunchError(str(err)) from None
    if scenario.record.enabled and bag is None:
        bag = run_dir / "bag"
    if domain_id is None:
        domain_id = int(os.environ.get("ROS_DOMAIN_ID", "0") or 0)
    if not 0 <= domain_id <= 232:
        raise LaunchError(f"--domain must be 0..232, got {domain_id}")
    return RunPlan(scenario, path, run_dir, param_files, bag if scenario.record.enabled else None, selected,
                   domain_id)


def attachments(plan: RunPlan) -> dict[str, str]:
    """The texts a bag stores so that the recording explains itself."""
    files = {"scenario.yaml": plan.scenario_path.read_text(encoding="utf-8")}
    for node, path in plan.param_files.items():
        files[f"params/{path.name}"] = path.read_text(encoding="utf-8")
    return files


# -- watching a run ---------------------------------------------------------------------------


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


def checkpoint_times(duration_s: float) -> list[float]:
    """Checkpoints of the summary: 25, 30, 45, 60 s where the run reaches them, and its end."""
    times = [t for t in (5.0, 10.0, 25.0, 30.0, 45.0, 60.0) if t < duration_s - 1e-9]
    return times + [duration_s]


class GroundTruthWatch:
    """Collects the RMS formation error of every ``/sim/ground_truth`` (a monitor, no agent).

    ``report_progress`` (set by :func:`_watch_node`) tells the lockstep simulator the newest
    stamp it holds, as every participant does.
    """

    def __init__(self) -> None:
        self.report_progress = lambda stamp: None
        self.announce_exit = lambda agent_id, reason: None
        self._lock = threading.Lock()
        self._events: list[AgentEventRecord] = []
        self._modes: dict[int, tuple[list[float], list[int]]] = {}
        self._t: list[float] = []
        self._rms: list[float] = []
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
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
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
            self._events.append(AgentEventRecord(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, int(msg.id),
                                                 int(msg.event), msg.reason))

    def on_status(self, agent_id: int, msg) -> None:
        """Subscription callback of /agent_<i>/status: only the mode is kept (for the fault timeline)."""
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        with self._lock:
            stamps, modes = self._modes.setdefault(agent_id, ([], []))
            if not stamps or t > stamps[-1]:
                stamps.append(t)
                modes.append(int(msg.mode))

    def timeline(self, dt: float) -> list[str]:
        """Every death, watchdog, HOLD and DEGRADED period so far (:mod:`hetform_bringup.timeline`)."""
        from .report import mode_names
        with self._lock:
            events = sorted(self._events, key=lambda e: (e.t, e.agent))
            modes = {i: (np.array(s), np.array(m)) for i, (s, m) in self._modes.items()}
            end = self._t[-1] if self._t else 0.0
        return timeline_lines(events, mode_periods(modes, dt, mode_names()), end, dt)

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


def _watch_node(context, watch: GroundTruthWatch, agent_ids: Sequence[int] = ()):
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
    """The watch's fault side: agent events and statuses in (the timeline), process exits out."""
    from hetform_agent.topics import (AGENT_EVENTS_TOPIC, NODE_EXITS_TOPIC, NO_PUBLISHER_EVENTS,
                                      NO_SUBSCRIPTION_EVENTS, record_qos, status_topic)
    from hetform_msgs.msg import AgentEvent, FormationStatus

    exits = node.create_publisher(AgentEvent, NODE_EXITS_TOPIC, record_qos(), event_callbacks=NO_PUBLISHER_EVENTS)

    def announce_exit(agent_id: int, reason: str) -> None:
        exits.publish(AgentEvent(id=agent_id, event=AgentEvent.EXITED, reason=reason))

    watch.announce_exit = announce_exit
    node.create_subscription(AgentEvent, AGENT_EVENTS_TOPIC, watch.on_agent_event, record_qos(),
                             event_callbacks=NO_SUBSCRIPTION_EVENTS)
    for i in agent_ids:
        node.create_subscription(FormationStatus, status_topic(i), lambda msg, i=i: watch.on_status(i, msg),
                                 record_qos(), event_callbacks=NO_SUBSCRIPTION_EVENTS)


# -- process per node -------------------------------------------------------------------------


def _node_argv(kind: str, plan: RunPlan, agent_id: int | None = None) -> list[str]:
    argv = [sys.executable, "-m", "hetform_bringup.cli", "node", kind, "--scenario", str(plan.scenario_path)]
    if kind == "agent":
        argv += ["--id", str(agent_id), "--params-file", str(plan.param_files[agent_node_name(agent_id)])]
    elif kind == "sim":
        argv += ["--params-file", str(plan.param_files[SIMULATOR_NODE])]
    elif kind == "recorder":
        argv += ["--bag", str(plan.bag), "--run-dir", str(plan.run_dir)]
        for topic, type_name in plan.topics:
            argv += ["--topic", f"{topic}:{type_name}"]
    return argv


def _child_env(plan: RunPlan) -> dict[str, str]:
    env = dict(os.environ, ROS_DOMAIN_ID=str(plan.domain_id), PYTHONUNBUFFERED="1")
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return env


class _Interrupted(Exception):
    pass


def run_processes(plan: RunPlan, progress: Progress, report=print, wrap=None, timings: list | None = None) -> int:
    """Run every node as its own process until the simulator ends; returns the exit code.

    ``wrap(name, argv)``, if given, turns a node's command line into the one to start (the
    emulated hosts of ``--hosts`` run each node in its host's namespace).
    :param timings: receives the simulator's RunTiming (from /sim/run_stats) if it came.
    """
    import rclpy
    from rclpy.context import Context

    from hetform_agent.executors import make_executor, spin_for

    from .processes import ProcessGroup, kill_signal_name

    scenario = plan.scenario
    argv_of = wrap or (lambda _name, argv: argv)
    group = ProcessGroup(_child_env(plan))
    interrupted: list[int] = []

    def on_signal(signum, _frame):
        interrupted.append(signum)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    context = Context()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init(context=context, domain_id=plan.domain_id, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    watch = GroundTruthWatch()
    node = _watch_node(context, watch, scenario.node_ids)
    executor = make_executor(context)
    executor.add_node(node)
    logs = plan.run_dir / "logs"
    stops = scenario.agent_stops()
    reported: set[str] = set()
    code = EXIT_OK
    try:
        if plan.bag is not None:
            # Realtime: the recorder buffers, the control loop cannot wait; it yields the CPU to it.
            group.start("recorder", argv_of("recorder", _node_argv("recorder", plan)), logs / "recorder.log",
                        niceness=RECORDER_NICENESS if scenario.timing.mode == "realtime" else 0)
        for agent in scenario.node_ids:
            group.start(f"agent_{agent}", argv_of(f"agent_{agent}", _node_argv("agent", plan, agent)),
                        logs / f"agent_{agent}.log")
        sim = group.start("sim", argv_of("sim", _node_argv("sim", plan)), logs / "sim.log")
        while sim.poll() is None:
            if interrupted:
                raise _Interrupted
            spin_for(executor, SUPERVISE_PERIOD_S)
            progress.update(watch)
            latest = watch.latest
            for agent, at_s in list(stops.items()):
                if latest is not None and latest[0] >= at_s:
                    group.kill(f"agent_{agent}")
                    watch.announce_exit(agent, f"stopped by the scenario ({STOP_AGENT})")
                    report(f"stopped agent {agent} at t = {latest[0]:.2f} s (scenario fault {STOP_AGENT})")
                    del stops[agent]
            for child, exit_code in group.unexpected_exits():
                if child.name not in reported and child.name != "sim":
                    reported.add(child.name)
                    if child.name.startswith("agent_"):
                        watch.announce_exit(int(child.name[len("agent_"):]), kill_signal_name(exit_code))
                    t = f"{latest[0]:.2f} s" if latest else "start"
                    report(f"error: {child.name} died ({kill_signal_name(exit_code)}) at t = {t}: "
                           f"{child.last_log_line() or 'no output'}; the others continue")
                    code = EXIT_NODE_DIED
        _await_run_stats(executor, watch)
        sim_code = sim.poll()
        if sim_code < 0:
            latest = watch.latest
            code = EXIT_FAILED
            report(f"error: the simulator was {kill_signal_name(sim_code)} at t = "
                   f"{f'{latest[0]:.2f} s' if latest else 'start'}: the run is incomplete; stopping every node")
        elif sim_code != 0:
            reason = sim.last_log_line() or kill_signal_name(sim_code)
            code = EXIT_DIVERGED if sim_code == EXIT_DIVERGED else EXIT_FAILED
            report(f"error: simulator ended with {kill_signal_name(sim_code)}: {reason}")
    except _Interrupted:
        code = EXIT_INTERRUPTED
        report(f"interrupted ({signal.Signals(interrupted[0]).name}): stopping every node")
    finally:
        progress.update(watch, force=True)
        progress.close()
        # The simulator first (nothing new is produced), the recorder last (it gets everything).
        group.stop(["sim"])
        group.stop_all(last=["recorder"])
        executor.remove_node(node)
        node.destroy_node()
        context.try_shutdown()
        for s, handler in previous.items():
            signal.signal(s, handler)
    _print_summary(plan, watch, report, timings)
    left = group.alive_pids()
    if left:
        report(f"error: processes still running after the stop: {left}")
        code = code or EXIT_FAILED
    return code


# -- every node in this process ---------------------------------------------------------------


def run_in_process(plan: RunPlan, progress: Progress, report=print, timings: list | None = None) -> int:
    """Run the simulator and every agent on one executor in this process; the recorder, if any, in its own.

    The graph spins on the EventsExecutor, which holds the GIL while it runs: a recorder in the
    same process (it needs the SingleThreadedExecutor's MessageInfo callbacks) took turns with
    the graph for it and halved the run's speed. As its own process, like ``ros2 bag record``,
    it runs on the other core (docs/realtime.md#recording).

    :param timings: receives the simulator's RunTiming (from /sim/run_stats) if it came.
    """
    import rclpy
    from rclpy.context import Context

    from hetform_agent.executors import make_executor, spin_for
    from hetform_agent.node import AgentNode
    from hetform_sim.node import SimulatorNode

    from .params import agent_parameters, simulator_parameters
    from .processes import ProcessGroup, kill_signal_name

    scenario = plan.scenario
    context = Context()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init(context=context, domain_id=plan.domain_id)
    executor = make_executor(context)
    watch = GroundTruthWatch()
    nodes = [_watch_node(context, watch, scenario.node_ids)]
    group = ProcessGroup(_child_env(plan))
    code = EXIT_OK
    try:
        if plan.bag is not None:
            group.start("recorder", _node_argv("recorder", plan), plan.run_dir / "logs" / "recorder.log")
        agents = {i: AgentNode(i, parameter_overrides=agent_parameters(scenario, i), context=context)
                  for i in scenario.node_ids}
        nodes += agents.values()
        participants = [LAUNCHER_PARTICIPANT] + (["recorder"] if plan.bag is not None else [])
        sim = SimulatorNode(context=context, parameter_overrides=_as_parameters(
            simulator_parameters(scenario, participants=participants)))
        nodes.append(sim)
        for n in nodes:
            executor.add_node(n)
        stops = scenario.agent_stops()
        while not sim.done.done():
            spin_for(executor, SUPERVISE_PERIOD_S)
            progress.update(watch)
            latest = watch.latest
            for agent, at_s in list(stops.items()):
                if latest is not None and latest[0] >= at_s:
                    executor.remove_node(agents[agent])
                    agents[agent].destroy_node()
                    nodes.remove(agents[agent])
                    watch.announce_exit(agent, f"stopped by the scenario ({STOP_AGENT})")
                    report(f"stopped agent {agent} at t = {latest[0]:.2f} s (scenario fault {STOP_AGENT})")
                    del stops[agent]
            for child, exit_code in group.unexpected_exits():
                report(f"error: {child.name} died ({kill_signal_name(exit_code)}): "
                       f"{child.last_log_line() or 'no output'}; the run goes on unrecorded")
                code = EXIT_NODE_DIED
        _await_run_stats(executor, watch)
        outcome = sim.done.result()
        if outcome.exit_code != 0:
            code = EXIT_DIVERGED if outcome.exit_code == EXIT_DIVERGED else EXIT_FAILED
            report(f"error: {outcome.message}")
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
        report("interrupted: stopping every node")
    finally:
        progress.update(watch, force=True)
        progress.close()
        for n in nodes:
            executor.remove_node(n)
            n.destroy_node()
        context.try_shutdown()
        group.stop_all()  # the recorder has every step: the simulator waited for its progress
    _print_summary(plan, watch, report, timings)
    return code


def _await_run_stats(executor, watch: GroundTruthWatch) -> None:
    """Spin until /sim/run_stats is in (it goes out just before the final ground truth), bounded."""
    deadline = time.monotonic() + RUN_STATS_WAIT_S
    while watch.timing is None and watch.latest is not None and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)


def _as_parameters(values: dict) -> list:
    from rclpy.parameter import Parameter
    return [Parameter(name, value=value) for name, value in values.items()]


def _print_summary(plan: RunPlan, watch: GroundTruthWatch, report, timings: list | None = None) -> None:
    """Print the run's summary; the simulator's RunTiming, if it came, is appended to ``timings``."""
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


# -- CLI --------------------------------------------------------------------------------------


def add_run_arguments(subparsers) -> argparse.ArgumentParser:
    """The ``run`` subcommand."""
    parser = subparsers.add_parser("run", help="run a scenario (simulator + one node per agent)",
                                   description="Validate SCENARIO, start the simulator and one process per agent "
                                               "(or everything in-process), print a summary.")
    parser.add_argument("scenario", help="a scenario file or a shipped scenario name")
    parser.add_argument("--in-process", action="store_true", help="every node in this process")
    parser.add_argument("--realtime", action="store_true", help="wall-clock stepping instead of lockstep")
    parser.add_argument("--strict-realtime", action="store_true",
                        help=f"--realtime, and exit {EXIT_FELL_BEHIND} if the run did not keep real time")
    parser.add_argument("--duration", type=float, metavar="S", help="simulated seconds (overrides the scenario)")
    parser.add_argument("--record", type=Path, metavar="BAG", help="record into this bag folder")
    parser.add_argument("--no-record", action="store_true", help="do not record (overrides the scenario)")
    parser.add_argument("--topics", nargs="+", default=(), metavar="TOPIC", help="record only these topics")
    parser.add_argument("--domain", type=int, metavar="N", help="ROS_DOMAIN_ID of the run (default: env or 0)")
    parser.add_argument("--run-dir", type=Path, metavar="DIR", help="run folder (default runs/<name>-<time>)")
    parser.add_argument("--plots", action="store_true", help="make the plots of the recording at the end")
    parser.add_argument("--controller-preset", metavar="NAME",
                        help="every controller's preset: paper | precise | robust (default: the scenario's)")
    parser.add_argument("--hosts", type=int, metavar="N",
                        help="spread the nodes over N emulated hosts (network namespaces, needs root; "
                             "docs/deployment.md)")
    parser.add_argument("--discovery", metavar="MODE",
                        help="with --hosts: multicast (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, default) | static "
                             "(ROS_STATIC_PEERS, no multicast route)")
    parser.set_defaults(handler=run_run)
    return parser


def run_run(args: argparse.Namespace) -> int:
    """Handler of ``hetform run``."""
    if args.record is not None and args.no_record:
        print("error: --record and --no-record contradict each other", file=sys.stderr)
        return EXIT_FAILED
    if args.hosts is not None and args.in_process:
        print("error: --hosts runs one process per node; it cannot be combined with --in-process", file=sys.stderr)
        return EXIT_FAILED
    if args.discovery is not None and args.hosts is None:
        print("error: --discovery applies to emulated hosts only; add --hosts N", file=sys.stderr)
        return EXIT_FAILED
    try:
        plan = plan_run(args.scenario, run_dir=args.run_dir, bag=args.record,
                        record=False if args.no_record else None, topics=args.topics, duration_s=args.duration,
                        realtime=args.realtime or args.strict_realtime, domain_id=args.domain,
                        controller_preset=args.controller_preset)
    except ScenarioError as err:
        for line in err.lines():
            print(line, file=sys.stderr)
        return EXIT_FAILED
    except LaunchError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_FAILED
    for problem in plan.scenario.warnings:
        print(problem.render(str(plan.scenario_path)), file=sys.stderr)
    mode = "in-process" if args.in_process else "process per node"
    print(f"running {plan.scenario.name}: {len(plan.scenario.node_ids)} agent node(s), {mode}, "
          f"{plan.scenario.timing.mode} at {plan.scenario.timing.control_rate_hz:g} Hz, "
          f"{plan.scenario.timing.duration_s:g} s, domain {plan.domain_id}", flush=True)
    progress = Progress(plan.scenario.timing.duration_s, enabled=True)

    def report(line: str) -> None:
        print(line, flush=True)

    timings: list = []
    if args.hosts is not None:
        code = _run_on_hosts(plan, progress, args.hosts, args.discovery or "multicast", report, timings)
    else:
        runner = run_in_process if args.in_process else run_processes
        code = runner(plan, progress, report=report, timings=timings)
    if args.strict_realtime and code == EXIT_OK and not (timings and timings[0].kept_up):
        print("error: --strict-realtime: the run did not keep real time" if timings else
              "error: --strict-realtime: no /sim/run_stats received, cannot tell whether it kept real time",
              file=sys.stderr)
        code = EXIT_FELL_BEHIND
    if args.plots and plan.bag is not None and code in (EXIT_OK, EXIT_NODE_DIED):
        from .plot import plot_run
        from .report import load_run
        for path in plot_run(load_run(plan.bag), plan.run_dir / "plots"):
            print(f"plot: {path}")
    return code


def _run_on_hosts(plan: RunPlan, progress: Progress, n_hosts: int, discovery: str, report,
                  timings: list | None = None) -> int:
    """``run_processes`` over emulated hosts (:mod:`hetform_bringup.hosts`), the launcher's watch on host A."""
    from . import hosts

    def on_sigterm(_signum, _frame):
        raise KeyboardInterrupt  # the network is removed on the way out

    previous = signal.signal(signal.SIGTERM, on_sigterm)
    try:
        host_a = ["sim"] + (["recorder"] if plan.bag is not None else []) + [LAUNCHER_PARTICIPANT]
        host_plan = hosts.plan_hosts(n_hosts, [f"agent_{i}" for i in plan.scenario.node_ids], discovery=discovery,
                                     host_a_nodes=host_a)
        with hosts.emulated_network(host_plan):
            for line in host_plan.describe():
                report(line)
            with hosts.entered(host_plan, host_plan.host_of(LAUNCHER_PARTICIPANT)):
                code = run_processes(plan, progress, report, wrap=host_plan.wrap, timings=timings)
            for line in hosts.traffic_lines(host_plan):
                report(line)
        return code
    except hosts.HostError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        report("interrupted: every process and namespace of the run removed")
        return EXIT_INTERRUPTED
    finally:
        signal.signal(signal.SIGTERM, previous)


def add_node_arguments(subparsers) -> argparse.ArgumentParser:
    """The ``node`` subcommand."""
    parser = subparsers.add_parser("node", help="run one node of a scenario (sim, agent or recorder)",
                                   description="Start a single node of SCENARIO, e.g. on another machine of the "
                                               "same DDS domain. The launcher starts its children this way.")
    parser.add_argument("kind", choices=("sim", "agent", "recorder"))
    parser.add_argument("--scenario", required=True, help="a scenario file or a shipped scenario name")
    parser.add_argument("--id", type=int, help="agent id (for kind agent)")
    parser.add_argument("--params-file", type=Path, help="use this ros__parameters file instead of generating one")
    parser.add_argument("--bag", type=Path, help="recorder: the bag folder to write")
    parser.add_argument("--run-dir", type=Path, help="recorder: run folder whose params/ files are stored in the bag")
    parser.add_argument("--topic", action="append", default=[], help="recorder: a topic to record (repeatable)")
    parser.set_defaults(handler=run_node)
    return parser


def run_node(args: argparse.Namespace) -> int:
    """Handler of ``hetform node``."""
    import tempfile
    try:
        path = resolve(args.scenario)
        # With a params file (the launcher's children) the scenario was checked when the file
        # was written; the node needs only its ids, and the checks were a fifth of its start-up.
        scenario = load(path) if args.params_file is not None else load_checked(path)
    except ScenarioError as err:
        for line in err.lines():
            print(line, file=sys.stderr)
        return EXIT_FAILED
    if args.kind == "agent" and (args.id is None or args.id not in scenario.node_ids):
        print(f"error: --id must be one of the scenario's agent nodes {list(scenario.node_ids)}", file=sys.stderr)
        return EXIT_FAILED
    if args.kind == "recorder":
        return _recorder_node(args, path, scenario)
    params_file = args.params_file
    if params_file is None:
        folder = Path(tempfile.mkdtemp(prefix="hetform-params-"))
        files = write_parameter_files(scenario, folder)
        params_file = files[agent_node_name(args.id) if args.kind == "agent" else SIMULATOR_NODE]
    ros_args = ["--ros-args", "--params-file", str(params_file)]
    if args.kind == "agent":
        from hetform_agent.node import main as agent_main
        return agent_main(["hetform_agent", *ros_args])
    from hetform_sim.node import main as sim_main
    return sim_main(["hetform_sim", *ros_args])


def _recorder_node(args: argparse.Namespace, path: Path, scenario: Scenario) -> int:
    from .recorder import recorder_main
    if args.bag is None:
        print("error: the recorder needs --bag", file=sys.stderr)
        return EXIT_FAILED
    argv = [str(args.bag), "--scenario", str(path)]
    if args.run_dir is not None:
        for file in sorted((args.run_dir / "params").glob("*.yaml")):
            argv += ["--params", str(file)]
    for topic in args.topic:
        argv += ["--topic", topic]
    return recorder_main(argv)
