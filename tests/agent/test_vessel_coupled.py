"""Coupled-mass surface vessel, Sec. 5.3 / Appendix, and an honest Assumption 1 report."""
from __future__ import annotations

import numpy as np
import pytest

from hetform_agent.vehicles import PARAMETER_SETS, VehicleParameterError, make_vehicle

SHIP = make_vehicle("vessel_coupled", "cybership2")
P = PARAMETER_SETS["cybership2"][1]
M = np.array([[P["m11"], 0, 0], [0, P["m22"], P["m23"]], [0, P["m23"], P["m33"]]])
D = np.array([[P["d11"], 0, 0], [0, P["d22"], P["d23"]], [0, P["d23"], P["d33"]]])


def _coriolis(v_x, v_y, omega):
    m11, m22, m23 = P["m11"], P["m22"], P["m23"]
    return np.array([-m22 * v_y * omega - m23 * omega ** 2, m11 * v_x * omega,
                     -(m11 - m22) * v_x * v_y + m23 * v_x * omega])


def test_plant_solves_the_appendix_force_balance():
    rng = np.random.default_rng(11)
    for _ in range(30):
        v = rng.uniform(-2.0, 2.0, 3)
        force, moment = rng.uniform(-10.0, 10.0, 2)
        deriv = SHIP.plant_derivative((0.0, 0.0, 0.2, *v), (force, moment), (0.0, 0.0, 0.0))
        lhs = M @ np.array(deriv[3:]) + _coriolis(*v) + D @ v
        np.testing.assert_allclose(lhs, [force, 0.0, moment], atol=1e-10)


def test_coefficients_of_sec_5_3():
    det = P["m22"] * P["m33"] - P["m23"] ** 2
    assert SHIP.a_omega == pytest.approx(P["m22"] * P["m33"] / det)
    assert SHIP.a_y == pytest.approx(-P["m23"] / P["m22"] * SHIP.a_omega)


def test_eta_is_the_true_omega_coefficient_and_the_vy_term_is_reported():
    h = 1e-6
    rng = np.random.default_rng(5)
    kappa = -SHIP.a_omega * P["m23"] * (P["m11"] - P["m22"]) / (P["m22"] * P["m33"])
    assert SHIP.sway_coupling == pytest.approx(kappa)
    for v_x, v_y, omega in rng.uniform(-3.0, 3.0, (50, 3)):
        dfy_dvx = (SHIP.generic_terms(v_x + h, v_y, omega, 0.0)[1]
                   - SHIP.generic_terms(v_x - h, v_y, omega, 0.0)[1]) / (2 * h)
        assert dfy_dvx == pytest.approx(-SHIP.eta * omega + kappa * v_y, abs=1e-7)
    paper_eta = SHIP.a_omega * (P["m11"] - P["m23"]) / P["m22"]
    assert abs(SHIP.eta - paper_eta) > 0.01
    findings = SHIP.check_assumptions()
    eq3 = [f for f in findings if f.message.startswith("Eq. (3) holds only at v_y = 0")]
    assert len(eq3) == 1 and eq3[0].level == "warning"
    assert f"{kappa:.4g} 1/m" in eq3[0].message and f"{paper_eta:.6g}" in eq3[0].message
    assert any(f.level == "warning" and f.message.startswith("Eq. (3) fails numerically") for f in findings)


def test_eq4_holds_only_below_a_forward_speed():
    limit = (P["m33"] * P["d22"] - P["m23"] * P["d23"]) / (P["m23"] * (P["m22"] - P["m11"]))
    h = 1e-6
    for v_x, sign in ((limit - 0.05, -1.0), (limit + 0.05, 1.0)):
        dfy_dvy = (SHIP.generic_terms(v_x, 0.3 + h, 0.5, 0.0)[1]
                   - SHIP.generic_terms(v_x, 0.3 - h, 0.5, 0.0)[1]) / (2 * h)
        assert np.sign(dfy_dvy) == sign
    eq4 = [f for f in SHIP.check_assumptions() if f.message.startswith("Eq. (4) holds only")]
    assert len(eq4) == 1 and eq4[0].level == "warning" and f"v_x <= {limit:.3g} m/s" in eq4[0].message


def test_sec_5_3_conditions():
    findings = SHIP.check_assumptions()
    assert [f.level for f in findings if f.message.startswith("Sec. 5.3")] == ["ok", "ok"]
    literature_d23 = make_vehicle("vessel_coupled", {**P, "d23": 7.25})
    bad = [f for f in literature_d23.check_assumptions() if f.message.startswith("Sec. 5.3: m23*d23")]
    assert bad[0].level == "error"


def test_uncoupled_ship_satisfies_assumption1():
    ship = make_vehicle("vessel_coupled", {**P, "m23": 0.0, "d23": 0.0})
    assert ship.eta == pytest.approx(P["m11"] / P["m22"])
    assert all(f.level == "ok" for f in ship.check_assumptions())


def test_mass_matrix_must_be_positive_definite():
    with pytest.raises(VehicleParameterError, match=r"^vessel_coupled: the mass matrix must be positive definite"):
        make_vehicle("vessel_coupled", {**P, "m23": 10.0})
