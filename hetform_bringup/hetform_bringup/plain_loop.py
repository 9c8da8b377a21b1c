"""A scenario's lockstep run without ROS: the same world and controller cores, in one loop.

This is the middleware-free limit of ``hetform run``: the simulator's world and every agent's
controller are built from the very parameter dictionaries the nodes get (so from the same
parsing code), and stepped exactly as the lockstep protocol steps them (docs/design.md#lockstep
steps 1-3): at t_k every agent gets its own motion and the link samples stamped t_k that were
delivered, computes, and the world integrates to t_{k+1} with the commands held.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from hetform_agent.controller import FormationController
from hetform_agent.agent_parameters import AgentSetup, build_setup
from hetform_agent.common import LEADER_ID
from hetform_agent.motion import NeighborSample
from hetform_agent.paths import REFERENCE_ID, reference_sample
from hetform_sim.parameters import read_settings, read_world
from hetform_sim.world import Measurement, World

from .params import agent_parameters, simulator_parameters
from .scenario import Scenario


def lockstep_samples(measurement: Measurement, agent_id: int) -> dict[int, NeighborSample]:
    """The samples agent ``agent_id`` computes step k with: those in its ``links_up`` (a delayed one with its stamp)."""
    up = measurement.links_up.get(agent_id, ())
    return {j: measurement.links[(j, agent_id)] for j in up}


@dataclass
class RunResult:
    """Ground truth of a run, sampled at every control step.

    :param t: sample times [s], shape (K,).
    :param ids: vehicle ids, leader first, shape (N,).
    :param kinds: vehicle type per id ("virtual" for a virtual leader).
    :param pose: true x, y, theta per vehicle, shape (K, N, 3).
    :param formation_error: true q_i - qbar_i (Eq. 5) per vehicle, shape (K, N, 3); zeros for the leader.
    :param modes: controller mode per controlled agent per step.
    :param wall_s: wall time of the loop [s].
    :param diverged: the divergence message, if the run ended early.
    """

    t: np.ndarray
    ids: np.ndarray
    kinds: tuple[str, ...]
    pose: np.ndarray
    formation_error: np.ndarray
    modes: dict[int, np.ndarray] = field(default_factory=dict)
    wall_s: float = 0.0
    diverged: str | None = None

    @property
    def followers(self) -> np.ndarray:
        """Column indices of the followers (every vehicle but the leader)."""
        return np.flatnonzero(self.ids != LEADER_ID)

    def rms_position_error(self) -> np.ndarray:
        """RMS over followers of |e_i| (x, y), the headline metric, shape (K,)."""
        e = self.formation_error[:, self.followers, :2]
        return np.sqrt(np.mean(np.sum(e * e, axis=2), axis=1))

    def rms_at(self, t_s: float) -> float:
        """The headline RMS at the sample nearest ``t_s``."""
        return float(self.rms_position_error()[int(np.argmin(np.abs(self.t - t_s)))])

    def rms_over(self, t0_s: float, t1_s: float) -> float:
        """RMS over followers and over the samples in [t0_s, t1_s]."""
        window = (self.t >= t0_s - 1e-9) & (self.t <= t1_s + 1e-9)
        e = self.formation_error[window][:, self.followers, :2]
        return float(np.sqrt(np.mean(np.sum(e * e, axis=2))))


def build(scenario: Scenario, agent_overrides: Mapping[str, Any] | None = None,
          simulator_overrides: Mapping[str, Any] | None = None) -> tuple[World, dict[int, AgentSetup], float]:
    """The world and every agent's setup, from the nodes' own parameter dictionaries.

    :param agent_overrides: parameter values replacing the scenario's for every agent.
    :param simulator_overrides: parameter values replacing the scenario's for the simulator.
    :returns: (world, setups by agent id, duration_s).
    """
    sim = {**simulator_parameters(scenario, participants=[]), **(simulator_overrides or {})}
    settings = read_settings(sim)
    world = World(read_world(sim, settings))
    setups = {}
    for agent in scenario.node_ids:
        values = {**agent_parameters(scenario, agent), **(agent_overrides or {})}
        setups[agent] = build_setup(agent, values)
    return world, setups, settings.duration_s


def run_scenario(scenario: Scenario, *, duration_s: float | None = None,
                 agent_overrides: Mapping[str, Any] | None = None,
                 simulator_overrides: Mapping[str, Any] | None = None) -> RunResult:
    """Run ``scenario`` in lockstep without ROS and return its ground truth.

    :param duration_s: overrides the scenario's duration [s].
    :param agent_overrides: agent parameters to override (e.g. ``{"gains.phi": 0.1}``).
    :param simulator_overrides: simulator parameters to override.
    """
    world, setups, scenario_duration = build(scenario, agent_overrides, simulator_overrides)
    duration = scenario_duration if duration_s is None else duration_s
    controllers = {i: FormationController(s.vehicle, s.config) for i, s in setups.items()}
    stop_at = scenario.agent_stops()
    period = 1.0 / next(iter(setups.values())).control_rate_hz
    steps = max(1, int(np.ceil(duration / period - 1e-9)))
    truth0 = world.ground_truth()
    ids = np.array([v.id for v in truth0])
    kinds = tuple(v.vehicle_type for v in truth0)
    # Rows are collected in lists and become arrays once at the end: a numpy row assignment per
    # step costs more than the row itself.
    t: list[float] = []
    pose: list[list[tuple[float, float, float]]] = []
    error: list[list[tuple[float, float, float]]] = []
    modes: dict[int, list[int]] = {i: [] for i in controllers}
    diverged = None
    start = time.perf_counter()
    for k in range(steps + 1):
        truth = world.ground_truth()
        t.append(world.t)
        pose.append([(v.x, v.y, v.theta) for v in truth])
        error.append([v.formation_error for v in truth])
        for mode in modes.values():
            mode.append(0)
        if k == steps:
            break
        m = world.measure()
        commands = {}
        for i, controller in controllers.items():
            if i in stop_at and world.t >= stop_at[i]:
                # A stopped process: its radio dies with it, the actuator watchdog takes its vehicle.
                world.set_silent(i, True)
                continue
            own = m.own[i]
            samples = lockstep_samples(m, i)
            path = setups[i].path
            if path is not None and m.gnss is not None:  # as the agent node: no fix, no reference
                samples[REFERENCE_ID] = reference_sample(path, m.t, own.heading, m.gnss)
            output = controller.step(own, samples)
            modes[i][k] = output.mode
            commands[i] = output.actuators
        try:
            world.step(commands)
        except Exception as err:  # noqa: BLE001 - Divergence is reported, not raised
            if type(err).__name__ != "Divergence":
                raise
            diverged = str(err)
            break
    result = RunResult(np.array(t), ids, kinds, np.array(pose).reshape(len(t), len(ids), 3),
                       np.array(error).reshape(len(t), len(ids), 3),
                       {i: np.array(v, dtype=np.uint8) for i, v in modes.items()}, 0.0, diverged)
    result.wall_s = time.perf_counter() - start
    return result
