"""The pure world: geometry, link faults, command guards, divergence and the ground truth."""
from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from hetform_agent.offsets import Offset
from hetform_agent.paths import line_path, reference_motion, sine_path
from hetform_agent.vehicles import VesselDiagonal, make_vehicle
from hetform_sim.plant import integrate
from hetform_sim.world import CommandRejected, Divergence, World, WorldError
from hetform_sim.world_config import (NO_NOISE, NOISE_PRESETS, REALISTIC_NOISE, AgentConfig, EdgeConfig, FaultConfig,
                                      LeaderConfig, SensorNoise, WorldConfig, WorldConfigError)

VESSEL = make_vehicle("vessel_diagonal", "eq29")
ROBOT = make_vehicle("diff_drive", "eq31")
PAPER = ("0.25*sin(t) + 0.5*sin(20*t)", "0", "0.4*sin(t) + 0.5*sin(10*t)")
ZERO = Offset.constant(0.0, 0.0)


def _chain(faults=(), n=3, **kwargs):
    """Vehicle leader 0 and followers 1..n-1, each hearing its predecessor: 0 -> 1 -> 2 ..."""
    agents = tuple(AgentConfig(i, VESSEL if i % 2 == 0 else ROBOT, (2.0 * i, -1.0 * i, 0.1 * i), PAPER)
                   for i in range(n))
    edges = tuple(EdgeConfig(i - 1, i, 1.0, Offset.from_strings("-2", "1")) for i in range(1, n))
    return WorldConfig(agents, edges, LeaderConfig("vehicle"), tuple(faults), **kwargs)


def _commands(world):
    t = world.t
    return {i: (0.5 + 0.1 * math.sin(t + i), 0.02 * math.cos(3 * t)) for i in world.agent_ids}


def _run(config, steps):
    world = World(config)
    trace = []
    for _ in range(steps):
        trace.append((world.measure(), world.ground_truth()))
        world.step(_commands(world))
    return trace, world


def test_two_identical_runs_are_bit_identical():
    faults = [FaultConfig("loss", 0, 1, 0.0, -1.0, 0.4), FaultConfig("delay", 1, 2, 0.05, 0.3, 0.02)]
    first, _ = _run(_chain(faults, seed=7), 60)
    second, _ = _run(_chain(faults, seed=7), 60)
    assert first == second
    assert any((0, 1) not in m.links for m, _ in first) and any((0, 1) in m.links for m, _ in first)


def test_time_is_step_count_times_period():
    world = World(_chain(n=2, control_period_s=0.01, max_substep_s=0.01))
    for _ in range(1000):
        world.step({})
    assert world.t == 10.0


def test_relative_pose_and_motion_by_hand():
    agents = (AgentConfig(0, VESSEL, (1.0, 5.0, -3.0), ("0.3", "0", "-0.2")),
              AgentConfig(1, VESSEL, (1.0, 2.0, math.pi / 2)))
    world = World(WorldConfig(agents, (EdgeConfig(0, 1, 1.0, ZERO),)))
    sample = world.measure().links[(0, 1)]
    # p_0 - p_1 = (0, 3) seen from a body frame turned by pi/2: straight ahead.
    assert (sample.id, sample.t) == (0, 0.0)
    assert sample.pose.dx == pytest.approx(3.0) and sample.pose.dy == pytest.approx(0.0, abs=1e-15)
    assert sample.pose.dtheta == pytest.approx(-3.0 - math.pi / 2 + 2 * math.pi)
    motion = sample.motion
    assert (motion.heading, motion.v_x, motion.v_y, motion.omega) == (-3.0, 0.0, 0.0, 0.0)
    # At rest with no command only the disturbance accelerates: dv = delta.
    assert (motion.dv_x, motion.dv_y, motion.domega) == pytest.approx((0.3, 0.0, -0.2))
    assert world.measure().own[0] == motion and world.measure().gnss == (1.0, 5.0)


