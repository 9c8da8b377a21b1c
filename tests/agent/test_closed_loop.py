"""Closed loop without ROS at 100 Hz: controller core + the pure world, the paper's disturbances.

The virtual leader runs on a circle of radius 4 m at 0.5 rad/s. (On a slower circle the scheme
converges more slowly: with z1, z3 held near 0 a lateral error only turns into a surge error as
the vehicle turns, so the slowest mode decays like exp(-omega^2 t); at 0.2 rad/s that is 25 s.)
"""
from __future__ import annotations

import pytest

from closed_loop_support import PAPER_DISTURBANCE, rms, run
from hetform_agent.controller import ControllerConfig, FormationController, Mode
from hetform_agent.offsets import Offset
from hetform_agent.paths import circle_path
from hetform_agent.vehicles import make_vehicle
from hetform_sim.world import World
from hetform_sim.world_config import AgentConfig, EdgeConfig, FaultConfig, LeaderConfig, WorldConfig

pytestmark = pytest.mark.slow  # closed-loop runs of whole small formations
PATH = circle_path(4.0, 0.5)
PERIOD = 0.01
SETTLED = slice(round(25.0 / PERIOD), None)  # samples from 25 s on


def build(agents, edges, faults=()):
    """World + one controller per follower, phi = 0.05 (rate-aware default at 100 Hz)."""
    world = World(WorldConfig(
        agents=tuple(AgentConfig(i, make_vehicle(kind, params), pose, PAPER_DISTURBANCE)
                     for i, kind, params, pose in agents),
        edges=tuple(EdgeConfig(j, i, w, offset) for j, i, w, offset in edges),
        leader=LeaderConfig("virtual", PATH), faults=tuple(faults), control_period_s=PERIOD))
    controllers = {}
    for i, kind, params, _ in agents:
        neighbors = {j: (w, offset) for j, target, w, offset in edges if target == i}
        controllers[i] = FormationController(make_vehicle(kind, params),
                                             ControllerConfig(neighbors, phi=0.05, control_period_s=PERIOD))
    return world, controllers


BEHIND = Offset.constant(-2.0, 0.0)


@pytest.mark.parametrize("kind,params", [("vessel_diagonal", "eq29"), ("diff_drive", "eq31")])
def test_single_follower_tracks_the_virtual_leader(kind, params):
    world, controllers = build([(1, kind, params, (1.0, -1.0, 0.0))], [(0, 1, 1.0, BEHIND)])
    trace = run(world, controllers, 30.0)
    errors = trace.errors[1]
    assert {out.mode for out in trace.outputs[1]} == {Mode.NOMINAL}
    assert errors[0] > 1.0
    assert rms(errors[SETTLED]) < 0.03
    assert max(errors[SETTLED]) < 0.06


def test_chain_robot_behind_vessel_behind_the_leader_converges():
    world, controllers = build(
        [(1, "vessel_diagonal", "eq29", (1.0, -1.0, 0.0)), (2, "diff_drive", "eq31", (0.5, -3.0, 0.0))],
        [(0, 1, 1.0, BEHIND), (1, 2, 1.0, Offset.constant(0.0, -1.5))])
    errors = run(world, controllers, 30.0).errors
    for i in (1, 2):
        assert rms(errors[i][SETTLED]) < 0.04


def test_a_broken_link_degrades_and_the_formation_still_converges():
    # Robot 2 follows the leader and vessel 1 (offsets consistent); edge 1 -> 2 breaks at 5 s.
    world, controllers = build(
        [(1, "vessel_diagonal", "eq29", (1.0, -1.0, 0.0)), (2, "diff_drive", "eq31", (0.5, -3.0, 0.0))],
        [(0, 1, 1.0, BEHIND), (0, 2, 0.5, Offset.constant(-2.0, -1.5)), (1, 2, 0.5, Offset.constant(0.0, -1.5))],
        faults=[FaultConfig("break", 1, 2, start_s=5.0)])
    trace = run(world, controllers, 30.0)
    broken = round(5.0 / PERIOD)
    before, after = trace.outputs[2][broken - 1], trace.outputs[2][broken + 3]
    assert before.mode == Mode.NOMINAL and before.neighbors_used == (0, 1)
    # Held for link_timeout_s = 3 periods, then dropped and the weights renormalised.
    assert after.mode == Mode.DEGRADED and after.neighbors_used == (0,) and after.weights_used == (1.0,)
    assert trace.outputs[2][broken + 2].neighbors_used == (0, 1)
    assert rms(trace.errors[2][SETTLED]) < 0.03
