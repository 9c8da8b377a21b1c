"""Feedback transformation, Eqs. (12)-(13): by hand, and the error-dynamics identity (14).

The identity test validates (6), (8), (12), (13) and (15) together: a vehicle of each parameter
set, driven through (12)-(13) by arbitrary u1(t), u2(t) and integrated with model (1) under a
disturbance, must produce a z(t) whose derivative is (14):
z1' = omega z2 + u1 + delta_x, z2' = -omega z1 + Psi + delta_y, z3' = u2 + delta_omega.
"""
from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from hetform_agent.error_transform import error_z, psi
from hetform_agent.feasible_heading import (
    HeadingState,
    body_components,
    initial_thetabar,
    omegabar_first_order,
    omegabar_nonholonomic,
    omegabar_rate_second_order,
)
from hetform_agent.feedback_transformation import tau1_surge, tau2_yaw
from hetform_agent.motion import Motion, NeighborSample, RelativePose
from hetform_agent.neighbors import FusionTerm, fuse
from hetform_agent.offsets import Offset
from hetform_agent.vehicles import make_vehicle

SETS = [("vessel_diagonal", "eq29"), ("vessel_diagonal", "eq30"), ("diff_drive", "eq31"),
        ("pvtol", "pvtol_example2"), ("vessel_coupled", "cybership2")]
LAMBDA = -1.0


def test_tau1_and_tau2_by_hand_with_aligned_headings():
    # Delta = 0: tau1 = -f_x + omega v_y + (vbar_x' - omegabar vbar_y) + lambda (v_x - vbar_x) + u1
    #                 = -0.5 + 0.3*0.2 + (0.05 - 0.1*0.1) - (1.0 - 0.8) + 0.25 = -0.35
    # tau2 = (-f_omega + omegabar' + lambda (omega - omegabar) + u2)/a_omega = (0.2 + 0.7 - 0.2 - 0.1)/2 = 0.3
    heading = HeadingState(0.0, 0.1, 0.7, 0.8, 0.1, 0.05, -0.2)
    assert tau1_surge(0.5, 1.0, 0.2, 0.3, 0.0, heading, LAMBDA, 0.25) == pytest.approx(-0.35)
    assert tau2_yaw(-0.2, 2.0, 0.3, heading, LAMBDA, -0.1) == pytest.approx(0.3)


def test_tau1_by_hand_with_a_quarter_turn():
    # Delta = 90 deg: tau1 = -f_x + omega v_y + (vbar_y' + omegabar vbar_x) + lambda (v_x - vbar_y) + u1
    #                 = 0 + 0.06 + (-0.2 + 0.08) - (1.0 - 0.1) + 0 = -0.96
    heading = HeadingState(-0.5 * math.pi, 0.1, 0.0, 0.8, 0.1, 0.05, -0.2)
    assert tau1_surge(0.0, 1.0, 0.2, 0.3, 0.0, heading, LAMBDA, 0.0) == pytest.approx(-0.96)


# Two neighbors moving along smooth known trajectories (world position and its derivatives).
def _neighbor_1(t):
    return ((1.0 + 1.2 * t + 0.3 * math.sin(0.8 * t), -2.0 + 0.4 * t + 0.2 * math.cos(1.1 * t)),
            (1.2 + 0.24 * math.cos(0.8 * t), 0.4 - 0.22 * math.sin(1.1 * t)),
            (-0.192 * math.sin(0.8 * t), -0.242 * math.cos(1.1 * t)),
            0.3 + 0.2 * t, 0.2)


def _neighbor_2(t):
    return ((-1.0 + 1.0 * t, 1.0 + 0.5 * math.sin(0.6 * t)),
            (1.0, 0.3 * math.cos(0.6 * t)),
            (0.0, -0.18 * math.sin(0.6 * t)),
            -0.4 * t, -0.4)


NEIGHBORS = {1: (0.4, _neighbor_1, Offset.from_strings("0.5*cos(0.5*t) - 1", "0.5*sin(0.5*t)")),
              2: (0.6, _neighbor_2, Offset.constant(-0.5, 1.0))}


def _disturbance(t):
    return (0.25 * math.sin(t) + 0.5 * math.sin(20.0 * t), 0.1 * math.cos(3.0 * t),
            0.4 * math.sin(t) + 0.5 * math.sin(10.0 * t))


