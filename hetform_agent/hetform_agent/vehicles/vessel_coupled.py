"""Surface vessel with coupled mass and damping matrices, Sec. 5.3 and the Appendix.

The plant is the Appendix's M v' + C(v) + D v = [F, 0, T] with symmetric M and D. The
generic form is Sec. 5.3's, except that f_omega' carries the Appendix damping
-(d23 v_y + d33 omega)/m33 (the text's -d23 omega/m33 is a typo, docs/design.md#vessel-coupled).

Two of the paper's claims do not follow from its own f_y, and ``check_assumptions`` says so:

- Eq. (3): dfy/dv_x = -eta omega + kappa v_y with
  eta = a_omega (m11 m33 - m23^2)/(m22 m33) and kappa = -a_omega m23 (m11 - m22)/(m22 m33).
  The printed eta = a_omega (m11 - m23)/m22 is not even dimensionally consistent; ``eta``
  here is the true omega coefficient.
- Eq. (4): dfy/dv_y = a_omega (m23 d23 - m33 d22 - m23 (m11 - m22) v_x)/(m22 m33); the paper
  drops the v_x term (from m_d v_x v_y in f_omega'), so with m11 < m22 the condition holds only
  below a forward speed (m33 d22 - m23 d23)/(m23 (m22 - m11)).

Parameter set ``cybership2`` (a 1:70 model supply ship of the CyberShip II kind), recalled
from the marine-control literature and not re-checked against a primary source here:
m = 23.8 kg, I_z = 1.76 kg m^2, x_g = 0.046 m, added masses -X_u' = 2.0, -Y_v' = 10.0,
-N_r' = 1.0 give m11 = 25.8, m22 = 33.8, m23 = m x_g = 1.0948, m33 = 2.76; linear damping
d11 = 0.72, d22 = 0.89, d33 = 1.9 as commonly quoted. The quoted off-diagonal damping
(d23 = 7.25, d32 = 0.0313) is not symmetric and d23 = 7.25 violates Sec. 5.3's
m23 d23 < m33 d22 (7.94 > 2.46), so we take the symmetric d23 = d32 = 0.0313.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar, Sequence

from .base import Finding, State, SurgeYawInputs, Vehicle, VehicleParameterError


@dataclass(frozen=True)
class VesselCoupled(SurgeYawInputs, Vehicle):
    """Underactuated surface vessel with the coupled mass matrix of Sec. 5.3.

    M = [[m11, 0, 0], [0, m22, m23], [0, m23, m33]], D = [[d11, 0, 0], [0, d22, d23],
    [0, d23, d33]]; inputs: surge force F [N], yaw moment T [N m].
    """

    m11: float
    m22: float
    m23: float
    m33: float
    d11: float
    d22: float
    d23: float
    d33: float
    _det: float = field(init=False, repr=False, compare=False)
    _a_omega: float = field(init=False, repr=False, compare=False)
    _m_d: float = field(init=False, repr=False, compare=False)

    kind: ClassVar[str] = "vessel_coupled"
    actuator_names: ClassVar[tuple[str, str]] = ("F", "T")
    positive_parameters: ClassVar[tuple[str, ...]] = ("m11", "m22", "m33")
    non_negative_parameters: ClassVar[tuple[str, ...]] = ("m23", "d11", "d22", "d23", "d33")

    def _derive(self) -> None:
        det = self.m22 * self.m33 - self.m23 ** 2
        if det <= 0.0:
            raise VehicleParameterError(
                f"vessel_coupled: the mass matrix must be positive definite (m22*m33 > m23^2), "
                f"got m22*m33 - m23^2 = {det:.6g}")
        self._cache(_det=det, _a_omega=self.m22 * self.m33 / det, _m_d=self.m11 - self.m22)

    @property
    def a_y(self) -> float:
        """a_y = -(m23/m22) a_omega, Sec. 5.3."""
        return -self.m23 / self.m22 * self._a_omega

    @property
    def a_omega(self) -> float:
        """a_omega = m22 m33/(m22 m33 - m23^2), Sec. 5.3."""
        return self._a_omega

    @property
    def eta(self) -> float:
        """The omega coefficient of -dfy/dv_x: a_omega (m11 m33 - m23^2)/(m22 m33).

        Replaces the paper's a_omega (m11 - m23)/m22, which does not follow from its f_y
        (see the module docstring); dfy/dv_x also has the term ``sway_coupling * v_y``.
        """
        return self._a_omega * (self.m11 * self.m33 - self.m23 ** 2) / (self.m22 * self.m33)

    @property
    def sway_coupling(self) -> float:
        """kappa in dfy/dv_x = -eta omega + kappa v_y: -a_omega m23 (m11 - m22)/(m22 m33) [1/m]."""
        return -self._a_omega * self.m23 * self._m_d / (self.m22 * self.m33)

    def primed_terms(self, v_x: float, v_y: float, omega: float) -> tuple[float, float, float]:
        """(f_x', f_y', f_omega') of Sec. 5.3 with the Appendix damping in f_omega'.

        :returns: the decoupled drift terms before the mass coupling is resolved.
        """
        return ((self.m22 * v_y * omega + self.m23 * omega * omega - self.d11 * v_x) / self.m11,
                (-self.m11 * v_x * omega - self.d22 * v_y - self.d23 * omega) / self.m22,
                (self._m_d * v_x * v_y - self.m23 * v_x * omega - self.d23 * v_y - self.d33 * omega) / self.m33)

    def generic_terms(self, v_x: float, v_y: float, omega: float, theta: float) -> tuple[float, float, float]:
        """(f_x, f_y, f_omega) of Sec. 5.3: f_y = a_omega (f_y' - m23/m22 f_omega'),
        f_omega = a_omega (f_omega' - m23/m33 f_y').

        :returns: the drift of model (1); theta does not enter.
        """
        f_x, f_y1, f_omega1 = self.primed_terms(v_x, v_y, omega)
        a_omega = self._a_omega
        return (f_x,
                a_omega * (f_y1 - self.m23 / self.m22 * f_omega1),
                a_omega * (f_omega1 - self.m23 / self.m33 * f_y1))

    def plant_derivative(self, state: Sequence[float], actuators: Sequence[float],
                         disturbance: Sequence[float]) -> State:
        """M v' = [F, 0, T] - C(v) v - D v of the Appendix, solved for v', plus the kinematics.

        C(v) v = [-m22 v_y omega - m23 omega^2, m11 v_x omega, -(m11 - m22) v_x v_y + m23 v_x omega].
        """
        _, _, theta, v_x, v_y, omega = state
        force, moment = actuators[0], actuators[1]
        r_x = force + self.m22 * v_y * omega + self.m23 * omega * omega - self.d11 * v_x
        r_y = -self.m11 * v_x * omega - self.d22 * v_y - self.d23 * omega
        r_omega = moment + self._m_d * v_x * v_y - self.m23 * v_x * omega - self.d23 * v_y - self.d33 * omega
        c, s = math.cos(theta), math.sin(theta)
        return (v_x * c - v_y * s, v_x * s + v_y * c, omega,
                r_x / self.m11 + disturbance[0],
                (self.m33 * r_y - self.m23 * r_omega) / self._det + disturbance[1],
                (self.m22 * r_omega - self.m23 * r_y) / self._det + disturbance[2])

    def _model_findings(self) -> list[Finding]:
        findings = []
        if self.m11 > self.m23:
            findings.append(Finding("ok", f"Sec. 5.3: m11 = {self.m11:g} > m23 = {self.m23:g}"))
        else:
            findings.append(Finding("warning", (
                f"Sec. 5.3: m11 = {self.m11:g} > m23 = {self.m23:g} does not hold "
                f"(eta > 0 actually needs m11*m33 > m23^2)")))
        lhs, rhs = self.m23 * self.d23, self.m33 * self.d22
        if lhs < rhs:
            findings.append(Finding("ok", f"Sec. 5.3: m23*d23 = {lhs:.4g} < m33*d22 = {rhs:.4g}"))
        else:
            findings.append(Finding("error", (
                f"Sec. 5.3: m23*d23 = {lhs:.4g} < m33*d22 = {rhs:.4g} does not hold, "
                "so Eq. (4) fails even at v_x = 0")))
        paper_eta = self._a_omega * (self.m11 - self.m23) / self.m22
        kappa = self.sway_coupling
        if kappa == 0.0:
            findings.append(Finding("ok", f"Eq. (3) holds exactly with eta = {self.eta:.6g}"))
        else:
            findings.append(Finding("warning", (
                f"Eq. (3) holds only at v_y = 0: dfy/dv_x = -eta*omega + kappa*v_y with "
                f"eta = a_omega (m11 m33 - m23^2)/(m22 m33) = {self.eta:.6g} and "
                f"kappa = -a_omega m23 (m11 - m22)/(m22 m33) = {kappa:.4g} 1/m; the v_y term "
                f"matches the omega term at |v_y| = {self.eta / abs(kappa):.3g} m/s per rad/s of |omega|. "
                f"The paper's eta = a_omega (m11 - m23)/m22 = {paper_eta:.6g} does not follow from its f_y")))
        # The mixed partial of f_y is kappa both ways: dfy/dv_y = const + kappa v_x.
        if kappa == 0.0:
            findings.append(Finding("ok", "Eq. (4): dfy/dv_y = a_omega (m23 d23 - m33 d22)/(m22 m33) <= 0"))
        else:
            limit = (rhs - lhs) / (self.m23 * abs(self._m_d))
            side = "v_x <= " if kappa > 0.0 else "v_x >= -"
            findings.append(Finding("warning", (
                f"Eq. (4) holds only for {side}{limit:.3g} m/s: dfy/dv_y = a_omega (m23 d23 - m33 d22 "
                f"- m23 (m11 - m22) v_x)/(m22 m33) = {self._a_omega * (lhs - rhs) / (self.m22 * self.m33):.4g} "
                f"+ {kappa:.4g} v_x 1/s; the paper drops the v_x term")))
        return findings
