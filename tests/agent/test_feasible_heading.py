"""Feasible heading, ODE (7), against closed-form solutions for every kind."""
from __future__ import annotations

import math
from dataclasses import dataclass

import pytest
from scipy.optimize import brentq

from hetform_agent.feasible_heading import (
    FeasibleHeading,
    HeadingModelError,
    body_components,
    initial_thetabar,
    omegabar_first_order,
    omegabar_nonholonomic,
    _clamp,
)
from hetform_agent.vehicles import VesselDiagonal, make_vehicle

KINDS = [("vessel_diagonal", "eq29"), ("vessel_diagonal", "eq30"), ("diff_drive", "eq31"),
         ("vessel_coupled", "cybership2")]


def circle(radius, rate, t):
    """pbar' and pbar'' of a counter-clockwise circle p = R (cos wt, sin wt)."""
    a = rate * t
    return ((-radius * rate * math.sin(a), radius * rate * math.cos(a)),
            (-radius * rate ** 2 * math.cos(a), -radius * rate ** 2 * math.sin(a)))


def run_circle(vehicle, radius, rate, duration, h=0.01):
    heading = FeasibleHeading(vehicle, 1e-3, h)
    state = heading.initialise(*circle(radius, rate, 0.0), 0.0)
    for k in range(1, round(duration / h) + 1):
        state = heading.advance(h, *circle(radius, rate, k * h))
    tangent = rate * duration + 0.5 * math.pi
    return state, math.remainder(state.thetabar - tangent, math.tau)


@pytest.mark.parametrize("kind,params", KINDS)
def test_straight_line_keeps_thetabar_along_the_velocity(kind, params):
    heading = FeasibleHeading(make_vehicle(kind, params), 1e-3, 0.01)
    velocity = (0.6, -0.8)
    state = heading.initialise(velocity, (0.0, 0.0), 2.0)
    for _ in range(200):
        state = heading.advance(0.01, velocity, (0.0, 0.0))
    assert state.thetabar == pytest.approx(math.atan2(-0.8, 0.6), abs=1e-12)
    assert (state.omegabar, state.omegabar_dot) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert (state.vbar_x, state.vbar_y) == pytest.approx((1.0, 0.0), abs=1e-12)


def test_pvtol_straight_line_hovers_on_an_unstable_equilibrium():
    # Thrust is along body x: at constant velocity thetabar = pi/2 holds (omegabar' = (a_y_b + g cos)/a_y = 0).
    # Linearised, phi = thetabar - pi/2 obeys phi'' = (g/|a_y|) phi: phi(t) = phi0 cosh(sqrt(g/|a_y|) t).
    pvtol = make_vehicle("pvtol", "pvtol_example2")
    heading = FeasibleHeading(pvtol, 1e-3, 0.01)
    state = heading.initialise((1.0, 0.0), (0.0, 0.0), 0.0, thetabar0=0.5 * math.pi)
    for _ in range(30):
        state = heading.advance(0.01, (1.0, 0.0), (0.0, 0.0))
    assert state.thetabar == pytest.approx(0.5 * math.pi, abs=1e-12)
    phi0, rate = 1e-8, math.sqrt(pvtol.g / abs(pvtol.a_y))
    state = heading.initialise((1.0, 0.0), (0.0, 0.0), 0.0, thetabar0=0.5 * math.pi + phi0)
    for _ in range(30):
        state = heading.advance(0.01, (1.0, 0.0), (0.0, 0.0))
    assert (state.thetabar - 0.5 * math.pi) / phi0 == pytest.approx(math.cosh(rate * 0.3), rel=1e-6)
    assert state.omegabar / phi0 == pytest.approx(rate * math.sinh(rate * 0.3), rel=1e-6)


def test_linear_vessel_on_a_circle_settles_at_the_hand_derived_sideslip():
    # Steady on a circle the body components of vbar are constant, so vbar_y' = 0 = f_y:
    # -(m11/m22) V cos(b) w + (d22/m22) V sin(b) = 0 with thetabar = tangent + b, i.e. tan b = m11 w/d22.
    vessel = make_vehicle("vessel_diagonal", "eq29")
    state, beta = run_circle(vessel, 5.0, 0.2, 5.0)
    assert beta == pytest.approx(math.atan(1.412 * 0.2 / 12.99), abs=2e-6)
    assert state.omegabar == pytest.approx(0.2, abs=1e-4)
    assert state.vbar_y_dot == pytest.approx(0.0, abs=1e-4)


