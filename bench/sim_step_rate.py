"""Lockstep step rate of the simulator alone: Example 1's 11 vehicles, answered by stand-ins.

The simulator node and 11 scripted stand-in agents (tests/sim/standin.py: they answer each
step with a fixed command and decode nothing but the stamp) share one process and one
SingleThreadedExecutor, on Example 1's graph (docs/design.md#example1) with the paper's
disturbances, rotating offsets and 100 Hz control. It prints the lockstep steps per wall
second, and for comparison the same world stepped without ROS (measure + ground truth + step).
With ``--separate`` it also runs the simulator as its own process (``python -m hetform_sim.node``,
as deployed) against the same stand-ins in this process, and reads the rate from its summary line.

    PYTHONPATH=hetform_agent:hetform_sim:hetform_bringup .venv/bin/python bench/sim_step_rate.py [--duration 10]

The machine's other load moves the numbers a lot (x2 on a shared 2-core VM); ``taskset -c 0``
gives the steadiest single-process figure.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "sim"))

from standin import StandinAgent, overrides, vehicle_parameters  # noqa: E402
from machine import speed_line  # noqa: E402

from hetform_agent.offsets import rotating_offset_texts  # noqa: E402
from hetform_bringup.testing import BackgroundExecutor, isolated_context, wait_for  # noqa: E402
from hetform_sim.node import SimulatorNode  # noqa: E402
from hetform_sim.parameters import read_settings, read_world  # noqa: E402
from hetform_sim.world import World  # noqa: E402

PAPER_DISTURBANCE = ["0.25*sin(t) + 0.5*sin(20*t)", "0", "0.4*sin(t) + 0.5*sin(10*t)"]
SETS = ["eq29"] * 4 + ["eq30"] * 3 + ["eq31"] * 4
START = [(0.0, 0.0), (-0.045, 5.023), (-0.035, 1.616), (-1.145, -3.557), (1.071, 0.386), (3.386, -0.607),
         (7.314, 7.100), (-7.313, 5.651), (-7.481, -3.955), (-0.605, -11.444), (9.054, -3.967)]
EDGES = [(0, 1, 1.0), (0, 2, 1.0), (0, 3, 1.0), (0, 4, 1.0), (0, 5, 1.0), (1, 6, 0.4), (5, 6, 0.6),
         (1, 7, 1.0), (2, 8, 1.0), (3, 9, 0.3), (4, 9, 0.7), (4, 10, 1.0)]
COMMANDS = {"eq29": (1.0, 0.0), "eq30": (1.0, 0.0), "eq31": (0.02, 0.02)}
"""Gentle constant inputs: every vehicle drifts forward, none diverges within a minute."""


def pattern() -> dict[int, tuple[float, float]]:
    """Example 1's pentagram P_i relative to the leader at t = 0 (docs/design.md#example1)."""
    inner = {k: (3.0 * math.cos(math.radians(90 + 72 * (k - 1))), 3.0 * math.sin(math.radians(90 + 72 * (k - 1))))
             for k in range(1, 6)}
    outer_after = {7: 1, 8: 2, 9: 3, 10: 4, 6: 5}
    outer = {i: (9.434 * math.cos(math.radians(126 + 72 * (k - 1))), 9.434 * math.sin(math.radians(126 + 72 * (k - 1))))
             for i, k in outer_after.items()}
    return {0: (0.0, 0.0), **inner, **outer}


def example1_parameters(duration_s: float) -> dict[str, object]:
    """Simulator parameters of Example 1 (vehicle leader) for ``duration_s`` of simulated time."""
    shape = pattern()
    params: dict[str, object] = {"agent_ids": list(range(11)), "duration_s": duration_s, "markers_rate_hz": 5.0}
    for i, set_name in enumerate(SETS):
        params.update(vehicle_parameters(i, set_name))
        params[f"agent_{i}.initial_pose"] = [START[i][0], START[i][1], 0.0]
        params[f"agent_{i}.disturbance"] = PAPER_DISTURBANCE
    texts = [rotating_offset_texts(shape[i], shape[j], 0.5) for j, i, _ in EDGES]
    params.update({"edges.source": [j for j, _, _ in EDGES], "edges.target": [i for _, i, _ in EDGES],
                   "edges.weight": [w for _, _, w in EDGES], "edges.offset_x": [x for x, _ in texts],
                   "edges.offset_y": [y for _, y in texts]})
    return params


