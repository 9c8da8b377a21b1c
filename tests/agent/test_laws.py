"""Sliding-mode laws of Sec. 4 (Eqs. (21), (22), (25), Remark 3) and the surge authority of (25)."""
from __future__ import annotations

import math

import pytest

from hetform_agent.error_transform import error_z, psi
from hetform_agent.feasible_heading import HeadingState
from hetform_agent.feedback_transformation import tau2_yaw
from hetform_agent.laws import sat, sliding_variable, u1_remark3, u1_sliding, u2_angular
from hetform_agent.vehicles import make_vehicle


def test_sat_is_tanh_of_x_over_phi():
    assert sat(0.05, 0.05) == pytest.approx(math.tanh(1.0))
    assert sat(-0.02, 0.01) == pytest.approx(-math.tanh(2.0))
    assert sat(0.0, 0.1) == 0.0
    assert sat(1e3, 0.01) == 1.0


def test_u2_and_remark3_are_gain_times_minus_sat():
    assert u2_angular(0.03, 3.0, 0.05) == pytest.approx(-3.0 * math.tanh(0.6))
    assert u1_remark3(-0.1, 5.0, 0.05) == pytest.approx(5.0 * math.tanh(2.0))


def test_sliding_variable_by_hand():
    # s = -omega z1 + Psi + c z2 = -0.5 * 2 + 0.3 + 3 * (-0.1)
    assert sliding_variable(2.0, -0.1, 0.5, 0.3, 3.0) == pytest.approx(-1.0)


@pytest.mark.parametrize("omega", [0.7, -1.3, 0.05])
def test_law_25_makes_s_obey_the_reaching_law(omega):
    # Along the nominal (14): s' = (ds/dz1)(omega z2 + u1) + ds/dt + c(-omega z1 + Psi), ds/dz1 = -omega;
    # law (25) turns this into s' = -k1 sat(s).
    z1, z2, psi_value, ds_dt, k1, c, phi = 0.4, -0.25, 0.6, -0.9, 3.0, 2.0, 0.05
    s = sliding_variable(z1, z2, omega, psi_value, c)
    u1 = u1_sliding(z1, z2, omega, psi_value, s, ds_dt, k1, c, phi)
    s_dot = -omega * (omega * z2 + u1) + ds_dt + c * (-omega * z1 + psi_value)
    assert s_dot == pytest.approx(-k1 * sat(s, phi), abs=1e-12)


def _s_of_v_x(vehicle, v_x, v_y, omega, theta=0.4, lam=-1.0, c=3.0):
    """s of Eq. (22) at a fixed feasible trajectory and pose, as a function of the own v_x,
    with tau2 from (13) (u2 from (21)) inside the nominal vdot_y of Psi (15)."""
    heading = HeadingState(thetabar=0.3, omegabar=0.25, omegabar_dot=0.1, vbar_x=1.1, vbar_y=-0.05,
                           vbar_x_dot=0.02, vbar_y_dot=-0.3)
    e_b = (0.2, -0.4)
    z1, z2, z3 = error_z(v_x, v_y, omega, theta, e_b, heading, lam)
    f_x, f_y, f_omega = vehicle.generic_terms(v_x, v_y, omega, theta)
    tau2 = tau2_yaw(f_omega, vehicle.a_omega, omega, heading, lam, u2_angular(z3, 3.0, 0.05))
    psi_value = psi(v_x, v_y, omega, theta, f_y + vehicle.a_y * tau2, heading, lam)
    return sliding_variable(z1, z2, omega, psi_value, c)


def _ds_dv_x(vehicle, v_x, v_y, omega, eps=1e-6):
    return (_s_of_v_x(vehicle, v_x + eps, v_y, omega) - _s_of_v_x(vehicle, v_x - eps, v_y, omega)) / (2 * eps)


@pytest.mark.parametrize("omega", [0.8, -0.4])
def test_robot_s_does_not_depend_on_v_x(omega):
    """docs/design.md#law-25: why 'remark3' is the default.

    ds/dv_x = -omega (from -omega z1) + omega (Psi's omega v_x) + dfy/dv_x - (a_y/a_omega) df_omega/dv_x;
    for the robot f_y = d f_omega and a_y = d, a_omega = 1, so the last two cancel: u1, which acts
    on v_x, has no authority over s, whereas (25) assumes the gain ds/dz1 = -omega.
    """
    robot = make_vehicle("diff_drive", "eq31")
    assert _ds_dv_x(robot, 1.2, robot.d * omega, omega) == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("params", ["eq29", "eq30"])
def test_diagonal_vessel_gain_of_v_x_on_s_is_minus_eta_omega(params):
    # a_y = 0: ds/dv_x = dfy/dv_x = -eta omega (Assumption 1), not the -omega that (25) assumes.
    vessel = make_vehicle("vessel_diagonal", params)
    omega = 0.6
    assert _ds_dv_x(vessel, 1.2, -0.1, omega) == pytest.approx(-vessel.eta * omega, rel=1e-6)


def test_pvtol_gain_of_v_x_on_s_is_the_one_25_assumes():
    # f_omega = 0 and dfy/dv_x = -omega: ds/dv_x = -omega = ds/dz1 (eta = 1).
    pvtol = make_vehicle("pvtol", "pvtol_example2")
    assert _ds_dv_x(pvtol, 1.2, -0.1, 0.6) == pytest.approx(-0.6, rel=1e-6)


def test_coupled_vessel_gain_follows_the_general_formula():
    # ds/dv_x = dfy/dv_x - (a_y/a_omega) df_omega/dv_x with the partials of the model's own f_y, f_omega.
    ship = make_vehicle("vessel_coupled", "cybership2")
    v_x, v_y, omega, theta, eps = 1.2, -0.1, 0.6, 0.4, 1e-6
    plus = ship.generic_terms(v_x + eps, v_y, omega, theta)
    minus = ship.generic_terms(v_x - eps, v_y, omega, theta)
    dfy, dfomega = (plus[1] - minus[1]) / (2 * eps), (plus[2] - minus[2]) / (2 * eps)
    expected = dfy - ship.a_y / ship.a_omega * dfomega
    assert _ds_dv_x(ship, v_x, v_y, omega) == pytest.approx(expected, rel=1e-6)
    assert expected / -omega != pytest.approx(1.0, rel=1e-3)