def test_relative_pose_after_motion_matches_the_states():
    world = World(_chain(n=3))
    for _ in range(20):
        world.step(_commands(world))
    m = world.measure()
    x1, y1, th1, *_ = world.state(1)
    x2, y2, th2, *_ = world.state(2)
    s = m.links[(1, 2)].pose
    assert s.dx * math.cos(th2) - s.dy * math.sin(th2) == pytest.approx(x1 - x2)
    assert s.dx * math.sin(th2) + s.dy * math.cos(th2) == pytest.approx(y1 - y2)
    assert -math.pi < s.dtheta <= math.pi and math.cos(s.dtheta) == pytest.approx(math.cos(th1 - th2))


def test_measured_acceleration_is_the_plant_derivative_with_the_held_command():
    world = World(_chain(n=2))
    world.step({0: (1.0, 0.2), 1: (0.03, -0.01)})
    world.step({})
    own = world.measure().own[1]
    deriv = ROBOT.plant_derivative(world.state(1), (0.03, -0.01),
                                   (0.25 * math.sin(0.02) + 0.5 * math.sin(0.4), 0.0,
                                    0.4 * math.sin(0.02) + 0.5 * math.sin(0.2)))
    assert (own.t, own.dv_x, own.dv_y, own.domega) == pytest.approx((0.02, *deriv[3:]), rel=1e-12)


def test_a_broken_edge_delivers_nothing_and_nothing_else_changes():
    fault = FaultConfig("break", 1, 2, 0.05, -1.0)
    broken, _ = _run(_chain([fault], n=4), 20)
    intact, _ = _run(_chain(n=4), 20)
    for (m_b, truth_b), (m_i, truth_i) in zip(broken, intact):
        assert ((1, 2) in m_b.links) == (m_b.t < 0.05)
        assert m_b.links_up[2] == (() if m_b.t >= 0.05 else (1,))
        for edge in ((0, 1), (2, 3)):
            assert m_b.links[edge] == m_i.links[edge]
        assert m_b.own == m_i.own
        # Agent 2 has no other edge, so its nominal weight stays in use.
        assert truth_b == truth_i


def test_break_with_an_end_heals():
    trace, _ = _run(_chain([FaultConfig("break", 0, 1, 0.02, 0.05)], n=2), 8)
    assert [(0, 1) in m.links for m, _ in trace] == [True, True, False, False, False, True, True, True]


def test_loss_rate_and_seed():
    def pattern(seed, steps=4000):
        world = World(_chain([FaultConfig("loss", 0, 1, 0.0, -1.0, 0.3)], n=3, seed=seed,
                             max_substep_s=0.01))
        delivered = []
        for _ in range(steps):
            m = world.measure()
            delivered.append((0, 1) in m.links)
            assert (1, 2) in m.links
            world.step({})
        return delivered

    first = pattern(3)
    assert 1.0 - sum(first) / len(first) == pytest.approx(0.3, abs=0.03)
    assert pattern(3, 500) == first[:500]
    assert pattern(4, 500) != first[:500]


def test_delay_delivers_the_old_sample_with_its_stamp():
    fault = FaultConfig("delay", 0, 1, 0.05, 0.1, 0.03)
    delayed, _ = _run(_chain([fault], n=2), 14)
    fresh, _ = _run(_chain(n=2), 14)
    taken = {m.t: m.links[(0, 1)] for m, _ in fresh}
    for m, _ in delayed:
        if 0.05 - 1e-9 <= m.t < 0.08 - 1e-9:
            # The onset: 0.02 .. 0.04 are no newer than the 0.04 already delivered, so nothing arrives.
            assert (0, 1) not in m.links and m.links_up[1] == ()
            continue
        stamp = round(m.t - 0.03, 9) if 0.05 <= m.t < 0.1 else m.t
        expected = next(s for t, s in taken.items() if abs(t - stamp) < 1e-9)
        assert m.links[(0, 1)] == expected
        assert m.links_up[1] == (0,)  # a delayed sample is announced too (with its own stamp in links)
    assert any(m.links[(0, 1)].t < m.t for m, _ in delayed if (0, 1) in m.links)


def test_delay_longer_than_the_run_so_far_delivers_nothing():
    trace, _ = _run(_chain([FaultConfig("delay", 0, 1, 0.0, -1.0, 0.03)], n=2), 5)
    assert [(0, 1) in m.links for m, _ in trace] == [False, False, False, True, True]
    assert trace[3][0].links[(0, 1)].t == 0.0