def test_power_law_vessel_on_a_circle_settles_at_the_root_of_fy_zero():
    # eq30: m11 V cos(b) w = d22 (V sin b)^alpha22, solved for b.
    vessel = make_vehicle("vessel_diagonal", "eq30")
    speed, rate = 1.0, 0.2
    beta_star = brentq(lambda b: vessel.m11 * speed * math.cos(b) * rate
                       - vessel.d22 * (speed * math.sin(b)) ** vessel.alpha22, 0.0, 1.0)
    _, beta = run_circle(vessel, 5.0, rate, 10.0)
    assert beta == pytest.approx(beta_star, abs=5e-5)


def test_robot_on_a_circle_settles_where_sin_of_the_offset_is_minus_d_over_r():
    # thetabar' = vbar_y/d with vbar_y = -V sin(b): steady w = -R w sin(b)/d, sin(b) = -d/R.
    robot = make_vehicle("diff_drive", "eq31")
    state, beta = run_circle(robot, 5.0, 0.2, 2.0)
    assert beta == pytest.approx(-math.asin(0.08 / 5.0), abs=1e-6)
    assert state.omegabar == pytest.approx(0.2, abs=1e-6)


def test_robot_omegabar_dot_is_the_exact_derivative():
    # omegabar = vbar_y/d, so omegabar' = (a_y_b - omegabar vbar_x)/d; compare with a difference quotient.
    robot = make_vehicle("diff_drive", "eq31")
    heading = FeasibleHeading(robot, 1e-4, 0.01)
    path = lambda t: ((1.0, math.cos(t)), (0.0, -math.sin(t)))  # (t, sin t) of Example 2
    h = 1e-3
    states = [heading.initialise(*path(0.0), 0.0)]
    for k in range(1, 2001):
        states.append(heading.advance(h, *path(k * h)))
    for k in (500, 1000, 1999):
        central = (states[k + 1].omegabar - states[k - 1].omegabar) / (2 * h)
        assert states[k].omegabar_dot == pytest.approx(central, abs=2e-3)


def test_vessel_omegabar_dot_is_filtered_and_reset_without_a_kick():
    vessel = make_vehicle("vessel_diagonal", "eq29")
    heading = FeasibleHeading(vessel, 1e-3, 0.01)
    state = heading.initialise(*circle(5.0, 0.2, 0.0), 0.0)
    for k in range(1, 300):
        state = heading.advance(0.01, *circle(5.0, 0.2, 0.01 * k))
    held = state.omegabar_dot
    heading.reset_derivative()
    # A jump of pbar'' (a weight renormalisation) moves omegabar but not its derivative.
    pd, pdd = circle(5.0, 0.2, 3.0)
    jumped = heading.advance(0.01, pd, (pdd[0] + 0.5, pdd[1]))
    assert jumped.omegabar != pytest.approx(state.omegabar, abs=1e-3)
    assert jumped.omegabar_dot == held


def test_first_order_divisor_is_floored_and_omegabar_clamped():
    vessel = make_vehicle("vessel_diagonal", "eq29")
    one_minus_eta = 1.0 - 1.412 / 1.982
    # At rest with a small lateral acceleration: omegabar = a_y_b / (0.1 (1 - eta)), not infinite.
    assert omegabar_first_order(vessel, 0.0, (0.0, 0.0), (0.0, 0.01)) == pytest.approx(0.01 / (0.1 * one_minus_eta))
    assert omegabar_first_order(vessel, 0.0, (-0.05, 0.0), (0.0, 0.01)) == pytest.approx(-0.01 / (0.1 * one_minus_eta))
    assert omegabar_first_order(vessel, 0.0, (0.0, 0.0), (0.0, 5.0)) == 10.0
    assert omegabar_nonholonomic(0.08, 0.0, (0.0, 5.0)) == 10.0


def test_first_order_omegabar_by_hand():
    # thetabar = 0, pbar' = (2, 0.3), pbar'' = (0.1, 0.4): a_y_b - w vbar_x = f_y(2, 0.3, w)
    # -> w = (0.4 + (d22/m22) 0.3) / (2 (1 - m11/m22)).
    vessel = make_vehicle("vessel_diagonal", "eq29")
    expected = (0.4 + 12.99 / 1.982 * 0.3) / (2.0 * (1.0 - 1.412 / 1.982))
    assert omegabar_first_order(vessel, 0.0, (2.0, 0.3), (0.1, 0.4)) == pytest.approx(expected)


def test_initial_heading_along_velocity_else_acceleration_else_fallback():
    assert initial_thetabar((0.0, 2.0), (1.0, 0.0), 0.3) == pytest.approx(0.5 * math.pi)
    assert initial_thetabar((1e-4, 0.0), (-1.0, 0.0), 0.3) == pytest.approx(math.pi)
    assert initial_thetabar((0.0, 0.0), (0.0, 0.0), 0.3) == 0.3


