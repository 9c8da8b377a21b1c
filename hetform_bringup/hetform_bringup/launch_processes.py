"""A run with every node in its own OS process (the default of ``hetform run``).

The simulator, one process per agent node and the recorder are children of the launcher
(:mod:`hetform_bringup.processes`); start is readiness-gated by the simulator
(docs/design.md#lockstep, step 5), never by sleeps.
"""
from __future__ import annotations

import os
import signal
import sys
import time

from hetform_agent.common import EXIT_DOMAIN_SHARED, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_NODE_DIED, EXIT_OK

from .launch_plan import RunPlan
from .launch_watch import (
    SUPERVISE_PERIOD_S, UNANSWERED_START_S, GroundTruthWatch, Progress, await_run_stats, failed_run_code,
    print_summary, stop_due_agents, unanswered_at_start, watch_node,
)
from .params import SIMULATOR_NODE, agent_node_name


RECORDER_NICENESS = 10
"""How much the recorder lowers its priority once the run is under way, in both modes
(docs/realtime.md#recording)."""


KILLED_SIMULATOR_GRACE_S = 2.0
"""How long the agents are given to shut down on SIGINT after the simulator was killed [s]: they
have nothing to save, and one that waits on the dead simulator's locks gets SIGTERM, then SIGKILL."""


FIRST_NODES_WAIT_S = 20.0
"""Longest the launcher waits for the simulator and the recorder to join the graph before it starts
the agents [s] (then it starts them anyway; the simulator's start gate names what is missing)."""

STAGED_START_PARTICIPANTS = 24
"""A run with more DDS participants than this (agents, simulator, recorder if any, launcher) starts its
agents only once the simulator and the recorder are in the graph; a smaller one starts every node
at once. Localhost discovery reaches the first 32 participant ports only, and the other 8 are left
to what else runs on the domain (docs/deployment.md#many-processes)."""


def _await_in_graph(node, slices, names: list[str]) -> bool:
    """Spin until every fully qualified node name in ``names`` is in the graph, bounded; True if they are.

    Fast DDS's localhost discovery (Jazzy's rmw_fastrtps, ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST)
    announces a participant to the first 32 participant ports of the host only, so two
    participants that both came later never find each other. Agents talk only to the simulator,
    the recorder and the launcher, so those start first and take low ports: then any number of
    agents can join (docs/deployment.md#many-processes).
    """
    deadline = time.monotonic() + FIRST_NODES_WAIT_S
    while time.monotonic() < deadline:
        present = {f"{ns.rstrip('/')}/{name}" for name, ns in node.get_node_names_and_namespaces()}
        if all(n in present for n in names):
            return True
        slices.spin()
    return False


def _stop_every_node(group, report) -> None:
    """Stop the simulator first (nothing new is produced), the recorder last (it gets everything).

    After a simulator killed by a signal the agents get KILLED_SIMULATOR_GRACE_S instead of the
    usual grace: the simulator may have died holding the lock of a Fast DDS shared-memory port,
    and every operation of a shutting-down agent on that port then waits for the lock's 1 s
    timeout (docs/faults.md#killed-simulator). The recorder keeps its whole grace.
    """
    from .processes import STOP_GRACE_S

    sim = group.children.get("sim")
    killed = sim is not None and (sim.poll() or 0) < 0
    group.stop(["sim"], report=report)
    group.stop([n for n in group.children if n not in ("sim", "recorder")],
               KILLED_SIMULATOR_GRACE_S if killed else STOP_GRACE_S, report)
    group.stop(["recorder"], report=report)


