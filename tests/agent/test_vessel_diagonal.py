"""Diagonal-mass surface vessel, Sec. 5.2 / Appendix, against hand-computed values."""
from __future__ import annotations

import pytest

from hetform_agent.vehicles import make_vehicle
from hetform_agent.vehicles.vessel_diagonal import power_damping


def test_power_damping_keeps_the_sign():
    assert power_damping(-4.0, 1.5) == pytest.approx(-8.0)
    assert power_damping(4.0, 0.5) == pytest.approx(2.0)
    assert power_damping(-0.3, 1.0) == -0.3
    assert power_damping(0.0, 1.747) == 0.0


def test_linear_vessel_by_hand():
    vessel = make_vehicle("vessel_diagonal", "eq29")
    v_x, v_y, omega = 1.0, -0.5, 2.0
    f_x, f_y, f_omega = vessel.generic_terms(v_x, v_y, omega, 0.3)
    assert f_x == pytest.approx((1.982 * -0.5 * 2.0 - 3.436 * 1.0) / 1.412)
    assert f_y == pytest.approx((-1.412 * 1.0 * 2.0 - 12.99 * -0.5) / 1.982)
    assert f_omega == pytest.approx(((1.412 - 1.982) * 1.0 * -0.5 - 0.864 * 2.0) / 0.354)
    assert vessel.eta == pytest.approx(1.412 / 1.982)
    assert (vessel.a_y, vessel.a_omega) == (0.0, 1.0)
    assert vessel.to_generic(1.412, 0.708) == pytest.approx((1.0, 2.0))


def test_nonlinear_damping_by_hand():
    vessel = make_vehicle("vessel_diagonal", "eq30")
    _, f_y, f_omega = vessel.generic_terms(0.0, -2.0, -1.5, 0.0)
    assert f_y == pytest.approx(14.138 * 2.0 ** 1.747 / 3.832)
    assert f_omega == pytest.approx(2.262 * 1.5 ** 1.592 / 0.926)


def test_plant_is_the_appendix_with_kinematics():
    vessel = make_vehicle("vessel_diagonal", "eq29")
    state = (5.0, -1.0, 0.5, 1.0, -0.5, 2.0)
    deriv = vessel.plant_derivative(state, (2.0, -1.0), (0.1, 0.2, 0.3))
    f_x, f_y, f_omega = vessel.generic_terms(1.0, -0.5, 2.0, 0.5)
    assert deriv[2] == 2.0
    assert deriv[3] == pytest.approx(f_x + 2.0 / 1.412 + 0.1)
    assert deriv[4] == pytest.approx(f_y + 0.2)
    assert deriv[5] == pytest.approx(f_omega - 1.0 / 0.354 + 0.3)
