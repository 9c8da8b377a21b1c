"""Error transformation, Eq. (8), and Psi, Eq. (15), against hand numbers and the world-frame definition."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hetform_agent.error_transform import error_z, psi, velocity_error
from hetform_agent.feasible_heading import HeadingState


def heading_state(thetabar=0.0, omegabar=0.1, vbar=(0.8, 0.1), vbar_dot=(0.05, -0.2), omegabar_dot=0.0):
    return HeadingState(thetabar, omegabar, omegabar_dot, vbar[0], vbar[1], vbar_dot[0], vbar_dot[1])


def test_z_by_hand_with_aligned_headings():
    # Delta = 0: z1 = (1 - 0.8) - (-1)(0.5) = 0.7, z2 = (0.2 - 0.1) - (-1)(-0.2) = -0.1, z3 = 0.3 - 0.1.
    z = error_z(1.0, 0.2, 0.3, 0.0, (0.5, -0.2), heading_state(), -1.0)
    assert z == pytest.approx((0.7, -0.1, 0.2))


def test_z_matches_the_world_frame_definition_8():
    rng = np.random.default_rng(7)
    for _ in range(20):
        theta, thetabar = rng.uniform(-math.pi, math.pi, 2)
        v = rng.normal(size=2)
        omega, omegabar, lam = rng.normal(), rng.normal(), -rng.uniform(0.5, 2.0)
        p_minus_pbar = rng.normal(size=2)
        pbar_dot = rng.normal(size=2)
        rot = lambda a: np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
        J = np.eye(3)
        J[:2, :2] = rot(theta)
        qdot = np.r_[rot(theta) @ v, omega]
        qbardot = np.r_[pbar_dot, omegabar]
        qtilde = np.r_[p_minus_pbar, math.remainder(theta - thetabar, math.tau)]
        expected = J.T @ ((qdot - qbardot) - lam * qtilde)
        vbar = rot(thetabar).T @ pbar_dot
        e_b = rot(theta).T @ p_minus_pbar
        state = heading_state(thetabar, omegabar, tuple(vbar))
        z = error_z(v[0], v[1], omega, theta, tuple(e_b), state, lam)
        assert z == pytest.approx(tuple(expected), abs=1e-12)


def test_z3_uses_the_wrapped_heading_error():
    state = heading_state(thetabar=-math.pi + 0.05, omegabar=0.0)
    z = error_z(0.0, 0.0, 0.0, math.pi - 0.05, (0.0, 0.0), state, -1.0)
    assert z[2] == pytest.approx(-0.1)


def test_velocity_error_by_hand():
    # Delta = 90 deg: R(thetabar - theta) vbar = R(-90)(1, 0) = (0, -1): ev = (v_x, v_y + 1).
    assert velocity_error(0.3, 0.2, 0.5 * math.pi, 1.0, 0.0) == pytest.approx((0.3, 1.2))


def test_psi_by_hand_with_aligned_headings():
    # Delta = 0: Psi = vdot_y + omega v_x - (vbar_y' + omegabar vbar_x) - lambda (v_y - vbar_y)
    #          = 0.4 + 0.3 * 1.0 - (-0.2 + 0.1 * 0.8) + (0.2 - 0.1) = 0.92
    value = psi(1.0, 0.2, 0.3, 0.0, 0.4, heading_state(), -1.0)
    assert value == pytest.approx(0.92)


def test_psi_by_hand_with_a_quarter_turn():
    # Delta = 90 deg: Psi = vdot_y + omega v_x + (vbar_x' - omegabar vbar_y) - lambda (v_y + vbar_x)
    #          = 0.4 + 0.3 + (0.05 - 0.01) + (0.2 + 0.8) = 1.74
    state = heading_state(thetabar=-0.5 * math.pi)
    assert psi(1.0, 0.2, 0.3, 0.0, 0.4, state, -1.0) == pytest.approx(1.74)
