"""HOLD's rest manoeuvre (rest.py): v_x and omega driven to zero actively, within the actuator limits."""
from __future__ import annotations

import math

import pytest

from hetform_agent.controller import ControllerConfig, FormationController, Mode
from hetform_agent.motion import Motion
from hetform_agent.offsets import Offset
from hetform_agent.rest import rest_inputs
from hetform_agent.vehicles import make_vehicle
from hetform_sim.plant import integrate

H = 0.01
NO_DISTURBANCE = (lambda t: (0.0, 0.0, 0.0))


def _hold(kind: str, params: str, state, limits=None, seconds: float = 10.0, zero: bool = False):
    """Closed loop of the plant under HOLD (or zero input); returns the final state and the largest |input|."""
    vehicle = make_vehicle(kind, params)
    lo, hi = limits if limits else ((-math.inf,) * 2, (math.inf,) * 2)
    largest = 0.0
    for k in range(round(seconds / H)):
        x, y, theta, v_x, v_y, omega = state
        if zero:
            actuators = (0.0, 0.0)
        else:
            tau1, tau2 = rest_inputs(vehicle, v_x, v_y, omega, theta, 3.0, 3.0, 0.05)
            u = vehicle.to_physical(tau1, tau2)
            actuators = tuple(min(max(a, low), high) for a, low, high in zip(u, lo, hi))
        largest = max(largest, *map(abs, actuators))
        state = integrate(vehicle, state, actuators, k * H, H, NO_DISTURBANCE)
    return state, largest


@pytest.mark.parametrize("kind, params", [("vessel_diagonal", "eq29"), ("vessel_diagonal", "eq30"),
                                          ("diff_drive", "eq31")])
def test_hold_brings_the_vehicle_to_rest(kind, params):
    lever = make_vehicle(kind, params).nonholonomic_lever or 0.0  # the robot's v_y = d omega
    state, _ = _hold(kind, params, (0.0, 0.0, 0.3, 1.5, lever * 0.8, 0.8))
    assert abs(state[3]) < 1e-3 and abs(state[5]) < 1e-3 and abs(state[4]) < 1e-2


def test_hold_within_tight_actuator_limits_still_stops():
    limits = ((-0.05, -0.05), (0.05, 0.05))
    lever = make_vehicle("diff_drive", "eq31").nonholonomic_lever
    state, largest = _hold("diff_drive", "eq31", (0.0, 0.0, 0.0, 1.0, lever * 0.5, 0.5), limits, seconds=20.0)
    assert largest == 0.05  # the limit was the binding constraint
    assert abs(state[3]) < 1e-3 and abs(state[5]) < 1e-3


def test_zero_input_is_no_stop_for_the_frictionless_robot():
    state, _ = _hold("diff_drive", "eq31", (0.0, 0.0, 0.0, 1.0, 0.0, 0.0), zero=True)
    assert state[3] == pytest.approx(1.0) and state[0] == pytest.approx(10.0)  # coasting at 1 m/s


def test_the_controller_uses_the_rest_manoeuvre_when_no_neighbor_is_left():
    vehicle = make_vehicle("vessel_diagonal", "eq29")
    config = ControllerConfig({1: (1.0, Offset.constant(0.0, 0.0))}, k1=3.0, k2=3.0, phi=0.05,
                              actuator_min=(-1.0, -0.2), actuator_max=(1.0, 0.2))
    own = Motion(0.0, 0.3, 0.6, 0.1, -0.4)
    out = FormationController(vehicle, config).step(own, {})
    tau1, tau2 = rest_inputs(vehicle, own.v_x, own.v_y, own.omega, own.heading, 3.0, 3.0, 0.05)
    u = vehicle.to_physical(tau1, tau2)
    assert out.mode is Mode.HOLD
    assert out.actuators == (min(max(u[0], -1.0), 1.0), min(max(u[1], -0.2), 0.2))
