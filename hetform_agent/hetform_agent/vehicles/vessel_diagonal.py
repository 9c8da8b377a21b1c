"""Surface vessel with a diagonal mass matrix and power-law damping, Sec. 5.2 and the Appendix.

Linear damping is alpha11 = alpha22 = alpha33 = 1 (the paper's Eq. (29)); Eq. (30) uses
alpha = 1.510, 1.747, 1.592.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar, Sequence

from .base import Finding, State, SurgeYawInputs, Vehicle


def power_damping(v: float, alpha: float) -> float:
    """|v|^alpha * sign(v), the power-law damping shape of Sec. 5.2.

    :param v: a body velocity component.
    :param alpha: the power-law exponent (1 is linear damping).
    :returns: the signed damping shape.
    """
    if alpha == 1.0:
        return v
    return math.copysign(abs(v) ** alpha, v)


@dataclass(frozen=True)
class VesselDiagonal(SurgeYawInputs, Vehicle):
    """Underactuated surface vessel with diagonal mass and damping matrices, Sec. 5.2.

    m11, m22, m33 are the surge/sway masses and the yaw inertia including added mass
    [kg, kg, kg m^2]; d11, d22, d33 the damping coefficients and alpha11..alpha33 the
    exponents of the power-law damping d_kk |v|^alpha_kk sign(v). Inputs: surge force F [N],
    yaw moment T [N m].
    """

    m11: float
    m22: float
    m33: float
    d11: float
    d22: float
    d33: float
    alpha11: float = 1.0
    alpha22: float = 1.0
    alpha33: float = 1.0
    _m_d: float = field(init=False, repr=False, compare=False)

    kind: ClassVar[str] = "vessel_diagonal"
    actuator_names: ClassVar[tuple[str, str]] = ("F", "T")
    positive_parameters: ClassVar[tuple[str, ...]] = ("m11", "m22", "m33", "alpha11", "alpha22", "alpha33")
    non_negative_parameters: ClassVar[tuple[str, ...]] = ("d11", "d22", "d33")

    def _derive(self) -> None:
        self._cache(_m_d=self.m11 - self.m22)

    @property
    def a_y(self) -> float:
        """a_y = 0: the yaw moment does not act on sway, Sec. 5.2."""
        return 0.0

    @property
    def a_omega(self) -> float:
        """a_omega = 1, Sec. 5.2."""
        return 1.0

    @property
    def eta(self) -> float:
        """eta = m11/m22 of Assumption 1, Sec. 5.2."""
        return self.m11 / self.m22

    def generic_terms(self, v_x: float, v_y: float, omega: float, theta: float) -> tuple[float, float, float]:
        """(f_x, f_y, f_omega) of Sec. 5.2 with m_d = m11 - m22.

        :returns: the drift of model (1); theta does not enter.
        """
        return ((self.m22 * v_y * omega - self.d11 * power_damping(v_x, self.alpha11)) / self.m11,
                (-self.m11 * v_x * omega - self.d22 * power_damping(v_y, self.alpha22)) / self.m22,
                (self._m_d * v_x * v_y - self.d33 * power_damping(omega, self.alpha33)) / self.m33)

    def sway_terms(self, v_x: float, v_y: float, theta: float) -> tuple[float, float]:
        """f_y = f0 + f1 omega of Sec. 5.2: f0 = -(d22/m22)|v_y|^alpha22 sign(v_y), f1 = -(m11/m22) v_x."""
        return -self.d22 * power_damping(v_y, self.alpha22) / self.m22, -self.m11 * v_x / self.m22

    def plant_derivative(self, state: Sequence[float], actuators: Sequence[float],
                         disturbance: Sequence[float]) -> State:
        """Force-balance equations of the diagonal vessel (Appendix) with the kinematics of (1).

        The Appendix equations coincide term by term with Sec. 5.2's generic form.
        """
        _, _, theta, v_x, v_y, omega = state
        f_x, f_y, f_omega = self.generic_terms(v_x, v_y, omega, theta)
        c, s = math.cos(theta), math.sin(theta)
        return (v_x * c - v_y * s, v_x * s + v_y * c, omega,
                f_x + actuators[0] / self.m11 + disturbance[0],
                f_y + disturbance[1],
                f_omega + actuators[1] / self.m33 + disturbance[2])

    def _model_findings(self) -> list[Finding]:
        return [Finding("ok", (f"Sec. 5.2: dfy/dv_x = -(m11/m22) omega with eta = {self.eta:.6g}; "
                               "dfy/dv_y = -(d22 alpha22/m22)|v_y|^(alpha22-1) <= 0"))]
