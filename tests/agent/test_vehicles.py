"""The vehicle registry and what every kind shares: plant vs form (1), input maps, Assumption 1."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hetform_agent.vehicles import (PARAMETER_SETS, VEHICLE_KINDS, DiffDrive, Pvtol, VehicleParameterError,
                                    VesselCoupled, VesselDiagonal, make_vehicle)

SETS = sorted(PARAMETER_SETS)
PAPER_SETS = ["eq29", "eq30", "eq31", "pvtol_example2"]  # Assumption 1 holds for these (Sec. 5)


def _vehicle(name):
    kind, _ = PARAMETER_SETS[name]
    return make_vehicle(kind, name)


def _random_states(n, seed=1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        state = rng.uniform(-3.0, 3.0, 6)
        state[2] = rng.uniform(-math.pi, math.pi)
        yield tuple(float(x) for x in state), tuple(float(x) for x in rng.uniform(-5.0, 5.0, 2)), \
            tuple(float(x) for x in rng.uniform(-1.0, 1.0, 3))


def test_registry_lists_every_kind():
    assert set(VEHICLE_KINDS) == {"vessel_diagonal", "vessel_coupled", "diff_drive", "pvtol"}
    assert VEHICLE_KINDS["vessel_diagonal"] is VesselDiagonal and VEHICLE_KINDS["vessel_coupled"] is VesselCoupled
    assert VEHICLE_KINDS["diff_drive"] is DiffDrive and VEHICLE_KINDS["pvtol"] is Pvtol
    assert {kind for kind, _ in PARAMETER_SETS.values()} == set(VEHICLE_KINDS)


def test_paper_values():
    assert PARAMETER_SETS["eq29"][1]["d22"] == 12.99
    assert PARAMETER_SETS["eq30"][1]["alpha22"] == 1.747
    assert PARAMETER_SETS["eq31"][1] == {"m": 3.0, "I": 0.025, "J": 6e-6, "a": 0.33, "d": 0.08, "r": 0.05}
    assert PARAMETER_SETS["pvtol_example2"][1] == {"m": 1.0, "I": 0.1, "eps": 0.2, "g": 9.81}


@pytest.mark.parametrize("name", SETS)
def test_plant_and_form1_agree(name):
    vehicle = _vehicle(name)
    for state, actuators, disturbance in _random_states(50):
        tau1, tau2 = vehicle.to_generic(*actuators)
        plant = vehicle.plant_derivative(state, actuators, disturbance)
        form1 = vehicle.form1_derivative(state, tau1, tau2, disturbance)
        assert len(plant) == 6
        np.testing.assert_allclose(plant, form1, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", SETS)
def test_input_maps_round_trip(name):
    vehicle = _vehicle(name)
    for _, (a, b), _ in _random_states(20, seed=2):
        np.testing.assert_allclose(vehicle.to_generic(*vehicle.to_physical(a, b)), (a, b), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(vehicle.to_physical(*vehicle.to_generic(a, b)), (a, b), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("name", PAPER_SETS)
def test_assumption1_by_finite_differences(name):
    vehicle = _vehicle(name)
    h = 1e-6
    for (_, _, theta, v_x, v_y, omega), _, _ in _random_states(100, seed=3):
        def f_y(vx, vy):
            return vehicle.generic_terms(vx, vy, omega, theta)[1]
        dfy_dvx = (f_y(v_x + h, v_y) - f_y(v_x - h, v_y)) / (2 * h)
        dfy_dvy = (f_y(v_x, v_y + h) - f_y(v_x, v_y - h)) / (2 * h)
        assert dfy_dvx == pytest.approx(-vehicle.eta * omega, abs=1e-7)
        assert dfy_dvy <= 1e-8
    assert vehicle.eta > 0
    findings = vehicle.check_assumptions()
    assert findings and all(f.level == "ok" for f in findings), findings


@pytest.mark.parametrize("name", SETS)
def test_parameters_round_trip(name):
    vehicle = _vehicle(name)
    assert vehicle.parameters() == PARAMETER_SETS[name][1]
    assert make_vehicle(vehicle.kind, vehicle.parameters()) == vehicle


def test_defaults_fill_optional_parameters():
    vessel = make_vehicle("vessel_diagonal", {"m11": 1, "m22": 2, "m33": 3, "d11": 1, "d22": 1, "d33": 1})
    assert (vessel.alpha11, vessel.alpha22, vessel.alpha33) == (1.0, 1.0, 1.0)
    assert isinstance(vessel.m11, float)
    assert make_vehicle("pvtol", {"m": 1, "I": 0.1, "eps": 0.2}).g == 9.81


def test_nonholonomic_lever_only_for_the_robot():
    assert _vehicle("eq31").nonholonomic_lever == 0.08
    assert all(_vehicle(n).nonholonomic_lever is None for n in ("eq29", "cybership2", "pvtol_example2"))


def test_actuator_names():
    assert _vehicle("eq29").actuator_names == ("F", "T")
    assert _vehicle("eq31").actuator_names == ("tau_L", "tau_R")
    assert _vehicle("pvtol_example2").actuator_names == ("F", "T")


def test_unknown_kind_lists_the_known_ones():
    with pytest.raises(VehicleParameterError,
                       match=r"^unknown vehicle kind 'boat'; known kinds: diff_drive, pvtol, vessel_coupled, "
                             r"vessel_diagonal$"):
        make_vehicle("boat", {})


def test_unknown_and_mismatched_parameter_sets():
    with pytest.raises(VehicleParameterError, match=r"^unknown parameter set 'eq99'; known sets: cybership2, eq29"):
        make_vehicle("vessel_diagonal", "eq99")
    with pytest.raises(VehicleParameterError, match=r"^parameter set 'eq31' is for diff_drive, not vessel_diagonal$"):
        make_vehicle("vessel_diagonal", "eq31")


def test_unknown_and_missing_parameter_names():
    params = dict(PARAMETER_SETS["eq31"][1])
    with pytest.raises(VehicleParameterError,
                       match=r"^diff_drive: unknown parameter\(s\) mass; expected m, I, J, a, d, r$"):
        make_vehicle("diff_drive", {**params, "mass": 3.0})
    del params["r"], params["J"]
    with pytest.raises(VehicleParameterError, match=r"^diff_drive: missing parameter\(s\) J, r$"):
        make_vehicle("diff_drive", params)


@pytest.mark.parametrize("kind, name, value, message", [
    ("diff_drive", "r", 0.0, "diff_drive: r must be positive, got 0.0"),
    ("diff_drive", "m", -3.0, "diff_drive: m must be positive, got -3.0"),
    ("diff_drive", "J", -1e-6, "diff_drive: J must be non-negative, got -1e-06"),
    ("vessel_diagonal", "m33", 0.0, "vessel_diagonal: m33 must be positive, got 0.0"),
    ("vessel_diagonal", "d22", -1.0, "vessel_diagonal: d22 must be non-negative, got -1.0"),
    ("vessel_diagonal", "alpha11", 0.0, "vessel_diagonal: alpha11 must be positive, got 0.0"),
    ("vessel_coupled", "m23", -0.1, "vessel_coupled: m23 must be non-negative, got -0.1"),
    ("pvtol", "I", -0.1, "pvtol: I must be positive, got -0.1"),
    ("pvtol", "eps", math.nan, "pvtol: eps must be finite, got nan"),
    ("vessel_diagonal", "m11", math.inf, "vessel_diagonal: m11 must be finite, got inf"),
    ("pvtol", "m", "1.0", "pvtol: m must be a number, got '1.0'"),
    ("pvtol", "m", True, "pvtol: m must be a number, got True"),
])
def test_impossible_values(kind, name, value, message):
    set_name = {"diff_drive": "eq31", "vessel_diagonal": "eq29", "vessel_coupled": "cybership2",
                "pvtol": "pvtol_example2"}[kind]
    params = {**PARAMETER_SETS[set_name][1], name: value}
    with pytest.raises(VehicleParameterError, match="^" + message.replace("(", r"\(").replace(")", r"\)") + "$"):
        make_vehicle(kind, params)


def test_models_are_immutable():
    vessel = _vehicle("eq29")
    with pytest.raises(AttributeError):
        vessel.m11 = 2.0
