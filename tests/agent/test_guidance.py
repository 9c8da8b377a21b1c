"""LOS guidance (hetform_agent.guidance): the bounds of the law, its analytic c', the integral, and
the closed loop closing a lateral gap on a straight line at the rate k_l."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from hetform_agent.controller import ControllerConfig, ControllerConfigError
from hetform_agent.error_transform import error_z, psi
from hetform_agent.feasible_heading import HeadingState, body_components
from hetform_agent.feedback_transformation import tau1_surge
from hetform_agent.guidance import (
    GuidanceParameterError, LosGains, LosGuidance, correction_limit, integrand, lateral_speed, los_correction,
    true_motion_state,
)
from hetform_agent.offsets import Offset

GAINS = LosGains()


def test_no_correction_at_rest():
    out = los_correction((0.0, 0.0), (0.3, -0.2), (2.0, 5.0), (0.1, 0.0), GAINS)
    assert out.c == (0.0, 0.0) and out.c_dot == (0.0, 0.0)
    assert out.v_r == (0.0, 0.0) and out.a_r == (0.3, -0.2)


def test_sigma_is_bounded_by_c_lim_and_c_lim_by_c_max_and_t_max_u():
    for speed in (0.01, 0.2, 1.0, 7.0):
        limit, _ = correction_limit(speed, GAINS)
        assert limit < min(GAINS.c_max, GAINS.t_max * speed)
        for eta in (-1e3, -3.0, -0.1, 0.0, 0.1, 3.0, 1e3):
            sigma = lateral_speed(eta, limit, GAINS.k_l)[0]
            assert abs(sigma) < limit
    # Near zero error the law is linear with slope k_l.
    assert lateral_speed(1e-6, 0.4, 0.5)[0] == pytest.approx(0.5e-6, rel=1e-9)


def test_v_r_never_shorter_than_the_desired_speed_and_the_los_angle_is_bounded():
    rng = np.random.default_rng(3)
    for _ in range(200):
        pbar_dot = tuple(rng.normal(size=2) * rng.uniform(0.01, 5.0))
        out = los_correction(pbar_dot, tuple(rng.normal(size=2)), tuple(rng.normal(size=2) * 5.0),
                             tuple(rng.normal(size=2)), GAINS)
        speed = math.hypot(*pbar_dot)
        assert math.hypot(*out.v_r) >= speed
        assert abs(out.c[0] * pbar_dot[0] + out.c[1] * pbar_dot[1]) < 1e-12 * (1.0 + speed)  # normal to pbar'
        assert math.hypot(*out.c) / speed <= GAINS.t_max


def test_the_correction_steers_towards_the_path():
    # Moving along +x, 1 m to the left of the desired point: c points right (-y).
    out = los_correction((1.0, 0.0), (0.0, 0.0), (0.0, 1.0), (0.0, 0.0), GAINS)
    assert out.e_n == 1.0 and out.c[0] == 0.0 and out.c[1] < 0.0


def test_c_dot_is_the_time_derivative_of_c():
    # pbar(t) on a curve with changing speed, e(t) = p(t) - pbar(t) arbitrary smooth.
    def pbar_dot(t):
        return (1.0 + 0.3 * math.sin(t), 0.8 * math.cos(0.7 * t))

    def pbar_ddot(t):
        return (0.3 * math.cos(t), -0.56 * math.sin(0.7 * t))

    def e(t):
        return (0.4 * math.cos(1.3 * t), 0.9 * math.sin(0.5 * t) + 0.2)

    def e_dot(t):
        return (-0.52 * math.sin(1.3 * t), 0.45 * math.cos(0.5 * t))

    def c_at(s, gains, integral):
        return los_correction(pbar_dot(s), pbar_ddot(s), e(s), e_dot(s), gains, integral).c

    step = 1e-6
    for gains in (LosGains(), LosGains(k_i=0.2)):
        for t in (0.0, 0.7, 2.1, 4.0):
            now = los_correction(pbar_dot(t), pbar_ddot(t), e(t), e_dot(t), gains, 0.3)
            # The integral moves with I' = now.integrand (counted by c' only when k_i > 0).
            ahead, behind = c_at(t + step, gains, 0.3 + step * now.integrand), c_at(t - step, gains,
                                                                                   0.3 - step * now.integrand)
            numeric = [(a - b) / (2 * step) for a, b in zip(ahead, behind)]
            assert now.c_dot == pytest.approx(numeric, abs=1e-7)


def test_the_integral_is_gated_and_bounded():
    assert integrand(0.01, 0.1) == pytest.approx(0.01 / 1.01)
    assert integrand(10.0, 0.1) == pytest.approx(10.0 / 10001.0)
    assert max(integrand(x, 0.1) for x in np.linspace(0, 5, 5001)) == pytest.approx(0.05, rel=1e-4)
    guidance = LosGuidance(LosGains(k_i=0.2, i_max=1.0))
    for _ in range(100_000):
        guidance.correct(0.01, (1.0, 0.0), (0.0, 0.0), (0.0, 0.1), (0.0, 0.0))
    assert guidance.integral == pytest.approx(1.0 / 0.2)
    # A clipped integral holds eta at e_n + I_max and no longer counts in eta'.
    clipped = los_correction((1.0, 0.0), (0.0, 0.0), (0.0, 0.1), (0.0, 0.0), LosGains(k_i=0.2), 100.0)
    limit = correction_limit(1.0, GAINS)[0]
    assert clipped.c[1] == pytest.approx(-lateral_speed(1.1, limit, 0.5)[0])
    assert clipped.c_dot == (-0.0, -0.0)
    guidance.reset()
    assert guidance.integral == 0.0


@pytest.mark.parametrize("field, value, message", [
    ("k_l", 0.0, "los_k_l must be > 0, got 0.0"),
    ("t_max", -1.0, "los_t_max must be > 0, got -1.0"),
    ("k_i", -0.1, "los_k_i must be >= 0, got -0.1"),
    ("e_i", math.nan, "los_e_i must be a finite number, got nan"),
])
def test_bad_gains_are_one_line_errors(field, value, message):
    with pytest.raises(GuidanceParameterError, match=f"^{re.escape(message)}$"):
        LosGains(**{field: value})
    with pytest.raises(ControllerConfigError, match=f"^{re.escape(message)}$"):
        ControllerConfig({1: (1.0, Offset.constant(0.0, 0.0))}, guidance="los", **{f"los_{field}": value})


def test_an_unknown_guidance_is_refused():
    with pytest.raises(ControllerConfigError, match="^guidance must be one of none, los, got 'pursuit'$"):
        ControllerConfig({1: (1.0, Offset.constant(0.0, 0.0))}, guidance="pursuit")


def test_true_motion_state_keeps_z1_z2_tau1_psi_of_the_paper():
    # The paper's state at thetabar and the corrected one at theta_c give the same z1, z2, tau1, Psi:
    # they depend on the frame only through R(theta)^T pbar' and R(theta)^T pbar''.
    pbar_dot, pbar_ddot = (0.9, 0.3), (-0.2, 0.4)

    def state(thetabar, omegabar, omegabar_dot):
        vbar = body_components(thetabar, *pbar_dot)
        a = body_components(thetabar, *pbar_ddot)
        return HeadingState(thetabar, omegabar, omegabar_dot, *vbar, a[0] + omegabar * vbar[1],
                            a[1] - omegabar * vbar[0])

    paper = state(0.3, 0.05, 0.01)
    corrected = HeadingState(-0.4, 0.2, -0.3, 1.7, -0.5, 0.0, 9.0)  # vbar of some v_r
    rebased = true_motion_state(corrected, pbar_dot, pbar_ddot)
    assert (rebased.thetabar, rebased.omegabar, rebased.omegabar_dot) == (-0.4, 0.2, -0.3)
    own = (0.7, -0.1, 0.15, 0.1)  # v_x, v_y, omega, theta
    e_b, lam = (0.3, -0.6), -1.0
    z_paper, z_rebased = error_z(*own, e_b, paper, lam), error_z(*own, e_b, rebased, lam)
    assert z_rebased[:2] == pytest.approx(z_paper[:2], abs=1e-12)
    assert z_rebased[2] != pytest.approx(z_paper[2])
    assert tau1_surge(0.2, *own, rebased, lam, 0.5) == pytest.approx(tau1_surge(0.2, *own, paper, lam, 0.5), abs=1e-12)
    assert psi(*own, 0.3, rebased, lam) == pytest.approx(psi(*own, 0.3, paper, lam), abs=1e-12)


@pytest.mark.parametrize("kind, params", [("vessel_diagonal", "eq29"), ("diff_drive", "eq31")])
def test_on_a_straight_line_a_small_lateral_error_decays_at_the_rate_k_l(kind, params):
    """Closed loop (controller core + pure world, no disturbance, the robust preset): a follower
    started 5 cm off its line behind a virtual leader on a straight line. Without guidance the
    error stays; with LOS, log |e_y| falls at ~k_l = 0.5 1/s once z1, z3 have settled."""
    from closed_loop_support import run

    from hetform_agent.controller import FormationController, controller_preset
    from hetform_agent.paths import line_path
    from hetform_agent.vehicles import make_vehicle
    from hetform_sim.world import World
    from hetform_sim.world_config import AgentConfig, EdgeConfig, LeaderConfig, WorldConfig

    def lateral_errors(guidance: str) -> np.ndarray:
        offset = Offset.constant(-2.0, 2.0)
        world = World(WorldConfig(
            agents=(AgentConfig(1, make_vehicle(kind, params), (-2.0, 2.05, 0.0)),),
            edges=(EdgeConfig(0, 1, 1.0, offset),), leader=LeaderConfig("virtual", line_path(1.0, 0.0, (0.0, 0.0))),
            control_period_s=0.01))
        config = ControllerConfig({0: (1.0, offset)}, **{**controller_preset("robust"), "guidance": guidance})
        trace = run(world, {1: FormationController(make_vehicle(kind, params), config)}, 13.0)
        return np.abs([out.formation_error[1] for out in trace.outputs[1]])

    stays = lateral_errors("none")
    assert stays[-1] == pytest.approx(0.05, abs=1e-3)
    e_y = lateral_errors("los")
    rate = -math.log(e_y[1300] / e_y[800]) / 5.0
    assert rate == pytest.approx(GAINS.k_l, rel=0.05)