def test_bad_commands_are_rejected_counted_and_the_last_valid_one_held():
    agents = (AgentConfig(0, VESSEL, (0.0, 0.0, 0.0), PAPER, actuator_min=(-5.0, -1.0), actuator_max=(5.0, 1.0)),)
    world = World(WorldConfig(agents, ()))
    twin = World(WorldConfig(agents, ()))
    assert world.step({0: (2.0, 0.5)}) == [] and twin.step({0: (2.0, 0.5)}) == []
    events = []
    for bad in ((math.nan, 0.0), (1.0, math.inf), (6.0, 0.0), (0.0, -1.5), (1.0,)):
        events += world.step({0: bad})
        twin.step({0: (2.0, 0.5)})
    assert world.rejected[0] == 5
    assert [e.reason for e in events] == [
        "not finite: F = nan, T = 0.0", "not finite: F = 1.0, T = inf", "F = 6 above its maximum 5",
        "T = -1.5 below its minimum -1", "expected 2 actuator values (F, T), got 1"]
    assert events[2] == CommandRejected(0, 0.03, (6.0, 0.0), "F = 6 above its maximum 5")
    assert world.state(0) == twin.state(0)
    assert world.ground_truth()[0].actuators == (2.0, 0.5)
    world.step({0: (5.0, -1.0)})  # the limits themselves are allowed
    assert world.ground_truth()[0].actuators == (5.0, -1.0) and world.rejected[0] == 5


def test_a_command_for_an_unknown_agent_is_an_error():
    with pytest.raises(WorldError, match="agent 9 has no plant"):
        World(_chain(n=2)).step({9: (0.0, 0.0)})


def test_divergence_by_speed_has_the_exact_message():
    world = World(_chain(n=2, max_speed_mps=0.3))
    speeds = []
    with pytest.raises(Divergence) as caught:
        while True:
            speeds.append(math.hypot(*world.state(1)[3:5]))
            world.step({0: (0.0, 0.0), 1: (0.5, 0.0)})
    assert re.fullmatch(r"diverged: agent 1 at t = \d+\.\d{3} s", str(caught.value))
    assert str(caught.value) == f"diverged: agent 1 at t = {world.t:.3f} s"
    assert max(speeds) <= 0.3 < math.hypot(*world.state(1)[3:5])
    truth = world.ground_truth()[1]
    assert math.hypot(truth.v_x, truth.v_y) > 0.3
    with pytest.raises(Divergence, match="^diverged: agent 1 at t = "):
        world.step({})


def test_divergence_by_non_finite_state():
    @dataclasses.dataclass(frozen=True)
    class Exploding(VesselDiagonal):
        def plant_derivative(self, state, actuators, disturbance):
            return (math.nan,) * 6 if actuators[0] > 1.0 else super().plant_derivative(state, actuators, disturbance)

    exploding = Exploding(**VESSEL.parameters())
    agents = (AgentConfig(0, VESSEL, (0.0, 0.0, 0.0)), AgentConfig(2, exploding, (1.0, 1.0, 0.0)))
    world = World(WorldConfig(agents, (EdgeConfig(0, 2, 1.0, ZERO),)))
    world.step({2: (0.5, 0.0)})
    with pytest.raises(Divergence, match=r"^diverged: agent 2 at t = 0\.020 s$"):
        world.step({2: (2.0, 0.0)})
    assert math.isnan(world.ground_truth()[1].x)


def test_virtual_leader_is_exactly_on_its_path():
    path = sine_path()
    agents = (AgentConfig(1, ROBOT, (-9.795, -8.491, 0.0), PAPER),)
    edge = EdgeConfig(0, 1, 1.0, Offset.from_strings("t/12 - 10", "t/12 - 10"))
    world = World(WorldConfig(agents, (edge,), LeaderConfig("virtual", path)))
    for _ in range(30):
        world.step({1: (0.01, 0.0)})
        leader = world.ground_truth()[0]
        ref = reference_motion(path, world.t)
        assert (leader.id, leader.vehicle_type, leader.actuators) == (0, "virtual", ())
        assert (leader.x, leader.y, leader.theta, leader.v_x, leader.omega) == (*path.position(world.t), ref.heading,
                                                                                ref.v_x, ref.omega)
        assert (leader.x, leader.y) == path.position(world.t)
        assert leader.formation_error == (0.0, 0.0, 0.0)
    m = world.measure()
    assert 0 not in m.own and m.gnss is None
    assert m.links[(0, 1)].motion.heading == ref.heading and m.links[(0, 1)].motion.omega == ref.omega