def _samples(t, x, y, theta):
    """Neighbor samples as agent i at (x, y, theta) measures them: Eq. (6)'s inputs."""
    c, s = math.cos(theta), math.sin(theta)
    terms = []
    for j, (weight, trajectory, offset) in NEIGHBORS.items():
        (px, py), (vx, vy), (ax, ay), heading, omega = trajectory(t)
        cj, sj = math.cos(heading), math.sin(heading)
        v_x, v_y = cj * vx + sj * vy, -sj * vx + cj * vy
        a_x, a_y = cj * ax + sj * ay, -sj * ax + cj * ay
        sample = NeighborSample(j, RelativePose(c * (px - x) + s * (py - y), -s * (px - x) + c * (py - y),
                                                heading - theta),
                                Motion(t, heading, v_x, v_y, omega, a_x + omega * v_y, a_y - omega * v_x, 0.0))
        terms.append(FusionTerm(weight, sample, *offset.evaluate(t)))
    return terms


def _pbar_derivatives(t):
    """pbar' and pbar'' straight from the trajectories, independent of agent i."""
    vx = vy = ax = ay = 0.0
    for weight, trajectory, offset in NEIGHBORS.values():
        _, v, a, _, _ = trajectory(t)
        _, d_dot, d_ddot = offset.evaluate(t)
        vx += weight * (v[0] + d_dot[0])
        vy += weight * (v[1] + d_dot[1])
        ax += weight * (a[0] + d_ddot[0])
        ay += weight * (a[1] + d_ddot[1])
    return (vx, vy), (ax, ay)


def _heading_state(vehicle, t, thetabar, omegabar_state, pbar_dot, pbar_ddot):
    """The exact feasible trajectory at t: omegabar and omegabar' consistent with thetabar(t)."""
    lever = vehicle.nonholonomic_lever
    vbar_x, vbar_y = body_components(thetabar, *pbar_dot)
    a_x_b, a_y_b = body_components(thetabar, *pbar_ddot)
    if lever is not None:
        omegabar = omegabar_nonholonomic(lever, thetabar, pbar_dot)
        omegabar_dot = (a_y_b - omegabar * vbar_x) / lever
    elif vehicle.a_y == 0.0:
        omegabar = omegabar_first_order(vehicle, thetabar, pbar_dot, pbar_ddot)
        # omegabar is algebraic in pbar'': its derivative needs the jerk; an O(eps^2) central
        # difference along thetabar(t +- eps) = thetabar +- eps omegabar + O(eps^2, same sign).
        eps = 1e-5
        plus = omegabar_first_order(vehicle, thetabar + eps * omegabar, *_pbar_derivatives(t + eps))
        minus = omegabar_first_order(vehicle, thetabar - eps * omegabar, *_pbar_derivatives(t - eps))
        omegabar_dot = (plus - minus) / (2 * eps)
    else:
        omegabar = omegabar_state
        omegabar_dot = omegabar_rate_second_order(vehicle, thetabar, omegabar, pbar_dot, pbar_ddot)
    return HeadingState(thetabar, omegabar, omegabar_dot, vbar_x, vbar_y,
                        a_x_b + omegabar * vbar_y, a_y_b - omegabar * vbar_x)


def _closed_loop(vehicle, t, X):
    """Derivative of [own state, thetabar, omegabar] and (z, right-hand side of (14)) at t."""
    x, y, theta, v_x, v_y, omega, thetabar, omegabar_state = X
    fusion = fuse(theta, _samples(t, x, y, theta))
    heading = _heading_state(vehicle, t, thetabar, omegabar_state, fusion.pbar_dot, fusion.pbar_ddot)
    z1, z2, z3 = error_z(v_x, v_y, omega, theta, fusion.e_b, heading, LAMBDA)
    u1, u2 = 0.5 * math.sin(1.3 * t), -0.3 * math.cos(0.7 * t)
    f_x, f_y, f_omega = vehicle.generic_terms(v_x, v_y, omega, theta)
    tau2 = tau2_yaw(f_omega, vehicle.a_omega, omega, heading, LAMBDA, u2)
    tau1 = tau1_surge(f_x, v_x, v_y, omega, theta, heading, LAMBDA, u1)
    psi_value = psi(v_x, v_y, omega, theta, f_y + vehicle.a_y * tau2, heading, LAMBDA)
    disturbance = _disturbance(t)
    d_x, d_y, d_omega = vehicle.effective_disturbance(disturbance)
    derivative = vehicle.form1_derivative(X[:6], tau1, tau2, disturbance)
    rhs = (omega * z2 + u1 + d_x, -omega * z1 + psi_value + d_y, u2 + d_omega)
    return (*derivative, heading.omegabar, heading.omegabar_dot), (z1, z2, z3), rhs, fusion