def node_argv(kind: str, plan: RunPlan, agent_id: int | None = None) -> list[str]:
    """The command line of one child.

    The agents and the simulator start as their packages' own entry points on their checked
    parameter files (``python -m hetform_agent.node --ros-args -p id:=<i> --params-file F``):
    ``hetform node`` would import the whole command line and load the scenario again, a third
    of an agent's start-up CPU (docs/realtime.md#start-up). The recorder is its module's own
    entry point too, with its bag, topics and attachments.
    """
    if kind == "agent":
        return [sys.executable, "-m", "hetform_agent.node", "--ros-args", "-p", f"id:={agent_id}",
                "--params-file", str(plan.param_files[agent_node_name(agent_id)])]
    if kind == "sim":
        return [sys.executable, "-m", "hetform_sim.node", "--ros-args",
                "--params-file", str(plan.param_files[SIMULATOR_NODE])]
    if kind != "recorder":
        raise ValueError(f"no node kind '{kind}'")
    argv = [sys.executable, "-m", "hetform_bringup.recorder", str(plan.bag), "--scenario", str(plan.scenario_path)]
    for path in sorted(plan.param_files.values()):
        argv += ["--params", str(path)]
    for topic, type_name in plan.topics:
        argv += ["--topic", f"{topic}:{type_name}"]
    return argv


def child_env(plan: RunPlan) -> dict[str, str]:
    # PYTHONFAULTHANDLER: a crash (or ProcessGroup.dump_silent's abort) leaves the Python stacks in the log.
    env = dict(os.environ, ROS_DOMAIN_ID=str(plan.domain_id), PYTHONUNBUFFERED="1", PYTHONFAULTHANDLER="1")
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return env


class _Interrupted(Exception):
    pass


def _restart_unanswered(group, watch: GroundTruthWatch, latest: tuple[float, float] | None, restarted: set[int],
                        report) -> None:
    """Restart, once, each live agent process that has not answered while the run stands at step 0.

    Its topics are matched (the start gate saw them) and it runs, yet it takes nothing: Fast
    DDS can leave a participant listening on a shared-memory port that another process has
    replaced under load (docs/faults.md#deaf-start). A new process gets a new participant; in
    lockstep step 0 is still open, so the run is the one it would have been.
    """
    agents = [int(name[len("agent_"):]) for name in group.children if name.startswith("agent_")]
    for agent in unanswered_at_start(time.monotonic(), None if latest is None else latest[0], watch.last_wall,
                                     watch.answered(), [a for a in agents if a not in restarted]):
        restarted.add(agent)
        old = group.children[f"agent_{agent}"]
        if old.poll() is not None or old.expected_exit:
            continue  # gone or stopped: the exit is reported as any other
        child = group.restart(old.name)
        report(f"warning: the run has stood at step 0 for {UNANSWERED_START_S:g} s and agent {agent} has not answered"
               f" although the simulator matched its topics: restarted it (its Python stacks are in {child.log_path})")