def test_formation_error_eq5_by_hand():
    agents = (AgentConfig(0, VESSEL, (0.0, 0.0, 0.0)), AgentConfig(1, VESSEL, (4.0, 1.0, 0.0)),
              AgentConfig(2, VESSEL, (-2.0, 3.0, 0.0)), AgentConfig(3, ROBOT, (1.0, 1.0, 0.4)))
    edges = (EdgeConfig(0, 1, 1.0, Offset.from_strings("3", "1")),
             EdgeConfig(0, 2, 1.0, Offset.from_strings("-2", "2")),
             EdgeConfig(1, 3, 0.25, Offset.from_strings("t - 2", "2*t")),
             EdgeConfig(2, 3, 0.75, Offset.from_strings("t + 3", "2*t - 1")))
    world = World(WorldConfig(agents, edges, faults=(FaultConfig("break", 2, 3, 0.01, -1.0),)))
    truth = world.ground_truth()
    assert [v.id for v in truth] == [0, 1, 2, 3] and truth[0].formation_error == (0.0, 0.0, 0.0)
    assert truth[1].formation_error[:2] == pytest.approx((4.0 - 3.0, 1.0 - 1.0))
    assert truth[2].formation_error[:2] == pytest.approx((0.0, 1.0))
    # qbar_3 = 0.25 ((4, 1) + (-2, 0)) + 0.75 ((-2, 3) + (3, -1)) = (1.25, 1.75); desired velocity (1, 2).
    assert truth[3].formation_error == pytest.approx((1.0 - 1.25, 1.0 - 1.75, 0.4 - math.atan2(2.0, 1.0)))
    assert world.weights_in_force(3) == {1: 0.25, 2: 0.75}
    world.step({})
    # Edge 2->3 broken: the remaining weight renormalises to 1.
    assert world.weights_in_force(3) == {1: 1.0}
    x1, y1, *_ = world.state(1)
    x3, y3, *_ = world.state(3)
    error = world.ground_truth()[3].formation_error
    assert error[:2] == pytest.approx((x3 - (x1 + 0.01 - 2.0), y3 - (y1 + 0.02)))


def test_plants_follow_the_plant_integrator():
    world = World(_chain(n=2))
    world.step({0: (1.0, 0.1), 1: (0.02, 0.01)})

    def disturbance(t):
        return (0.25 * math.sin(t) + 0.5 * math.sin(20 * t), 0.0, 0.4 * math.sin(t) + 0.5 * math.sin(10 * t))

    expected = integrate(ROBOT, (2.0, -1.0, 0.1, 0.0, 0.0, 0.0), (0.02, 0.01), 0.0, 0.01, disturbance)
    assert world.state(1) == pytest.approx(expected, rel=1e-12, abs=1e-15)


def test_measure_is_taken_once_per_instant():
    world = World(_chain([FaultConfig("loss", 0, 1, 0.0, -1.0, 0.5)], n=2, seed=1))
    assert world.measure() is world.measure()
    reference = World(_chain([FaultConfig("loss", 0, 1, 0.0, -1.0, 0.5)], n=2, seed=1))
    for _ in range(30):  # the reference never calls measure(); step() samples for it
        world.measure()
        world.step({})
        reference.step({})
    assert world.measure() == reference.measure()


