"""Wheeled robot, Sec. 5.1 reconstruction (docs/design.md#robot) against hand-computed values."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hetform_agent.vehicles import make_vehicle

ROBOT = make_vehicle("diff_drive", "eq31")
M_TILDE = 3.0 + 2 * 6e-6 / 0.05 ** 2
I_TILDE = 0.025 + 3.0 * 0.08 ** 2 + 0.33 ** 2 * 6e-6 / 0.05 ** 2


def test_reduced_inertias_and_eta():
    assert ROBOT.m_tilde == pytest.approx(M_TILDE)
    assert ROBOT.i_tilde == pytest.approx(I_TILDE)
    assert ROBOT.eta == pytest.approx(3.0 * 0.08 ** 2 / I_TILDE)
    assert round(ROBOT.eta, 3) == 0.432
    assert (ROBOT.a_y, ROBOT.a_omega) == (0.08, 1.0)


def test_generic_terms_by_hand():
    f_x, f_y, f_omega = ROBOT.generic_terms(1.5, 0.123, -2.0, 1.0)
    assert f_x == pytest.approx(3.0 * 0.08 / M_TILDE * 4.0)
    assert f_omega == pytest.approx(-3.0 * 0.08 / I_TILDE * -2.0 * 1.5)
    assert f_y == pytest.approx(0.08 * f_omega)


def test_wheel_torques_by_hand():
    tau_l, tau_r = ROBOT.to_physical(2.0, 1.0)
    assert tau_l + tau_r == pytest.approx(2.0 * M_TILDE * 0.05)
    assert tau_r - tau_l == pytest.approx(2.0 * I_TILDE * 0.05 / 0.33)
    assert ROBOT.to_generic(0.1, 0.1) == pytest.approx((0.2 / (M_TILDE * 0.05), 0.0))


def test_sway_disturbance_is_d_times_yaw_disturbance():
    assert ROBOT.effective_disturbance((0.5, 7.0, -2.0)) == pytest.approx((0.5, -0.16, -2.0))
    deriv = ROBOT.plant_derivative((0, 0, 0, 1.0, 0.08, 1.0), (0.01, 0.02), (0.5, 7.0, -2.0))
    assert deriv[4] == pytest.approx(0.08 * deriv[5])


def test_plant_keeps_the_nonholonomic_constraint():
    def rhs(t, state):
        torques = (0.02 * math.sin(3 * t), 0.03 * math.cos(2 * t))
        disturbance = (0.25 * math.sin(t) + 0.5 * math.sin(20 * t), 0.3, 0.4 * math.sin(t) + 0.5 * math.sin(10 * t))
        return ROBOT.plant_derivative(state, torques, disturbance)

    solution = solve_ivp(rhs, (0.0, 5.0), [1.0, 2.0, 0.3, 0.5, 0.08 * -0.7, -0.7], rtol=1e-10, atol=1e-12)
    v_y, omega = solution.y[4], solution.y[5]
    assert np.ptp(omega) > 0.5
    np.testing.assert_allclose(v_y, 0.08 * omega, atol=1e-12)


def test_model_findings():
    findings = ROBOT.check_assumptions()
    assert all(f.level == "ok" for f in findings)
    assert any("eta = 0.431836" in f.message for f in findings)