def run_processes(plan: RunPlan, progress: Progress, report=print, wrap=None, timings: list | None = None) -> int:
    """Run every node as its own process until the simulator ends; returns the exit code.

    ``wrap(name, argv)``, if given, turns a node's command line into the one to start (the
    emulated hosts of ``--hosts`` run each node in its host's namespace).
    :param timings: receives the simulator's RunTiming (from /sim/run_stats) if it came.
    """
    import rclpy
    from rclpy.context import Context

    from hetform_agent.executors import SpinSlices, make_executor

    from .processes import ProcessGroup, kill_signal_name
    from .recorder import RECORDER_NODE
    from .shm import clean_before_run

    scenario = plan.scenario
    clean_before_run(report)  # before any DDS participant of the run takes a port
    argv_of = wrap or (lambda _name, argv: argv)
    group = ProcessGroup(child_env(plan))
    interrupted: list[int] = []

    def on_signal(signum, _frame):
        interrupted.append(signum)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    context = Context()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init(context=context, domain_id=plan.domain_id, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    watch = GroundTruthWatch()
    node = watch_node(context, watch, scenario.node_ids)
    executor = make_executor(context)
    executor.add_node(node)
    slices = SpinSlices(executor, SUPERVISE_PERIOD_S)
    logs = plan.run_dir / "logs"
    stops = scenario.agent_stops()
    restarted: set[int] = set()
    code = EXIT_OK
    try:
        if plan.bag is not None:
            # The recorder buffers and the control loop cannot: once the run is under way it yields
            # the cores to the nodes, and takes what the loop leaves idle.
            group.start("recorder", argv_of("recorder", [*node_argv("recorder", plan), "--niceness",
                                                         str(RECORDER_NICENESS)]), logs / "recorder.log")
        sim = group.start("sim", argv_of("sim", node_argv("sim", plan)), logs / "sim.log")
        first = [SIMULATOR_NODE] + ([RECORDER_NODE] if plan.bag is not None else [])
        participants = len(scenario.node_ids) + len(first) + 1  # and the launcher's
        if participants > STAGED_START_PARTICIPANTS:
            waited = time.monotonic()
            joined = _await_in_graph(node, slices, first)
            report(f"{participants} DDS participants: starting the agents once {' and '.join(first)} "
                   f"{'joined' if joined else 'had not joined'} the graph, after {time.monotonic() - waited:.1f} s "
                   "(docs/deployment.md#many-processes)")
        for agent in scenario.node_ids:
            group.start(f"agent_{agent}", argv_of(f"agent_{agent}", node_argv("agent", plan, agent)),
                        logs / f"agent_{agent}.log")
        while sim.poll() is None:
            if interrupted:
                raise _Interrupted
            slices.spin()
            progress.update(watch)
            stop_due_agents(stops, watch, lambda agent: group.kill(f"agent_{agent}"), report)
            latest = watch.latest
            _restart_unanswered(group, watch, latest, restarted, report)
            for child, exit_code in group.unexpected_exits():
                if child.name != "sim":
                    if child.name.startswith("agent_"):
                        watch.announce_exit(int(child.name[len("agent_"):]), kill_signal_name(exit_code))
                    t = f"{latest[0]:.2f} s" if latest else "start"
                    report(f"error: {child.name} died ({kill_signal_name(exit_code)}) at t = {t}: "
                           f"{child.last_log_line() or 'no output'}; the others continue")
                    code = EXIT_NODE_DIED
        sim_code = sim.poll()
        if sim_code >= 0:  # a simulator killed by a signal sent no RunStats: do not wait for them
            await_run_stats(executor, watch)
        if sim_code < 0:
            latest = watch.latest
            code = EXIT_FAILED
            report(f"error: the simulator was {kill_signal_name(sim_code)} at t = "
                   f"{f'{latest[0]:.2f} s' if latest else 'start'}: the run is incomplete; stopping every node")
        elif sim_code != 0:
            reason = sim.last_log_line() or kill_signal_name(sim_code)
            code = failed_run_code(sim_code)
            report(f"error: simulator ended with {kill_signal_name(sim_code)}: {reason}")
            gate_s = scenario.timing.startup_timeout_s
            if watch.latest is None and time.monotonic() - sim.started_at >= gate_s:
                # The start gate timed out: a node that never wrote a line is stuck in its start
                # (one that came up has its own log to read).
                for child in group.dump_silent([n for n in group.children if n != "sim"], 0.5 * gate_s):
                    report(f"  {child.name} (pid {child.pid}) never wrote a line: its Python stacks are in"
                           f" {child.log_path}")
    except _Interrupted:
        code = EXIT_INTERRUPTED
        report(f"interrupted ({signal.Signals(interrupted[0]).name}): stopping every node")
    finally:
        progress.update(watch, force=True)
        progress.close()
        _stop_every_node(group, report)
        executor.remove_node(node)
        node.destroy_node()
        context.try_shutdown()
        for s, handler in previous.items():
            signal.signal(s, handler)
    print_summary(plan, watch, report, timings, mixed=code == EXIT_DOMAIN_SHARED)
    left = group.alive_pids()
    if left:
        report(f"error: processes still running after the stop: {left}")
        code = code or EXIT_FAILED
    return code
