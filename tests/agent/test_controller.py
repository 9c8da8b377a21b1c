"""FormationController: composition order, modes, limits, link handling and the leader's sample."""
from __future__ import annotations

import math

import pytest

from hetform_agent import paths
from hetform_agent.controller import (
    ControllerConfig,
    ControllerConfigError,
    ControllerInputError,
    FormationController,
    Mode,
)
from hetform_agent.laws import u1_remark3, u1_sliding
from hetform_agent.motion import Motion, NeighborSample, RelativePose
from hetform_agent.offsets import Offset
from hetform_agent.vehicles import make_vehicle

ZERO = Offset.constant(0.0, 0.0)


def neighbor(j, t, dx, dy, heading=0.0, v_x=1.0, omega=0.0, dv_x=0.0, dv_y=0.0, own_heading=0.0):
    return NeighborSample(j, RelativePose(dx, dy, math.remainder(heading - own_heading, math.tau)),
                          Motion(t, heading, v_x, 0.0, omega, dv_x, dv_y, 0.0))


def rest(t, heading=0.0):
    return Motion(t, heading, 0.0, 0.0, 0.0)


def controller(kind="vessel_diagonal", params="eq29", neighbors=None, **options):
    config = ControllerConfig(neighbors or {1: (1.0, ZERO)}, **options)
    return FormationController(make_vehicle(kind, params), config)


@pytest.mark.parametrize("options", [
    {"neighbors": {}},
    {"neighbors": {1: (0.0, ZERO)}},
    {"neighbors": {1: (1.0, "not an offset")}},
    {"lambda_": 0.5}, {"k1": 0.0}, {"k2": "3"}, {"phi": -0.05}, {"c": math.nan},
    {"linear_law": "backstepping"}, {"link_timeout_s": -0.01},
    {"actuator_min": (1.0,)}, {"actuator_min": (1.0, 1.0), "actuator_max": (0.0, 2.0)},
    {"derivative_tau_s": -1.0},
])
def test_bad_configurations_are_rejected(options):
    options = {"neighbors": {1: (1.0, ZERO)}, **options}
    with pytest.raises(ControllerConfigError):
        ControllerConfig(**options)


def test_first_step_points_thetabar_along_the_desired_velocity():
    ctl = controller()
    out = ctl.step(rest(0.0), {1: neighbor(1, 0.0, 3.0, 0.0, heading=0.5 * math.pi)})
    assert out.thetabar == pytest.approx(0.5 * math.pi)
    assert out.mode == Mode.NOMINAL and out.neighbors_used == (1,) and out.weights_used == (1.0,)


def test_formation_error_is_in_the_world_frame():
    # Own heading 90 deg sees its neighbor at (2, 0): world (0, 2); offset (-1, 0): pbar - p = (-1, 2).
    ctl = controller(neighbors={1: (1.0, Offset.constant(-1.0, 0.0))})
    out = ctl.step(rest(0.0, 0.5 * math.pi), {1: neighbor(1, 0.0, 2.0, 0.0, own_heading=0.5 * math.pi)})
    assert out.formation_error[:2] == pytest.approx((1.0, -2.0))
    assert out.formation_error[2] == pytest.approx(0.5 * math.pi)  # thetabar = 0 along the neighbor's velocity
    # z of Eq. (8) at rest: e_b = R(90)^T (1, -2) = (-2, -1); vbar = (1, 0), Delta = 90 deg:
    # ev = (0 - sin(D) 0, 0 + sin(D) 1) = (0, 1); z1 = 0 + e_bx = -2, z2 = 1 + e_by = 0.
    assert out.z[:2] == pytest.approx((-2.0, 0.0))


def test_hold_without_neighbors_brings_the_vehicle_to_rest():
    ctl = controller(k1=3.0, k2=2.0, phi=0.05)
    moving = Motion(0.0, 0.2, 1.0, 0.1, 0.5)
    out = ctl.step(moving, {})
    assert out.mode == Mode.HOLD and out.neighbors_used == () and math.isnan(out.s)
    assert all(math.isnan(e) for e in out.formation_error + out.z)
    f_x, _, f_omega = ctl.vehicle.generic_terms(1.0, 0.1, 0.5, 0.2)
    assert f_x + out.tau1 == pytest.approx(-3.0 * math.tanh(1.0 / 0.05))
    assert f_omega + out.tau2 == pytest.approx(-2.0 * math.tanh(0.5 / 0.05))


def test_a_dropped_neighbor_degrades_and_its_return_restores():
    ctl = controller(neighbors={1: (0.4, ZERO), 2: (0.6, ZERO)}, link_timeout_s=0.03)
    both = lambda t: {1: neighbor(1, t, 2.0, 0.0), 2: neighbor(2, t, 0.0, 2.0)}
    assert ctl.step(rest(0.0), both(0.0)).weights_used == pytest.approx((0.4, 0.6))
    for k in (1, 2, 3):  # neighbor 2 silent but held
        out = ctl.step(rest(0.01 * k), {1: neighbor(1, 0.01 * k, 2.0, 0.0)})
        assert out.mode == Mode.NOMINAL and out.neighbors_used == (1, 2)
    out = ctl.step(rest(0.04), {1: neighbor(1, 0.04, 2.0, 0.0)})
    assert out.mode == Mode.DEGRADED and out.neighbors_used == (1,) and out.weights_used == (1.0,)
    assert out.formation_error[:2] == pytest.approx((-2.0, 0.0))
    out = ctl.step(rest(0.05), both(0.05))
    assert out.mode == Mode.NOMINAL and out.neighbors_used == (1, 2)


