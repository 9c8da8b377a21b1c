"""Cost of one controller step and one plant step, per vehicle kind and controller preset.

    .venv/bin/python bench/controller_step.py [--duration S] [--scenarios A,B]

Runs the shipped scenarios (Example 1: diagonal vessels and robots; Example 2: coupled vessel,
robots and PVTOL) in the ROS-free lockstep loop (the same maths as the graph) and times every
``FormationController.step`` and every plant integration over one control period (RK4
substeps <= ``max_substep_s``) with ``time.perf_counter_ns``, grouped by vehicle kind: median
and p99 in microseconds over every agent of that kind and every step. Single-threaded Python:
another process on the same core moves the figures, so note the load (printed).
"""
from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict

import numpy as np

from hetform_agent.controller import CONTROLLER_PRESETS, FormationController
from hetform_agent.expression import Expression
from hetform_bringup.launcher import apply_overrides
from hetform_agent.paths import REFERENCE_ID, reference_sample
from hetform_bringup.plain_loop import build, lockstep_samples
from hetform_bringup.scenario import load, resolve
from hetform_sim.plant import integrate
from machine import speed_line


def time_scenario(name: str, preset: str, duration_s: float) -> tuple[dict[str, list[int]], dict[str, list[int]]]:
    """Nanoseconds per controller step and per plant step, by vehicle kind."""
    scenario = apply_overrides(load(resolve(name)), controller_preset=preset)
    world, setups, _ = build(scenario)
    controllers = {i: FormationController(s.vehicle, s.config) for i, s in setups.items()}
    texts = [scenario.disturbance.delta_x, scenario.disturbance.delta_y, scenario.disturbance.delta_omega]
    fx, fy, fw = (Expression.parse(str(text)).value for text in texts)

    def disturbance(t: float) -> tuple[float, float, float]:
        return fx(t), fy(t), fw(t)

    period = 1.0 / scenario.timing.control_rate_hz
    substep = scenario.timing.max_substep_s
    control: dict[str, list[int]] = defaultdict(list)
    plant: dict[str, list[int]] = defaultdict(list)
    clock = time.perf_counter_ns
    for _ in range(int(round(duration_s / period))):
        m = world.measure()
        commands = {}
        for i, controller in controllers.items():
            own = m.own[i]
            samples = lockstep_samples(m, i)
            if setups[i].path is not None:
                samples[REFERENCE_ID] = reference_sample(setups[i].path, m.t, own.heading, m.gnss)
            start = clock()
            out = controller.step(own, samples)
            control[setups[i].vehicle.kind].append(clock() - start)
            commands[i] = out.actuators
        for i, command in commands.items():
            vehicle = setups[i].vehicle
            start = clock()
            integrate(vehicle, world.state(i), command, m.t, period, disturbance, substep)
            plant[vehicle.kind].append(clock() - start)
        world.step(commands)
    return control, plant


def stats_us(values: list[int]) -> tuple[float, float]:
    """(median, p99) of nanosecond samples, in microseconds."""
    median, p99 = np.percentile(np.asarray(values, dtype=float), [50.0, 99.0]) * 1e-3
    return float(median), float(p99)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run (default 10)")
    parser.add_argument("--scenarios", default="example1_pentagram,example2_triangle")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}; {args.duration:g} s per run; "
          "microseconds, median / p99 over every agent of the kind and every step")
    print(speed_line())
    print(f"| {'scenario':<20} | {'preset':<8} | {'vehicle kind':<16} | {'controller step':>17} | {'plant step':>17} |")
    print(f"|{'-' * 22}|{'-' * 10}|{'-' * 18}|{'-' * 19}|{'-' * 19}|")
    for name in args.scenarios.split(","):
        for preset in CONTROLLER_PRESETS:
            control, plant = time_scenario(name, preset, args.duration)
            for kind in sorted(control):
                c, p = stats_us(control[kind]), stats_us(plant[kind])
                print(f"| {name:<20} | {preset:<8} | {kind:<16} | {c[0]:7.1f} / {c[1]:7.1f}"
                      f" | {p[0]:7.1f} / {p[1]:7.1f} |",
                      flush=True)


if __name__ == "__main__":
    main()