@pytest.mark.parametrize("change, message", [
    (dict(leader=LeaderConfig("virtual", None)), "a virtual leader has no plant"),
    (dict(faults=(FaultConfig("break", 2, 1),)), r"fault break on 2->1: no such edge"),
    (dict(faults=(FaultConfig("loss", 0, 1, value=1.5),)), r"loss probability must be in \[0, 1\], got 1.5"),
    (dict(faults=(FaultConfig("delay", 0, 1, value=-0.1),)), "delay must be non-negative"),
    (dict(control_period_s=0.0), "control_period_s must be positive"),
    (dict(edges=(EdgeConfig(1, 0, 1.0, ZERO),)), "the leader receives from nobody"),
    (dict(edges=(EdgeConfig(0, 1, -1.0, ZERO),)), "weight must be positive"),
    (dict(edges=(EdgeConfig(0, 5, 1.0, ZERO),)), "edge 0->5: unknown agent"),
])
def test_inconsistent_configs(change, message):
    with pytest.raises(WorldConfigError, match=message):
        World(dataclasses.replace(_chain(n=2), **change))


def test_virtual_leader_needs_a_path_and_no_plant():
    follower = (AgentConfig(1, ROBOT, (0.0, 0.0, 0.0)),)
    with pytest.raises(WorldConfigError, match="a virtual leader needs a path"):
        World(WorldConfig(follower, (), LeaderConfig("virtual")))
    with pytest.raises(WorldConfigError, match="a vehicle leader needs agent 0"):
        World(WorldConfig(follower, (), LeaderConfig("vehicle", line_path(1.0))))


def test_bad_disturbance_expression_names_the_agent():
    agents = (AgentConfig(0, VESSEL, (0.0, 0.0, 0.0), ("sin(t)", "__import__('os')", "0")),)
    with pytest.raises(WorldConfigError, match=r"^agent 0: disturbance: expression"):
        World(WorldConfig(agents, ()))


# ---------------------------------------------------------------------------------------------
# Sensor noise

NOISE = SensorNoise(heading_rad=0.002, velocity_mps=0.01, yaw_rate_rad_s=0.005, acceleration_mps2=0.05,
                    yaw_acceleration_rad_s2=0.03, relative_position_m=0.005, relative_heading_rad=0.004)


def _noisy(config, noise=NOISE, only=None):
    """``config`` with ``noise`` on every agent (or on the agents in ``only``)."""
    agents = tuple(dataclasses.replace(a, noise=noise) if only is None or a.id in only else a for a in config.agents)
    return dataclasses.replace(config, agents=agents)


def _twins(config, steps, commands_of=_commands, **noisy):
    """The same world with and without noise under the same commands: [(noisy, clean) measurement], worlds."""
    noisy_world, clean_world = World(_noisy(config, **noisy)), World(config)
    pairs = []
    for _ in range(steps):
        pairs.append((noisy_world.measure(), clean_world.measure()))
        commands = commands_of(clean_world)
        noisy_world.step(commands)
        clean_world.step(commands)
    return pairs, noisy_world, clean_world


def test_noise_leaves_the_plants_and_the_ground_truth_untouched():
    _, noisy_world, clean_world = _twins(_chain(n=3), 50)
    assert noisy_world.ground_truth() == clean_world.ground_truth()
    assert [noisy_world.state(i) for i in (0, 1, 2)] == [clean_world.state(i) for i in (0, 1, 2)]


def test_noise_is_seeded_and_reproducible():
    first, _ = _run(_noisy(_chain(n=3, seed=4)), 20)
    second, _ = _run(_noisy(_chain(n=3, seed=4)), 20)
    other, _ = _run(_noisy(_chain(n=3, seed=5)), 20)
    assert first == second
    assert [m.own for m, _ in first] != [m.own for m, _ in other]


