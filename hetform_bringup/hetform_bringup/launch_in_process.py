"""A run with every node in this process (``hetform run --in-process``)."""
from __future__ import annotations

import os
import threading

from hetform_agent.common import EXIT_DIVERGED, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK

from .launch_plan import LAUNCHER_PARTICIPANT, RunPlan, attachments
from .launch_watch import GroundTruthWatch, Progress, await_run_stats, print_summary, watch_node
from .scenario import STOP_AGENT


def run_in_process(plan: RunPlan, progress: Progress, report=print, timings: list | None = None) -> int:
    """Run the simulator and every agent on one executor in this process, the recorder on its own.

    The graph spins on the EventsExecutor; the recorder needs MessageInfo callbacks, which only
    the SingleThreadedExecutor offers, so it spins one in a thread of its own (:class:`_RecorderSpin`)
    instead of pulling the whole graph back onto that slower executor.

    :param timings: receives the simulator's RunTiming (from /sim/run_stats) if it came.
    """
    import rclpy
    from rclpy.context import Context

    from hetform_agent.executors import make_executor
    from hetform_agent.node import AgentNode
    from hetform_sim.node import SimulatorNode

    from .params import agent_parameters, simulator_parameters
    from .recorder import RecorderNode, drain

    scenario = plan.scenario
    context = Context()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init(context=context, domain_id=plan.domain_id)
    executor = make_executor(context)
    watch = GroundTruthWatch()
    nodes = [watch_node(context, watch, scenario.node_ids)]
    code = EXIT_OK
    recorder = None
    recorder_spin = None
    try:
        if plan.bag is not None:
            recorder = RecorderNode(plan.bag, plan.topics, attachments=attachments(plan), context=context)
            recorder_spin = _RecorderSpin(recorder, context)
        agents = {i: AgentNode(i, parameter_overrides=agent_parameters(scenario, i), context=context)
                  for i in scenario.node_ids}
        nodes += agents.values()
        participants = [LAUNCHER_PARTICIPANT] + (["recorder"] if recorder is not None else [])
        sim = SimulatorNode(context=context, parameter_overrides=_as_parameters(
            simulator_parameters(scenario, participants=participants)))
        nodes.append(sim)
        for n in nodes:
            executor.add_node(n)
        stops = scenario.agent_stops()
        while not sim.done.done():
            executor.spin_once(timeout_sec=0.05)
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
        await_run_stats(executor, watch)
        outcome = sim.done.result()
        if outcome.exit_code != 0:
            code = EXIT_DIVERGED if outcome.exit_code == EXIT_DIVERGED else EXIT_FAILED
            report(f"error: {outcome.message}")
        if recorder_spin is not None:
            recorder_spin.stop()
            drain(recorder_spin.executor, recorder)
    except KeyboardInterrupt:
        code = EXIT_INTERRUPTED
        report("interrupted: stopping every node")
    finally:
        progress.update(watch, force=True)
        progress.close()
        if recorder_spin is not None:
            recorder_spin.stop()
            recorder_spin.executor.remove_node(recorder)
        if recorder is not None:
            recorder.finish()
            recorder.destroy_node()
        for n in nodes:
            executor.remove_node(n)
            n.destroy_node()
        context.try_shutdown()
    print_summary(plan, watch, report, timings)
    return code


class _RecorderSpin:
    """The in-process recorder on a SingleThreadedExecutor of its own, spun in a thread until stop()."""

    def __init__(self, recorder, context) -> None:
        from rclpy.executors import SingleThreadedExecutor
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(recorder)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name="recorder", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        from rclpy.executors import ExternalShutdownException
        try:
            while not self._stop.is_set():
                self.executor.spin_once(timeout_sec=0.05)
        except ExternalShutdownException:
            pass

    def stop(self) -> None:
        """Stop spinning (idempotent); the executor is then free for a drain in this thread."""
        self._stop.set()
        self._thread.join()


def _as_parameters(values: dict) -> list:
    from rclpy.parameter import Parameter
    return [Parameter(name, value=value) for name, value in values.items()]