def add_standins(context, executor: BackgroundExecutor) -> None:
    """Example 1's 11 stand-in agents, spun by ``executor``."""
    for i, set_name in enumerate(SETS):
        names = ("tau_L", "tau_R") if set_name == "eq31" else ("F", "T")
        executor.add_node(StandinAgent(context, i, [j for j, target, _ in EDGES if target == i],
                                       COMMANDS[set_name], names))


def ros_rate(duration_s: float) -> tuple[float, int]:
    """(lockstep steps per wall second, steps) of the node with 11 stand-ins in one executor."""
    with isolated_context() as context:
        executor = BackgroundExecutor(context)
        sim = SimulatorNode(context=context, parameter_overrides=overrides(example1_parameters(duration_s)))
        executor.add_node(sim)
        add_standins(context, executor)
        if not wait_for(sim.done.done, 30.0 + 10.0 * duration_s):
            raise SystemExit("the simulator did not finish")
        rate, steps = sim.step_rate, sim.steps
        executor.shutdown()
    return rate, steps


def separate_rate(duration_s: float) -> float:
    """Lockstep steps per wall second of the simulator process against the 11 stand-ins here."""
    domain_id = 60 + os.getpid() % 30
    lines = ["/sim/simulator:", "  ros__parameters:"]
    lines += [f"    {name}: {value!r}".replace("'", '"') for name, value in example1_parameters(duration_s).items()]
    with tempfile.NamedTemporaryFile("w", suffix=".yaml") as handle, isolated_context(domain_id) as context:
        handle.write("\n".join(lines) + "\n")
        handle.flush()
        executor = BackgroundExecutor(context)
        add_standins(context, executor)
        proc = subprocess.run([sys.executable, "-m", "hetform_sim.node", "--ros-args", "--params-file", handle.name],
                              env=dict(os.environ, ROS_DOMAIN_ID=str(domain_id)), capture_output=True, text=True,
                              timeout=60.0 + 10.0 * duration_s)
        executor.shutdown()
    found = re.search(r"at ([0-9.]+) steps per wall second", proc.stderr + proc.stdout)
    if proc.returncode != 0 or not found:
        raise SystemExit(f"the simulator process failed ({proc.returncode}): {proc.stderr.strip()[-500:]}")
    return float(found.group(1))


def world_rate(duration_s: float) -> float:
    """Steps per wall second of the same world without ROS (measure, ground truth, step)."""
    with isolated_context() as context:
        from rclpy.node import Node

        holder = Node("parameters", context=context, parameter_overrides=overrides(example1_parameters(duration_s)))
        settings = read_settings(holder)
        world = World(read_world(holder, settings))
        holder.destroy_node()
    commands = {i: COMMANDS[s] for i, s in enumerate(SETS)}
    start = time.perf_counter()
    for _ in range(settings.steps):
        world.measure()
        world.ground_truth()
        world.step(commands)
    return settings.steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds (100 steps each)")
    parser.add_argument("--separate", action="store_true", help="also run the simulator as its own process")
    args = parser.parse_args()
    print(speed_line())
    rate, steps = ros_rate(args.duration)
    print(f"lockstep, simulator + 11 stand-in agents in one process: {rate:.0f} steps per wall second"
          f" ({steps} steps)")
    if args.separate:
        print(f"lockstep, simulator process + 11 stand-ins in another: {separate_rate(args.duration):.0f}"
              " steps per wall second")
    print(f"world alone, no ROS: {world_rate(args.duration):.0f} steps per wall second")


if __name__ == "__main__":
    main()