def test_noise_has_the_configured_standard_deviations_and_no_bias():
    pairs, _, _ = _twins(_chain(n=2), 1500, commands_of=lambda world: {})
    own = np.array([[a - b for a, b in zip(noisy.own[1][1:], clean.own[1][1:])] for noisy, clean in pairs])
    ranging = np.array([[a - b for a, b in zip(noisy.links[(0, 1)].pose, clean.links[(0, 1)].pose)]
                        for noisy, clean in pairs])
    expected_own = [NOISE.heading_rad, NOISE.velocity_mps, NOISE.velocity_mps, NOISE.yaw_rate_rad_s,
                    NOISE.acceleration_mps2, NOISE.acceleration_mps2, NOISE.yaw_acceleration_rad_s2]
    expected_ranging = [NOISE.relative_position_m, NOISE.relative_position_m, NOISE.relative_heading_rad]
    for residuals, expected in ((own, expected_own), (ranging, expected_ranging)):
        assert np.std(residuals, axis=0) == pytest.approx(expected, rel=0.08)
        assert np.all(np.abs(np.mean(residuals, axis=0)) < 4.0 * np.array(expected) / math.sqrt(len(residuals)))
    # White: consecutive draws are uncorrelated.
    lag1 = [np.corrcoef(own[:-1, c], own[1:, c])[0, 1] for c in range(7)]
    assert max(abs(r) for r in lag1) < 0.1


def test_a_neighbor_broadcasts_what_it_senses():
    pairs, _, _ = _twins(_chain(n=3), 5)
    for noisy, _ in pairs:
        assert noisy.links[(0, 1)].motion == noisy.own[0]
        assert noisy.links[(1, 2)].motion == noisy.own[1]


def test_only_the_observer_s_ranging_and_the_owner_s_motion_are_noisy():
    # Noise on agent 2 only: agent 1's own motion and 1's ranging of 0 stay exact, 2's ranging of 1 does not.
    pairs, _, _ = _twins(_chain(n=3), 5, only={2})
    for noisy, clean in pairs:
        assert noisy.own[0] == clean.own[0] and noisy.own[1] == clean.own[1] and noisy.own[2] != clean.own[2]
        assert noisy.links[(0, 1)] == clean.links[(0, 1)]
        assert noisy.links[(1, 2)].pose != clean.links[(1, 2)].pose


def test_a_virtual_leader_broadcasts_its_exact_motion():
    agents = (AgentConfig(1, ROBOT, (-9.795, -8.491, 0.0), PAPER, noise=NOISE),)
    edge = EdgeConfig(0, 1, 1.0, Offset.from_strings("t/12 - 10", "t/12 - 10"))
    world = World(WorldConfig(agents, (edge,), LeaderConfig("virtual", sine_path())))
    world.step({1: (0.01, 0.0)})
    ref = reference_motion(sine_path(), world.t)
    link = world.measure().links[(0, 1)]
    assert (link.motion.heading, link.motion.v_x, link.motion.omega) == (ref.heading, ref.v_x, ref.omega)
    x1, y1, th1, *_ = world.state(1)
    ref_x, ref_y = sine_path().position(world.t)
    exact_dx = math.cos(th1) * (ref_x - x1) + math.sin(th1) * (ref_y - y1)
    assert link.pose.dx != exact_dx and link.pose.dx == pytest.approx(exact_dx, abs=0.05)


def test_faults_do_not_shift_the_noise_of_other_edges():
    # Agent 3 hears 1 and 2; breaking 1->3 must not change what 2->3 measures.
    agents = tuple(AgentConfig(i, VESSEL, (2.0 * i, 1.0 - i, 0.0), PAPER) for i in range(4))
    edges = (EdgeConfig(0, 1, 1.0, ZERO), EdgeConfig(0, 2, 1.0, ZERO), EdgeConfig(1, 3, 0.5, ZERO),
             EdgeConfig(2, 3, 0.5, ZERO))
    intact = _noisy(WorldConfig(agents, edges))
    broken = dataclasses.replace(intact, faults=(FaultConfig("break", 1, 3, 0.0, -1.0),))
    for (m_i, _), (m_b, _) in zip(_run(intact, 10)[0], _run(broken, 10)[0]):
        assert (1, 3) not in m_b.links and m_b.links[(2, 3)] == m_i.links[(2, 3)]


def test_noise_presets_and_validation():
    assert NOISE_PRESETS == {"none": NO_NOISE, "realistic": REALISTIC_NOISE}
    assert not NO_NOISE.active and REALISTIC_NOISE.active
    assert (REALISTIC_NOISE.relative_position_m, REALISTIC_NOISE.relative_heading_rad) == (0.005, 0.002)
    assert (REALISTIC_NOISE.velocity_mps, REALISTIC_NOISE.yaw_rate_rad_s, REALISTIC_NOISE.acceleration_mps2) == (
        0.01, 0.005, 0.05)
    for bad in (SensorNoise(velocity_mps=-0.01), SensorNoise(heading_rad=math.nan)):
        with pytest.raises(WorldConfigError, match=r"agent 0: noise (velocity_mps|heading_rad)"):
            World(_noisy(_chain(n=2), bad, only={0}))


