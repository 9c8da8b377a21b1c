"""Differentially driven wheeled mobile robot, Sec. 5.1 and the Appendix.

Sec. 5.1's equations are missing from the text; this is the reconstruction of docs/design.md#robot
from the Appendix and the constraint v_y = d omega:
m~ = m + 2J/r^2, I~ = I + m d^2 + a^2 J/r^2, f_x = (m d/m~) omega^2,
f_omega = -(m d/I~) omega v_x, f_y = d f_omega, a_y = d, a_omega = 1,
tau1 = (tau_L + tau_R)/(m~ r), tau2 = a (tau_R - tau_L)/(2 I~ r), eta = m d^2/I~.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar, Sequence

from .base import Disturbance, Finding, State, Vehicle


@dataclass(frozen=True)
class DiffDrive(Vehicle):
    """Nonholonomic wheeled robot whose centre of mass sits a distance d ahead of the axle.

    m mass [kg], I body yaw inertia about the centre of mass [kg m^2], J wheel inertia
    [kg m^2], a axle length [m], d centre-of-mass-to-axle distance [m], r wheel radius [m].
    Inputs: left and right wheel torques tau_L, tau_R [N m]. The state's (x, y) is the
    centre of mass, whose body sway velocity is tied to the yaw rate: v_y = d omega.
    """

    m: float
    I: float
    J: float
    a: float
    d: float
    r: float
    _m_tilde: float = field(init=False, repr=False, compare=False)
    _i_tilde: float = field(init=False, repr=False, compare=False)

    kind: ClassVar[str] = "diff_drive"
    actuator_names: ClassVar[tuple[str, str]] = ("tau_L", "tau_R")
    positive_parameters: ClassVar[tuple[str, ...]] = ("m", "I", "a", "d", "r")
    non_negative_parameters: ClassVar[tuple[str, ...]] = ("J",)

    def _derive(self) -> None:
        self._cache(_m_tilde=self.m + 2.0 * self.J / self.r ** 2,
                    _i_tilde=self.I + self.m * self.d ** 2 + self.a ** 2 * self.J / self.r ** 2)

    @property
    def m_tilde(self) -> float:
        """m~ = m + 2J/r^2, the mass including the wheels' rotational inertia [kg]."""
        return self._m_tilde

    @property
    def i_tilde(self) -> float:
        """I~ = I + m d^2 + a^2 J/r^2, the yaw inertia about the axle centre [kg m^2]."""
        return self._i_tilde

    @property
    def a_y(self) -> float:
        """a_y = d: the constraint v_y = d omega carries tau2 into sway."""
        return self.d

    @property
    def a_omega(self) -> float:
        """a_omega = 1."""
        return 1.0

    @property
    def eta(self) -> float:
        """eta = m d^2/I~ of Assumption 1, Sec. 5.1 (0.432 for Eq. (31))."""
        return self.m * self.d ** 2 / self._i_tilde

    @property
    def nonholonomic_lever(self) -> float | None:
        """d of the constraint v_y = d omega."""
        return self.d

    def generic_terms(self, v_x: float, v_y: float, omega: float, theta: float) -> tuple[float, float, float]:
        """(f_x, f_y, f_omega) = ((m d/m~) omega^2, d f_omega, -(m d/I~) omega v_x), Sec. 5.1.

        :returns: the drift of model (1); v_y and theta do not enter.
        """
        f_omega = -self.m * self.d / self._i_tilde * omega * v_x
        return (self.m * self.d / self._m_tilde * omega * omega, self.d * f_omega, f_omega)

    def to_physical(self, tau1: float, tau2: float) -> tuple[float, float]:
        """(tau_L, tau_R) from tau1 = (tau_L + tau_R)/(m~ r), tau2 = a (tau_R - tau_L)/(2 I~ r)."""
        total = tau1 * self._m_tilde * self.r
        difference = 2.0 * tau2 * self._i_tilde * self.r / self.a
        return (0.5 * (total - difference), 0.5 * (total + difference))

    def to_generic(self, u_a: float, u_b: float) -> tuple[float, float]:
        """(tau1, tau2) = ((tau_L + tau_R)/(m~ r), a (tau_R - tau_L)/(2 I~ r)), Sec. 5.1."""
        return ((u_a + u_b) / (self._m_tilde * self.r), self.a * (u_b - u_a) / (2.0 * self._i_tilde * self.r))

    def effective_disturbance(self, disturbance: Sequence[float]) -> Disturbance:
        """(delta_x, d delta_omega, delta_omega): the only sway disturbance the constraint allows."""
        d_omega = float(disturbance[2])
        return (float(disturbance[0]), self.d * d_omega, d_omega)

    def plant_derivative(self, state: Sequence[float], actuators: Sequence[float],
                         disturbance: Sequence[float]) -> State:
        """The Appendix's force balance for v_x and omega, and v_y' = d omega'.

        Integrating v_y' = d omega' keeps v_y = d omega exactly when it holds initially;
        delta_y is ignored (see ``effective_disturbance``).
        """
        _, _, theta, v_x, v_y, omega = state
        tau_l, tau_r = actuators[0], actuators[1]
        md = self.m * self.d
        dv_x = (md / self._m_tilde * omega * omega + (tau_l + tau_r) / (self._m_tilde * self.r)
                + disturbance[0])
        domega = (-md / self._i_tilde * omega * v_x + self.a * (tau_r - tau_l) / (2.0 * self._i_tilde * self.r)
                  + disturbance[2])
        c, s = math.cos(theta), math.sin(theta)
        return (v_x * c - v_y * s, v_x * s + v_y * c, omega, dv_x, self.d * domega, domega)

    def _model_findings(self) -> list[Finding]:
        return [Finding("ok", (f"Sec. 5.1: dfy/dv_x = -(m d^2/I~) omega with eta = {self.eta:.6g}; "
                               "dfy/dv_y = 0; the plant keeps v_y = d omega"))]
