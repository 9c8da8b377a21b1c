"""`hetform run` and `hetform node`: start a scenario's graph, watch it, summarise it.

A run is a folder (``runs/<scenario>-<time>/``) holding the scenario, the generated
``ros__parameters`` file of every node, each process's log and the bag. By default every node
is its own OS process (the simulator, one per agent, the recorder); ``--in-process`` puts them
all in this process on one executor. Start is readiness-gated by the simulator (docs/design.md#lockstep,
step 5), never by sleeps.

This module is the command line (``run``, ``node``); the run itself is
:mod:`~hetform_bringup.launch_plan` (overrides, run folder, parameter files),
:mod:`~hetform_bringup.launch_watch` (ground-truth watch, progress, summary),
:mod:`~hetform_bringup.launch_processes` (process per node) and
:mod:`~hetform_bringup.launch_in_process` (every node in this process).
"""
from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from hetform_agent.common import EXIT_FAILED, EXIT_FELL_BEHIND, EXIT_INTERRUPTED, EXIT_NODE_DIED, EXIT_OK

from .check import load_checked
from .launch_in_process import run_in_process
from .launch_plan import LAUNCHER_PARTICIPANT, LaunchError, RunPlan, apply_overrides, plan_run
from .launch_processes import run_processes
from .launch_watch import GroundTruthWatch, Progress, Summary, checkpoint_times
from .params import SIMULATOR_NODE, agent_node_name, write_parameter_files
from .scenario import Scenario, ScenarioError, load, resolve

if TYPE_CHECKING:
    from .hosts import HostPlan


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
    parser.add_argument("--domain", type=int, metavar="N",
                        help="ROS_DOMAIN_ID of the run (default: env or 0); one run per domain: a second one"
                             " ends both (exit 6)")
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
    host_plan = None
    if args.hosts is not None:
        from . import hosts
        try:  # before the first line of the run: an impossible host count is a one-line error alone
            host_plan = hosts.plan_hosts(
                args.hosts, [f"agent_{i}" for i in plan.scenario.node_ids], discovery=args.discovery or "multicast",
                host_a_nodes=["sim"] + (["recorder"] if plan.bag is not None else []) + [LAUNCHER_PARTICIPANT])
        except hosts.HostError as err:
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
    if host_plan is not None:
        code = _run_on_hosts(plan, progress, host_plan, report, timings)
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


def _run_on_hosts(plan: RunPlan, progress: Progress, host_plan: HostPlan, report, timings: list | None = None) -> int:
    """``run_processes`` over emulated hosts (:mod:`hetform_bringup.hosts`), the launcher's watch on host A."""
    from . import hosts

    def on_sigterm(_signum, _frame):
        raise KeyboardInterrupt  # the network is removed on the way out

    previous = signal.signal(signal.SIGTERM, on_sigterm)
    try:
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
    if args.params_file is not None:
        return _node_main(args.kind, args.params_file)
    # The generated file is the node's alone: it goes with the node (it leaked into /tmp).
    with tempfile.TemporaryDirectory(prefix="hetform-params-") as folder:
        files = write_parameter_files(scenario, Path(folder))
        return _node_main(args.kind, files[agent_node_name(args.id) if args.kind == "agent" else SIMULATOR_NODE])


def _node_main(kind: str, params_file: Path) -> int:
    """Run the agent's or the simulator's own main on a ros__parameters file."""
    ros_args = ["--ros-args", "--params-file", str(params_file)]
    if kind == "agent":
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


__all__ = [
    "GroundTruthWatch", "LaunchError", "Progress", "RunPlan", "Summary", "add_node_arguments", "add_run_arguments",
    "apply_overrides", "checkpoint_times", "plan_run", "run_in_process", "run_node", "run_processes",
    "run_run",
]