def test_a_silent_source_delivers_nothing_and_its_edges_leave_the_weights_until_it_is_back():
    agents = tuple(AgentConfig(i, VESSEL, (2.0 * i, 0.0, 0.0)) for i in range(4))
    edges = (EdgeConfig(1, 3, 1.0, ZERO), EdgeConfig(2, 3, 3.0, ZERO), EdgeConfig(0, 1, 1.0, ZERO))
    world, twin = World(WorldConfig(agents, edges)), World(WorldConfig(agents, edges))
    world.step({})
    twin.step({})
    world.set_silent(2, True)
    m = world.measure()
    assert set(m.links) == {(1, 3), (0, 1)} and m.links_up[3] == (1,)
    assert world.silent == {2} and world.weights_in_force(3) == {1: 1.0}
    # Only the radio is silent: the vehicle and everybody else's measurements are unchanged.
    assert m.links[(1, 3)] == twin.measure().links[(1, 3)] and world.state(2) == twin.state(2)
    world.step({})
    twin.step({})
    world.set_silent(2, False)
    assert world.measure().links == twin.measure().links and world.weights_in_force(3) == {1: 0.25, 2: 0.75}
    with pytest.raises(WorldError, match="agent 7 has no plant"):
        world.set_silent(7, True)


@pytest.mark.parametrize("action, after", [("zero", (0.0, 0.0)), ("hold", (2.0, 0.5))])
def test_the_actuator_watchdog_applies_its_action_after_command_timeout_s(action, after):
    config = WorldConfig((AgentConfig(0, VESSEL, (0.0, 0.0, 0.0)),), (), command_timeout_s=0.03,
                         on_command_timeout=action)
    world = World(config)
    world.step({0: (2.0, 0.5)})  # applied at t = 0
    applied = []
    for _ in range(5):  # t = 0.01 .. 0.05: ages 0.01 .. 0.05
        world.step({})
        applied.append((world.ground_truth()[0].actuators, 0 in world.timed_out))
    assert applied == [((2.0, 0.5), False)] * 3 + [(after, True)] * 2
    assert world.command_age(0) == pytest.approx(0.06)
    world.step({0: (1.0, 0.0)})
    assert world.ground_truth()[0].actuators == (1.0, 0.0) and world.timed_out == set()


def test_a_step_sent_to_no_agent_does_not_age_a_command_for_the_watchdog():
    """Timeout 3 periods: 10 steps integrated with no sample sent (a realtime simulator catching up) between
    steps whose sample went out; only those count, so the watchdog fires at the 4th of them."""
    world = World(WorldConfig((AgentConfig(0, VESSEL, (0.0, 0.0, 0.0)),), (), command_timeout_s=0.03))
    world.step({0: (2.0, 0.5)})  # applied at t = 0
    timed_out = []
    for sample_sent in [True, False] + [False] * 9 + [True, True, True]:  # from t = 0.01 on
        world.step({}, sample_sent)
        timed_out.append(0 in world.timed_out)
    assert timed_out == [False] * 13 + [True]
    assert world.command_age(0) == pytest.approx(0.15), "the age itself is still the true one"
    world.step({0: (1.0, 0.0)}, sample_sent=False)
    for _ in range(3):
        world.step({}, sample_sent=True)
    assert world.timed_out == set(), "a new command starts the count again"


def test_a_rejected_command_does_not_feed_the_watchdog():
    world = World(WorldConfig((AgentConfig(0, VESSEL, (0.0, 0.0, 0.0)),), (), command_timeout_s=0.01))
    world.step({0: (2.0, 0.5)})
    world.step({0: (math.nan, 0.0)})  # age 0.01: held
    assert world.ground_truth()[0].actuators == (2.0, 0.5)
    world.step({0: (math.nan, 0.0)})  # age 0.02: a NaN is no command, the drive stops
    assert world.ground_truth()[0].actuators == (0.0, 0.0) and world.timed_out == {0}


