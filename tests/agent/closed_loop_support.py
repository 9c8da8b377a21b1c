"""Closed loop without ROS: the controller core driven by the pure world (hetform_sim.world).

Per control period the world's measurement is turned into each controller's inputs (own motion,
the link samples addressed to it), every controller steps, and the world integrates its plants
with the commanded actuators held (RK4 substeps).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

from hetform_agent.controller import ControlOutput, FormationController
from hetform_sim.world import World

PAPER_DISTURBANCE = ("0.25*sin(t) + 0.5*sin(20*t)", "0", "0.4*sin(t) + 0.5*sin(10*t)")
"""Sec. 6: delta_x, delta_y, delta_omega."""


@dataclass
class Trace:
    """Per agent: the true |e_i| (Eq. (5), weights in force) and the controller output at every sample."""

    errors: dict[int, list[float]] = field(default_factory=dict)
    outputs: dict[int, list[ControlOutput]] = field(default_factory=dict)


def run(world: World, controllers: Mapping[int, FormationController], duration_s: float) -> Trace:
    """Run the loop for duration_s from the world's current instant.

    :param world: the world (its agents with a plant must all have a controller).
    :param controllers: agent id -> its controller.
    :param duration_s: simulated time [s].
    :returns: the trace, one entry per sample k = 0 .. duration_s / period.
    """
    trace = Trace({i: [] for i in controllers}, {i: [] for i in controllers})
    steps = round(duration_s / world.config.control_period_s)
    for k in range(steps + 1):
        measurement = world.measure()
        commands = {}
        for i, ctl in controllers.items():
            samples = {j: link for (j, target), link in measurement.links.items() if target == i}
            out = ctl.step(measurement.own[i], samples)
            trace.outputs[i].append(out)
            commands[i] = out.actuators
        for truth in world.ground_truth():
            if truth.id in controllers:
                trace.errors[truth.id].append(math.hypot(*truth.formation_error[:2]))
        if k < steps:
            world.step(commands)
    return trace


def rms(values: list[float]) -> float:
    """Root mean square."""
    return math.sqrt(sum(v * v for v in values) / len(values))