def _initial_state(vehicle):
    pbar_dot, pbar_ddot = _pbar_derivatives(0.0)
    thetabar0 = initial_thetabar(pbar_dot, pbar_ddot, 0.0)
    if vehicle.a_y != 0.0 and vehicle.nonholonomic_lever is None:
        # Second order: start at the root of omegabar'(thetabar, omegabar = 0) nearest the velocity
        # direction (for the PVTOL: thrust along the needed acceleration), so that the unstable
        # heading dynamics stay mild over the test.
        rate = lambda th: omegabar_rate_second_order(vehicle, th, 0.0, pbar_dot, pbar_ddot)
        grid = [thetabar0 + math.pi * (k / 360 - 1) for k in range(721)]
        brackets = [(a, b) for a, b in zip(grid, grid[1:]) if rate(a) * rate(b) <= 0.0]
        a, b = min(brackets, key=lambda ab: abs(ab[0] - thetabar0))
        thetabar0 = brentq(rate, a, b, xtol=1e-14)
    terms = _samples(0.0, 0.0, 0.0, 0.0)
    pbar = [0.0, 0.0]
    for term in terms:
        w = term.weight / sum(t.weight for t in terms)
        pbar[0] += w * (term.sample.pose.dx + term.d[0])
        pbar[1] += w * (term.sample.pose.dy + term.d[1])
    omega0 = 0.1
    v_y0 = vehicle.nonholonomic_lever * omega0 if vehicle.nonholonomic_lever is not None else 0.05
    return (pbar[0] + 0.3, pbar[1] - 0.2, thetabar0 + 0.1, 1.0, v_y0, omega0, thetabar0, 0.0)


@pytest.mark.parametrize("kind,params", SETS)
def test_error_dynamics_identity_14(kind, params):
    vehicle = make_vehicle(kind, params)
    h, steps = 1e-3, 400
    X = _initial_state(vehicle)
    zs, rhss = [], []
    for k in range(steps + 1):
        t = k * h
        k1, z, rhs, fusion = _closed_loop(vehicle, t, X)
        zs.append(z)
        rhss.append(rhs)
        if k == 0:
            assert fusion.pbar_dot == pytest.approx(_pbar_derivatives(0.0)[0], abs=1e-12)
            assert fusion.pbar_ddot == pytest.approx(_pbar_derivatives(0.0)[1], abs=1e-12)
        stage = lambda Y, kk, a: tuple(yi + a * ki for yi, ki in zip(Y, kk))
        k2 = _closed_loop(vehicle, t + h / 2, stage(X, k1, h / 2))[0]
        k3 = _closed_loop(vehicle, t + h / 2, stage(X, k2, h / 2))[0]
        k4 = _closed_loop(vehicle, t + h, stage(X, k3, h))[0]
        X = tuple(xi + h / 6 * (a + 2 * b + 2 * c + d) for xi, a, b, c, d in zip(X, k1, k2, k3, k4))
    for axis in range(3):
        # The central difference of z errs by h^2/6 |z'''| = h^2/6 |rhs''|; rhs'' from second differences.
        rhs_dd = max(abs(rhss[k + 1][axis] - 2 * rhss[k][axis] + rhss[k - 1][axis]) / h ** 2
                     for k in range(1, steps))
        tolerance = 2.0 * h ** 2 / 6.0 * rhs_dd + 1e-7
        scale = max(abs(r[axis]) for r in rhss)
        assert tolerance < 1e-2 * scale, "the check would be vacuous"
        worst = max(abs((zs[k + 1][axis] - zs[k - 1][axis]) / (2 * h) - rhss[k][axis]) for k in range(1, steps))
        assert worst < tolerance, f"z{axis + 1}' departs from (14) by {worst:.3g} (tolerance {tolerance:.3g})"