def test_with_zero_input_a_vessel_drifts_to_rest_and_the_frictionless_robot_coasts():
    agents = (AgentConfig(0, VESSEL, (0.0, 0.0, 0.0)), AgentConfig(1, ROBOT, (0.0, 5.0, 0.0)))
    world = World(WorldConfig(agents, (), command_timeout_s=0.0))
    vessel = make_vehicle("vessel_diagonal", "eq29")
    push = vessel.to_physical(2.0, 0.0), ROBOT.to_physical(2.0, 0.0)
    for _ in range(100):
        world.step({0: push[0], 1: push[1]})
    v0, v1 = world.state(0)[3], world.state(1)[3]
    assert v0 > 0.1 and v1 > 0.1
    for _ in range(1000):  # 10 s without a command: zero input from the first step on
        world.step({})
    assert world.state(0)[3] < 0.1 * v0
    assert world.state(1)[3] == pytest.approx(v1, rel=1e-9)


def test_command_timeout_settings_are_validated():
    agents = (AgentConfig(0, VESSEL, (0.0, 0.0, 0.0)),)
    with pytest.raises(WorldConfigError, match="^command_timeout_s must be >= 0, got -1"):
        World(WorldConfig(agents, (), command_timeout_s=-1.0))
    with pytest.raises(WorldConfigError, match="^on_command_timeout must be one of zero, hold, got 'coast'$"):
        World(WorldConfig(agents, (), on_command_timeout="coast"))


def test_a_current_is_a_constant_sway_force_on_vessels_only():
    """current_mps2 adds to a vessel's delta_y (exactly, through the plant); the robot ignores it."""
    pvtol = make_vehicle("pvtol", "pvtol_example2")
    agents = (AgentConfig(0, VESSEL, (0.0, 0.0, 0.3), PAPER, current_mps2=0.1),
              AgentConfig(1, ROBOT, (2.0, -1.0, 0.1), PAPER, current_mps2=0.1),
              AgentConfig(2, pvtol, (4.0, 1.0, 0.0), PAPER, current_mps2=0.1))
    edges = (EdgeConfig(0, 1, 1.0, ZERO), EdgeConfig(1, 2, 1.0, ZERO))
    world = World(WorldConfig(agents, edges, LeaderConfig("vehicle")))
    commands = {0: (1.0, 0.1), 1: (0.02, 0.01), 2: (9.81, 0.0)}
    world.step(commands)

    def paper(t):
        return (0.25 * math.sin(t) + 0.5 * math.sin(20 * t), 0.0, 0.4 * math.sin(t) + 0.5 * math.sin(10 * t))

    def with_current(t):
        d_x, d_y, d_omega = paper(t)
        return d_x, d_y + 0.1, d_omega

    assert world.state(0) == pytest.approx(
        integrate(VESSEL, (0.0, 0.0, 0.3, 0.0, 0.0, 0.0), commands[0], 0.0, 0.01, with_current), rel=1e-12, abs=1e-15)
    assert world.state(0) != pytest.approx(
        integrate(VESSEL, (0.0, 0.0, 0.3, 0.0, 0.0, 0.0), commands[0], 0.0, 0.01, paper), rel=1e-9, abs=1e-12)
    assert world.state(1) == pytest.approx(
        integrate(ROBOT, (2.0, -1.0, 0.1, 0.0, 0.0, 0.0), commands[1], 0.0, 0.01, paper), rel=1e-12, abs=1e-15)
    assert world.state(2) == pytest.approx(
        integrate(pvtol, (4.0, 1.0, 0.0, 0.0, 0.0, 0.0), commands[2], 0.0, 0.01, paper), rel=1e-12, abs=1e-15)
    with pytest.raises(WorldConfigError, match=r"^agent 0: current_mps2"):
        World(WorldConfig((dataclasses.replace(agents[0], current_mps2=math.inf),) + agents[1:], edges,
                          LeaderConfig("vehicle")))
