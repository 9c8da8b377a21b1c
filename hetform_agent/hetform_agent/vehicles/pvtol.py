"""Planar vertical take-off and landing (PVTOL) aircraft, Sec. 5.4 and the Appendix.

The plane of motion is vertical: world y points up, gravity g acts along -y, and the thrust F
acts along the body x axis (so hovering needs theta = pi/2).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Sequence

from .base import Finding, State, Vehicle


@dataclass(frozen=True)
class Pvtol(Vehicle):
    """PVTOL aircraft: mass m [kg], inertia I [kg m^2], moment-to-lateral-force coupling eps [m],
    gravity g [m/s^2]. Inputs: thrust F [N], rolling moment T [N m].
    """

    m: float
    I: float
    eps: float
    g: float = 9.81

    kind: ClassVar[str] = "pvtol"
    actuator_names: ClassVar[tuple[str, str]] = ("F", "T")
    positive_parameters: ClassVar[tuple[str, ...]] = ("m", "I")
    non_negative_parameters: ClassVar[tuple[str, ...]] = ("eps", "g")

    @property
    def a_y(self) -> float:
        """a_y = -eps I/m, Sec. 5.4."""
        return -self.eps * self.I / self.m

    @property
    def a_omega(self) -> float:
        """a_omega = 1, Sec. 5.4."""
        return 1.0

    @property
    def eta(self) -> float:
        """eta = 1 of Assumption 1, Sec. 5.4."""
        return 1.0

    def generic_terms(self, v_x: float, v_y: float, omega: float, theta: float) -> tuple[float, float, float]:
        """(f_x, f_y, f_omega) = (omega v_y - g sin theta, -omega v_x - g cos theta, 0), Sec. 5.4.

        :returns: the drift of model (1).
        """
        return (omega * v_y - self.g * math.sin(theta), -omega * v_x - self.g * math.cos(theta), 0.0)

    def to_physical(self, tau1: float, tau2: float) -> tuple[float, float]:
        """(F, T) = (m tau1, I tau2), inverse of tau1 = F/m, tau2 = T/I (Sec. 5.4)."""
        return (self.m * tau1, self.I * tau2)

    def to_generic(self, u_a: float, u_b: float) -> tuple[float, float]:
        """(tau1, tau2) = (F/m, T/I), Sec. 5.4."""
        return (u_a / self.m, u_b / self.I)

    def world_acceleration(self, theta: float, thrust: float, moment: float) -> tuple[float, float, float]:
        """(x'', y'', theta'') of the Appendix's force balance.

        :param theta: heading [rad].
        :param thrust: F [N].
        :param moment: T [N m].
        :returns: world-frame accelerations and the angular acceleration.
        """
        c, s = math.cos(theta), math.sin(theta)
        lateral = self.eps * moment / self.m
        return (thrust / self.m * c + lateral * s, thrust / self.m * s - lateral * c - self.g, moment / self.I)

    def plant_derivative(self, state: Sequence[float], actuators: Sequence[float],
                         disturbance: Sequence[float]) -> State:
        """The Appendix's world-frame x'', y'', theta'' in body velocities: v' = R^T p'' - omega x v.

        The disturbances add to the body-frame derivatives.
        """
        _, _, theta, v_x, v_y, omega = state
        ddx, ddy, domega = self.world_acceleration(theta, actuators[0], actuators[1])
        c, s = math.cos(theta), math.sin(theta)
        return (v_x * c - v_y * s, v_x * s + v_y * c, omega,
                c * ddx + s * ddy + omega * v_y + disturbance[0],
                -s * ddx + c * ddy - omega * v_x + disturbance[1],
                domega + disturbance[2])

    def _model_findings(self) -> list[Finding]:
        return [Finding("ok", "Sec. 5.4: dfy/dv_x = -omega with eta = 1; dfy/dv_y = 0")]
