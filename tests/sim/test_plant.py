"""RK4 plant integration against scipy's solve_ivp, for every vehicle kind."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hetform_agent.vehicles import PARAMETER_SETS, make_vehicle
from hetform_sim.plant import MAX_SUBSTEP_S, integrate, rk4_step, substep_count

ACTUATORS = {"eq29": (2.0, 0.1), "eq30": (3.0, -0.2), "eq31": (0.02, 0.005), "cybership2": (5.0, 0.3),
             "pvtol_example2": (10.5, 0.02)}
START = {"eq31": (0.0, 0.0, 0.0, 0.5, 0.08 * 0.4, 0.4)}


def paper_disturbance(t):
    """Sec. 6: delta_x = 0.25 sin t + 0.5 sin 20t, delta_y = 0, delta_omega = 0.4 sin t + 0.5 sin 10t."""
    return (0.25 * math.sin(t) + 0.5 * math.sin(20 * t), 0.0, 0.4 * math.sin(t) + 0.5 * math.sin(10 * t))


def _reference(vehicle, state, actuators, duration):
    solution = solve_ivp(lambda t, x: vehicle.plant_derivative(x, actuators, paper_disturbance(t)),
                         (0.0, duration), state, method="DOP853", rtol=1e-10, atol=1e-12)
    return solution.y[:, -1]


def _rk4(vehicle, state, actuators, duration, h):
    for k in range(round(duration / h)):
        state = rk4_step(vehicle, state, actuators, k * h, h, paper_disturbance)
    return np.array(state)


@pytest.mark.parametrize("name", sorted(PARAMETER_SETS))
def test_rk4_matches_solve_ivp_with_fourth_order_error(name):
    kind, _ = PARAMETER_SETS[name]
    vehicle = make_vehicle(kind, name)
    state = START.get(name, (0.0, 0.0, 0.3, 0.6, 0.1, 0.4))
    duration = 1.0
    reference = _reference(vehicle, state, ACTUATORS[name], duration)
    coarse = np.max(np.abs(_rk4(vehicle, state, ACTUATORS[name], duration, 0.02) - reference))
    fine = np.max(np.abs(_rk4(vehicle, state, ACTUATORS[name], duration, 0.01) - reference))
    assert fine < 1e-5
    assert 13.0 < coarse / fine < 19.0  # 2^4 = 16 for a fourth-order method


def test_substep_count():
    assert substep_count(0.01, 1e-3) == 10
    assert substep_count(0.02, 1e-3) == 20
    assert substep_count(0.01, 3e-3) == 4
    assert substep_count(1e-4, 1e-3) == 1


def test_integrate_is_equal_substeps_with_held_input():
    vehicle = make_vehicle("vessel_diagonal", "eq30")
    state = (1.0, 2.0, 0.5, 0.7, -0.2, 0.3)
    expected = state
    for k in range(4):
        expected = rk4_step(vehicle, expected, (1.0, 0.5), 2.0 + k * 0.0025, 0.0025, paper_disturbance)
    result = integrate(vehicle, state, (1.0, 0.5), 2.0, 0.01, paper_disturbance, max_substep_s=0.003)
    np.testing.assert_allclose(result, expected, rtol=1e-14, atol=1e-14)


def test_integrate_over_a_control_period_is_accurate():
    vehicle = make_vehicle("diff_drive", "eq31")
    state = (0.0, 0.0, 0.0, 0.5, 0.0, 0.0)
    reference = _reference(vehicle, state, (0.01, 0.02), 0.01)
    fine = integrate(vehicle, state, (0.01, 0.02), 0.0, 0.01, paper_disturbance, max_substep_s=1e-3)
    np.testing.assert_allclose(fine, reference, atol=1e-12)
    one_step = integrate(vehicle, state, (0.01, 0.02), 0.0, 0.01, paper_disturbance)  # the default: 10 ms
    np.testing.assert_allclose(one_step, reference, atol=1e-10)


@pytest.mark.parametrize("name", sorted(PARAMETER_SETS))
def test_default_substep_is_far_from_rk4s_stability_bound(name):
    """MAX_SUBSTEP_S's claim: h |lambda| <= 0.16 for every shipped plant at speeds up to 3 m/s."""
    kind, _ = PARAMETER_SETS[name]
    vehicle = make_vehicle(kind, name)
    rng = np.random.default_rng(7)
    fastest = 0.0
    for _ in range(100):
        state = np.array([0.0, 0.0, rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-2, 2)])
        actuators = tuple(rng.uniform(-5, 5, size=2))
        f0 = np.array(vehicle.plant_derivative(tuple(state), actuators, (0.0, 0.0, 0.0)))
        jacobian = np.empty((6, 6))
        for j in range(6):
            moved = state.copy()
            moved[j] += 1e-6
            jacobian[:, j] = (np.array(vehicle.plant_derivative(tuple(moved), actuators, (0.0, 0.0, 0.0))) - f0) / 1e-6
        fastest = max(fastest, float(np.max(np.abs(np.linalg.eigvals(jacobian)))))
    assert fastest * MAX_SUBSTEP_S <= 0.17
    assert substep_count(0.01, MAX_SUBSTEP_S) == 1
