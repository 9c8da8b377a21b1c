"""PVTOL aircraft, Sec. 5.4 / Appendix: the body-frame plant matches the world-frame equations."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hetform_agent.vehicles import make_vehicle

PVTOL = make_vehicle("pvtol", "pvtol_example2")


def _world_acceleration_by_hand(theta, thrust, moment, m=1.0, eps=0.2, g=9.81):
    return (thrust / m * math.cos(theta) + eps * moment / m * math.sin(theta),
            thrust / m * math.sin(theta) - eps * moment / m * math.cos(theta) - g)


def test_body_plant_matches_the_world_frame_form():
    rng = np.random.default_rng(7)
    for _ in range(30):
        x, y, theta, v_x, v_y, omega = rng.uniform(-2.0, 2.0, 6)
        thrust, moment = rng.uniform(-15.0, 15.0, 2)
        deriv = PVTOL.plant_derivative((x, y, theta, v_x, v_y, omega), (thrust, moment), (0.0, 0.0, 0.0))
        c, s = math.cos(theta), math.sin(theta)
        assert deriv[0] == pytest.approx(c * v_x - s * v_y) and deriv[1] == pytest.approx(s * v_x + c * v_y)
        # p'' = d/dt (R(theta) v) = R(theta) (v' + omega x v)
        a_x = deriv[3] - omega * v_y
        a_y = deriv[4] + omega * v_x
        world = (c * a_x - s * a_y, s * a_x + c * a_y)
        assert world == pytest.approx(_world_acceleration_by_hand(theta, thrust, moment), abs=1e-12)
        assert deriv[5] == pytest.approx(moment / 0.1)


def test_hover_is_an_equilibrium():
    deriv = PVTOL.plant_derivative((0.0, 3.0, math.pi / 2, 0.0, 0.0, 0.0), (9.81, 0.0), (0.0, 0.0, 0.0))
    assert deriv == pytest.approx((0.0,) * 6, abs=1e-12)


def test_generic_coefficients():
    assert PVTOL.a_y == pytest.approx(-0.2 * 0.1 / 1.0)
    assert (PVTOL.a_omega, PVTOL.eta) == (1.0, 1.0)
    assert PVTOL.to_generic(2.0, 0.5) == pytest.approx((2.0, 5.0))
    assert PVTOL.generic_terms(1.0, 2.0, 3.0, 0.0) == pytest.approx((6.0, -3.0 - 9.81, 0.0))


def test_disturbances_add_to_body_derivatives():
    state = (0.0, 0.0, 0.4, 1.0, -1.0, 0.5)
    base = PVTOL.plant_derivative(state, (3.0, 0.2), (0.0, 0.0, 0.0))
    pushed = PVTOL.plant_derivative(state, (3.0, 0.2), (0.1, -0.2, 0.3))
    assert np.subtract(pushed, base) == pytest.approx((0.0, 0.0, 0.0, 0.1, -0.2, 0.3))