def test_body_components_rotate_into_the_feasible_frame():
    assert body_components(0.5 * math.pi, 1.0, 2.0) == pytest.approx((2.0, -1.0))


def test_second_order_omegabar_dot_matches_the_evolution():
    # PVTOL near hover for 0.1 s: the reported omegabar' is the slope of the integrated omegabar.
    pvtol = make_vehicle("pvtol", "pvtol_example2")
    heading = FeasibleHeading(pvtol, 1e-4, 0.01)
    h = 1e-3
    state0 = heading.initialise((1.0, 0.0), (0.2, 0.0), 0.0, thetabar0=0.5 * math.pi + 0.001)
    state1 = heading.advance(h, (1.0 + 0.2 * h, 0.0), (0.2, 0.0))
    assert (state1.omegabar - state0.omegabar) / h == pytest.approx(
        0.5 * (state0.omegabar_dot + state1.omegabar_dot), rel=1e-3)


@dataclass(frozen=True)
class QuadraticYawVessel(VesselDiagonal):
    """A made-up vessel whose f_y is quadratic in omega."""

    def generic_terms(self, v_x, v_y, omega, theta):
        f_x, f_y, f_omega = super().generic_terms(v_x, v_y, omega, theta)
        return f_x, f_y + omega * omega, f_omega


def test_first_order_needs_fy_affine_in_omega():
    with pytest.raises(HeadingModelError):
        FeasibleHeading(QuadraticYawVessel(**make_vehicle("vessel_diagonal", "eq29").parameters()))


def test_advance_before_initialise_is_an_error():
    with pytest.raises(HeadingModelError):
        FeasibleHeading(make_vehicle("diff_drive", "eq31")).advance(0.01, (1.0, 0.0), (0.0, 0.0))


def _circle_thetabar(vehicle, h, corrector, duration=2.0):
    """thetabar after ``duration`` on the pentagram's inner circle (3 m at 0.5 rad/s)."""
    heading = FeasibleHeading(vehicle, 1e-3, h, corrector=corrector)
    heading.initialise(*circle(3.0, 0.5, 0.0), 0.0)
    for k in range(1, round(duration / h) + 1):
        state = heading.advance(h, *circle(3.0, 0.5, k * h))
    return state.thetabar


@pytest.mark.parametrize("params", ["eq29", "eq30"])
def test_heading_corrector_turns_the_vessels_order_h_bias_into_order_h_squared(params):
    # docs/design.md#heading-corrector: holding pbar'' over a period biases the stiff first-order ODE by
    # O(h); interpolating it linearly leaves O(h^2). Reference: h = 2.5e-4 with the corrector.
    vessel = make_vehicle("vessel_diagonal", params)
    reference = _circle_thetabar(vessel, 2.5e-4, True)
    held = [abs(_circle_thetabar(vessel, h, False) - reference) for h in (0.02, 0.01)]
    corrected = [abs(_circle_thetabar(vessel, h, True) - reference) for h in (0.02, 0.01)]
    assert 1.8 < held[0] / held[1] < 2.4
    assert 3.5 < corrected[0] / corrected[1] < 4.6
    assert corrected[1] < held[1] / 20.0


def test_heading_corrector_holds_on_the_first_period_and_when_told_the_inputs_jumped():
    vessel = make_vehicle("vessel_diagonal", "eq29")
    runs = [FeasibleHeading(vessel, 1e-3, 0.01, corrector=corrector) for corrector in (False, True)]
    for heading in runs:
        heading.initialise(*circle(3.0, 0.5, 0.0), 0.0)
    first = [heading.advance(0.01, *circle(3.0, 0.5, 0.01)).thetabar for heading in runs]
    assert first[0] == first[1]
    jumped = ((0.0, 1.5), (-0.5, 0.3))
    assert runs[0].advance(0.01, *jumped).thetabar == runs[1].advance(0.01, *jumped, continuous=False).thetabar
    # From then on the corrector interpolates: a change of pbar'' now makes a difference.
    later = ((0.0, 1.5), (-0.9, 0.1))
    assert runs[0].advance(0.01, *later).thetabar != runs[1].advance(0.01, *later).thetabar


def test_clamp_returns_what_max_of_min_returns():
    # The written-out comparisons must pick the very same object, NaN and signed zeros included.
    for bound in (0.0, 1.0, 10.0, math.inf):
        for value in (-math.inf, -11.0, -10.0, -0.5, -0.0, 0.0, 0.5, 10.0, 11.0, math.inf, math.nan):
            expected = max(-bound, min(bound, value))
            got = _clamp(value, bound)
            assert (math.isnan(got) and math.isnan(expected)) or (
                got == expected and math.copysign(1.0, got) == math.copysign(1.0, expected))