def test_link_change_gives_no_derivative_kick():
    # Vessel: omegabar is algebraic in pbar''; when neighbor 2 (accelerating sideways) drops,
    # omegabar jumps, but its filtered derivative is re-seated, not kicked.
    ctl = controller(neighbors={1: (0.5, ZERO), 2: (0.5, ZERO)}, link_timeout_s=0.0)
    for k in range(20):
        t = 0.01 * k
        ctl.step(rest(t), {1: neighbor(1, t, 2.0, 0.0), 2: neighbor(2, t, 0.0, 2.0, dv_y=0.8)})
    before = ctl.heading
    out = ctl.step(rest(0.2), {1: neighbor(1, 0.2, 2.0, 0.0)})
    assert out.mode == Mode.DEGRADED
    assert abs(out.omegabar - before.omegabar) > 0.1
    assert ctl.heading.omegabar_dot == before.omegabar_dot


def test_paper_law_switches_to_remark3_below_omega_min():
    sample = {1: neighbor(1, 0.0, 2.0, 0.5)}
    paper = controller(linear_law="paper", omega_min=0.1)
    remark3 = controller()
    slow = Motion(0.0, 0.0, 0.5, 0.0, 0.05)
    out = paper.step(slow, sample)
    assert out.mode == Mode.HYBRID
    assert out.tau1 == pytest.approx(remark3.step(slow, sample).tau1)
    fast = Motion(0.01, 0.0, 0.5, 0.0, 0.4)
    out = paper.step(fast, {1: neighbor(1, 0.01, 2.0, 0.5)})
    assert out.mode == Mode.NOMINAL


def test_paper_law_input_satisfies_the_reaching_condition():
    # With u1 from (25), tau1 differs from the Remark 3 one by exactly the difference of the u1's.
    paper, remark3 = controller(linear_law="paper", phi=0.05), controller(phi=0.05)
    own = Motion(0.0, 0.1, 0.8, 0.02, 0.6, domega=0.3)
    sample = {1: neighbor(1, 0.0, 2.0, 0.5)}
    a, b = paper.step(own, sample), remark3.step(own, sample)
    z1, z2, _ = a.z
    psi_value = a.s + own.omega * z1 - 3.0 * z2
    # First step: Psi' unknown, so ds/dt = -omega' z1.
    expected = u1_sliding(z1, z2, own.omega, psi_value, a.s, -own.domega * z1, 3.0, 3.0, 0.05)
    assert a.tau1 - b.tau1 == pytest.approx(expected - u1_remark3(z1, 3.0, 0.05))


def test_actuator_limits_clip_and_flag():
    ctl = controller(actuator_min=(-1.0, -0.2), actuator_max=(1.0, 0.2))
    out = ctl.step(rest(0.0), {1: neighbor(1, 0.0, 10.0, 5.0)})
    assert out.saturated
    assert all(lo <= u <= hi for u, lo, hi in zip(out.actuators, (-1.0, -0.2), (1.0, 0.2)))
    assert (out.tau1, out.tau2) == pytest.approx(ctl.vehicle.to_generic(*out.actuators))
    free = controller().step(rest(0.0), {1: neighbor(1, 0.0, 10.0, 5.0)})
    assert not free.saturated and free.actuators == pytest.approx(ctl.vehicle.to_physical(free.tau1, free.tau2))


def test_rejected_samples_are_reported():
    ctl = controller()
    ctl.step(rest(0.0), {1: neighbor(1, 0.0, 2.0, 0.0)})
    out = ctl.step(rest(0.01), {1: neighbor(1, 0.0, 2.0, 0.0)})  # stale
    assert out.rejected == 1 and out.mode == Mode.NOMINAL
    assert ctl.rejected_total == {1: 1}


def test_own_motion_must_be_finite_and_move_forward():
    ctl = controller()
    ctl.step(rest(1.0), {1: neighbor(1, 1.0, 2.0, 0.0)})
    with pytest.raises(ControllerInputError):
        ctl.step(rest(0.99), {})
    with pytest.raises(ControllerInputError):
        ctl.step(Motion(1.01, 0.0, math.nan, 0.0, 0.0), {})


def test_a_neighbor_returning_after_hold_restarts_the_heading():
    ctl = controller(kind="diff_drive", params="eq31", link_timeout_s=0.0)
    ctl.step(rest(0.0), {1: neighbor(1, 0.0, 2.0, 0.0, heading=0.0)})
    assert ctl.step(rest(0.01), {}).mode == Mode.HOLD and ctl.heading is None
    out = ctl.step(rest(0.02), {1: neighbor(1, 0.02, 2.0, 0.0, heading=-0.5 * math.pi)})
    assert out.thetabar == pytest.approx(-0.5 * math.pi)


def test_repeated_stamp_does_not_integrate():
    ctl = controller()
    first = ctl.step(rest(0.0), {1: neighbor(1, 0.0, 2.0, 0.5)})
    again = ctl.step(rest(0.0), {})
    assert again.thetabar == first.thetabar and again.tau1 == pytest.approx(first.tau1)


def test_leader_on_its_path_has_no_formation_error():
    path = paths.circle_path(5.0, 0.2)
    motion = paths.reference_motion(path, 2.0)
    leader = FormationController(make_vehicle("vessel_diagonal", "eq29"),
                                 ControllerConfig({0: (1.0, ZERO)}))
    own = Motion(2.0, motion.heading, motion.v_x, 0.0, motion.omega)
    out = leader.step(own, {0: paths.reference_sample(path, 2.0, motion.heading, path.position(2.0))})
    assert out.formation_error[:2] == pytest.approx((0.0, 0.0), abs=1e-12)
    assert out.neighbors_used == (0,)
