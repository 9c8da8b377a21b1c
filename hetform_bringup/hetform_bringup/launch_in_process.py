"""A run with every node in this process (``hetform run --in-process``)."""
from __future__ import annotations

import contextlib
import os
from typing import Iterator

from hetform_agent.common import EXIT_DOMAIN_SHARED, EXIT_INTERRUPTED, EXIT_NODE_DIED, EXIT_OK

from .launch_plan import LAUNCHER_PARTICIPANT, RunPlan
from .launch_processes import child_env, node_argv
from .launch_watch import (
    SUPERVISE_PERIOD_S, GroundTruthWatch, Progress, await_run_stats, failed_run_code, print_summary, stop_due_agents,
    watch_node,
)


PUBLICATION_MODE_VARIABLE = "RMW_FASTRTPS_PUBLICATION_MODE"
ASYNCHRONOUS_PUBLICATION = "ASYNCHRONOUS"
"""The publication mode of a recorded in-process run's participant: Fast DDS's own thread writes
each sample to the recorder's process, on the other core, instead of the graph's one Python
thread (docs/realtime.md#recording). A mode set in the environment is kept."""


@contextlib.contextmanager
def publication_mode(mode: str | None) -> Iterator[None]:
    """``RMW_FASTRTPS_PUBLICATION_MODE=mode`` within the block unless it is set (or ``mode`` is None)."""
    if mode is None or PUBLICATION_MODE_VARIABLE in os.environ:
        yield
        return
    os.environ[PUBLICATION_MODE_VARIABLE] = mode
    try:
        yield
    finally:
        # The nodes' processes of a later run in this process (tests, benches) must not inherit it.
        del os.environ[PUBLICATION_MODE_VARIABLE]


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

    from rclpy.clock import Clock, ClockType
    from rclpy.executors import ExternalShutdownException

    from hetform_agent.executors import make_executor, spin_until_done
    from hetform_agent.node import AgentNode
    from hetform_sim.node import SimulatorNode

    from .params import agent_parameters, simulator_parameters
    from .processes import ProcessGroup, kill_signal_name
    from .shm import clean_before_run

    scenario = plan.scenario
    clean_before_run(report)  # before this process's DDS participant takes a port
    context = Context()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    with publication_mode(ASYNCHRONOUS_PUBLICATION if plan.bag is not None else None):
        # The process's DDS participant, which reads the mode, comes with its first node.
        rclpy.init(context=context, domain_id=plan.domain_id)
        executor = make_executor(context)
        watch = GroundTruthWatch()
        launcher_node = watch_node(context, watch, scenario.node_ids)
    nodes = [launcher_node]
    group = ProcessGroup(child_env(plan))
    code = EXIT_OK
    try:
        if plan.bag is not None:
            group.start("recorder", node_argv("recorder", plan), plan.run_dir / "logs" / "recorder.log")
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
        retired: list = []

        def stop(agent: int) -> None:
            node = agents[agent]
            executor.remove_node(node)
            # Events queued for its subscriptions before the removal still run, so the node is
            # destroyed at the next tick, whose event the executor queues after the removal;
            # destroyed at once, its callbacks would publish on destroyed handles.
            retired.append(node)

        def supervise() -> None:
            nonlocal code
            while retired:
                node = retired.pop()
                node.destroy_node()
                nodes.remove(node)
            progress.update(watch)
            stop_due_agents(stops, watch, stop, report)
            for child, exit_code in group.unexpected_exits():
                report(f"error: {child.name} died ({kill_signal_name(exit_code)}): "
                       f"{child.last_log_line() or 'no output'}; the run goes on unrecorded")
                code = EXIT_NODE_DIED

        # The supervisor is a callback of the graph's one executor, not a loop between slices of
        # spinning: returning from the executor after every callback cost the graph 3-10 % of its
        # speed, and a slice per future leaks (docs/realtime.md#executors).
        launcher_node.create_timer(SUPERVISE_PERIOD_S, supervise, clock=Clock(clock_type=ClockType.STEADY_TIME))
        spin_until_done(executor, sim.done)
        await_run_stats(executor, watch)
        outcome = sim.done.result()
        if outcome.exit_code != 0:
            code = failed_run_code(outcome.exit_code)
            report(f"error: {outcome.message}")
    except (KeyboardInterrupt, ExternalShutdownException):
        code = EXIT_INTERRUPTED
        report("interrupted: stopping every node")
    finally:
        progress.update(watch, force=True)
        progress.close()
        for n in nodes:
            executor.remove_node(n)
            n.destroy_node()
        context.try_shutdown()
        group.stop_all(report=report)  # the recorder has every step: the simulator waited for its progress
    print_summary(plan, watch, report, timings, mixed=code == EXIT_DOMAIN_SHARED)
    return code


def _as_parameters(values: dict) -> list:
    from rclpy.parameter import Parameter
    return [Parameter(name, value=value) for name, value in values.items()]
