"""The generic planar underactuated vehicle, model (1), and what every kind must provide."""
from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar, Literal, Sequence

State = tuple[float, float, float, float, float, float]
"""[x, y, theta, v_x, v_y, omega]: world position and heading, body-frame velocities."""

Disturbance = tuple[float, float, float]
"""(delta_x, delta_y, delta_omega) of model (1)."""

_FD_STEP = 1e-6
"""Central-difference step for the numerical Assumption 1 check [m/s]."""


@dataclass(frozen=True)
class Finding:
    """One readable result of a model check (Assumption 1, Sec. 5.3 conditions)."""

    level: Literal["ok", "warning", "error"]
    message: str


class VehicleParameterError(ValueError):
    """A vehicle parameter set that is physically impossible or incomplete."""


@dataclass(frozen=True)
class Vehicle(ABC):
    """A vehicle kind: its physical plant (Appendix) and its generic form (1).

    Subclasses are frozen dataclasses whose float fields are the physical parameters, so
    ``parameters()`` round-trips through :func:`hetform_agent.vehicles.make_vehicle`.
    They list which parameters must be positive and which non-negative; every parameter must
    be a finite real number. Derived constants are fields with ``init=False`` filled in by
    ``_derive``, so that the inner loops (``plant_derivative``, ``generic_terms``) do plain
    float arithmetic.
    """

    kind: ClassVar[str]
    actuator_names: ClassVar[tuple[str, str]]
    positive_parameters: ClassVar[tuple[str, ...]] = ()
    non_negative_parameters: ClassVar[tuple[str, ...]] = ()

    def __post_init__(self) -> None:
        for name in self.parameter_names():
            raw = getattr(self, name)
            if isinstance(raw, bool) or not isinstance(raw, (int, float)):
                raise VehicleParameterError(f"{self.kind}: {name} must be a number, got {raw!r}")
            value = float(raw)
            if not math.isfinite(value):
                raise VehicleParameterError(f"{self.kind}: {name} must be finite, got {value}")
            if name in self.positive_parameters and value <= 0.0:
                raise VehicleParameterError(f"{self.kind}: {name} must be positive, got {value}")
            if name in self.non_negative_parameters and value < 0.0:
                raise VehicleParameterError(f"{self.kind}: {name} must be non-negative, got {value}")
            object.__setattr__(self, name, value)
        self._derive()

    def _derive(self) -> None:
        """Validate cross-parameter conditions and cache derived constants (override)."""

    def _cache(self, **constants: float) -> None:
        """Store derived constants (fields declared with ``init=False``) on the frozen instance."""
        for name, value in constants.items():
            object.__setattr__(self, name, value)

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        """Names of the physical parameters, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.init)

    @classmethod
    def required_parameter_names(cls) -> tuple[str, ...]:
        """Names of the physical parameters without a default."""
        return tuple(f.name for f in dataclasses.fields(cls)
                     if f.init and f.default is dataclasses.MISSING)

    def parameters(self) -> dict[str, float]:
        """The physical parameters by name, as accepted by ``make_vehicle``."""
        return {name: float(getattr(self, name)) for name in self.parameter_names()}

    @property
    @abstractmethod
    def a_y(self) -> float:
        """Contribution a_y of tau2 to the sway acceleration, model (1)."""

    @property
    @abstractmethod
    def a_omega(self) -> float:
        """Contribution a_omega (nonzero) of tau2 to the yaw acceleration, model (1)."""

    @property
    @abstractmethod
    def eta(self) -> float:
        """eta of Assumption 1, Eq. (3): dfy/dv_x = -eta * omega."""

    @property
    def nonholonomic_lever(self) -> float | None:
        """d of the constraint v_y = d * omega (wheeled robot); None for other kinds."""
        return None

    @abstractmethod
    def generic_terms(self, v_x: float, v_y: float, omega: float, theta: float) -> tuple[float, float, float]:
        """(f_x, f_y, f_omega) of model (1)."""

    def sway_terms(self, v_x: float, v_y: float, theta: float) -> tuple[float, float]:
        """(f0, f1) with f_y(v_x, v_y, omega, theta) = f0 + f1 omega, for kinds whose f_y is affine
        in omega (the vessels; used by the first-order feasible heading, ODE (7) with a_y = 0).

        The default evaluates f_y at omega = 0 and 1; kinds override it with the closed form.
        """
        f0 = self.generic_terms(v_x, v_y, 0.0, theta)[1]
        return f0, self.generic_terms(v_x, v_y, 1.0, theta)[1] - f0

    @abstractmethod
    def to_physical(self, tau1: float, tau2: float) -> tuple[float, float]:
        """Physical inputs (in ``actuator_names`` order) that realise (tau1, tau2)."""

    @abstractmethod
    def to_generic(self, u_a: float, u_b: float) -> tuple[float, float]:
        """(tau1, tau2) realised by the physical inputs (u_a, u_b)."""

    @abstractmethod
    def plant_derivative(self, state: Sequence[float], actuators: Sequence[float],
                         disturbance: Sequence[float]) -> State:
        """Time derivative of the state under the physical plant of the Appendix.

        :param state: [x, y, theta, v_x, v_y, omega].
        :param actuators: physical inputs in ``actuator_names`` order.
        :param disturbance: (delta_x, delta_y, delta_omega) in the sense of model (1).
        :returns: d/dt of the state.
        """

    def form1_derivative(self, state: Sequence[float], tau1: float, tau2: float,
                         disturbance: Sequence[float]) -> State:
        """Time derivative of the state under the generic model (1).

        :param state: [x, y, theta, v_x, v_y, omega].
        :param tau1: generic surge input of model (1).
        :param tau2: generic yaw input of model (1).
        :param disturbance: (delta_x, delta_y, delta_omega) of model (1).
        :returns: d/dt of the state.
        """
        _, _, theta, v_x, v_y, omega = state
        f_x, f_y, f_omega = self.generic_terms(v_x, v_y, omega, theta)
        c, s = math.cos(theta), math.sin(theta)
        d_x, d_y, d_omega = self.effective_disturbance(disturbance)
        return (v_x * c - v_y * s, v_x * s + v_y * c, omega,
                f_x + d_x + tau1, f_y + d_y + self.a_y * tau2, f_omega + d_omega + self.a_omega * tau2)

    def effective_disturbance(self, disturbance: Sequence[float]) -> Disturbance:
        """The disturbance as it enters model (1); kinds with constraints override this."""
        return (float(disturbance[0]), float(disturbance[1]), float(disturbance[2]))

    def check_assumptions(self, speed_mps: float = 6.0, omega_radps: float = 3.0) -> list[Finding]:
        """Assumption 1 (Eqs. (3)-(4)) and the kind's own conditions, as readable findings.

        The kind's analytic findings come first, then a finite-difference check of
        Eqs. (3)-(4) over a grid of states with |v_x|, |v_y| <= speed_mps and
        |omega| <= omega_radps (Example 1's outer vertices reach 5.7 m/s).

        :param speed_mps: half-width of the checked v_x and v_y range [m/s].
        :param omega_radps: half-width of the checked omega range [rad/s].
        :returns: findings, each 'ok', 'warning' or 'error'.
        """
        return self._model_findings() + assumption1_findings(self, speed_mps, omega_radps)

    def _model_findings(self) -> list[Finding]:
        """The kind's own analytic conditions (override)."""
        return []


def assumption1_findings(vehicle: Vehicle, speed_mps: float, omega_radps: float) -> list[Finding]:
    """Numerical check of Assumption 1: Eq. (3) dfy/dv_x = -eta*omega, Eq. (4) dfy/dv_y <= 0.

    Central differences of ``vehicle.generic_terms`` on a 7 x 7 x 7 x 3 grid of
    (v_x, v_y, omega, theta).

    :param vehicle: the model to check.
    :param speed_mps: half-width of the v_x, v_y range [m/s].
    :param omega_radps: half-width of the omega range [rad/s].
    :returns: one finding for eta > 0, one for Eq. (3), one for Eq. (4).
    """
    eta = vehicle.eta
    findings = [Finding("ok", f"eta = {eta:.6g} > 0") if eta > 0.0
                else Finding("error", f"eta = {eta:.6g} is not positive (Assumption 1 needs eta > 0)")]
    speeds = [speed_mps * k / 3.0 for k in range(-3, 4)]
    omegas = [omega_radps * k / 3.0 for k in range(-3, 4)]
    h = _FD_STEP
    worst3, worst3_at, scale3 = 0.0, (0.0, 0.0, 0.0), 0.0
    worst4, worst4_at = -math.inf, (0.0, 0.0, 0.0)
    for v_x in speeds:
        for v_y in speeds:
            for omega in omegas:
                for theta in (0.0, 1.0, -2.0):
                    dfy_dvx = (vehicle.generic_terms(v_x + h, v_y, omega, theta)[1]
                               - vehicle.generic_terms(v_x - h, v_y, omega, theta)[1]) / (2.0 * h)
                    dfy_dvy = (vehicle.generic_terms(v_x, v_y + h, omega, theta)[1]
                               - vehicle.generic_terms(v_x, v_y - h, omega, theta)[1]) / (2.0 * h)
                    residual = abs(dfy_dvx + eta * omega)
                    scale3 = max(scale3, abs(eta * omega))
                    if residual > worst3:
                        worst3, worst3_at = residual, (v_x, v_y, omega)
                    if dfy_dvy > worst4:
                        worst4, worst4_at = dfy_dvy, (v_x, v_y, omega)
    envelope = f"|v_x|, |v_y| <= {speed_mps:g} m/s, |omega| <= {omega_radps:g} rad/s"
    if worst3 <= 1e-6 * (1.0 + scale3):
        findings.append(Finding("ok", f"Eq. (3) holds numerically over {envelope}"))
    else:
        findings.append(Finding("warning", (
            f"Eq. (3) fails numerically over {envelope}: |dfy/dv_x + eta*omega| up to {worst3:.4g} 1/s "
            f"(at v_x, v_y, omega = {worst3_at[0]:g}, {worst3_at[1]:g}, {worst3_at[2]:g}; "
            f"|eta*omega| up to {scale3:.4g})")))
    if worst4 <= 1e-7:
        findings.append(Finding("ok", f"Eq. (4) holds numerically over {envelope}: dfy/dv_y <= 0"))
    else:
        findings.append(Finding("warning", (
            f"Eq. (4) fails numerically over {envelope}: dfy/dv_y up to {worst4:.4g} 1/s > 0 "
            f"(at v_x, v_y, omega = {worst4_at[0]:g}, {worst4_at[1]:g}, {worst4_at[2]:g})")))
    return findings


class SurgeYawInputs:
    """The vessels' input map, Secs. 5.2-5.3: tau1 = F/m11, tau2 = T/m33 (needs fields m11, m33)."""

    m11: float
    m33: float

    def to_physical(self, tau1: float, tau2: float) -> tuple[float, float]:
        """(F, T) = (m11 tau1, m33 tau2)."""
        return (self.m11 * tau1, self.m33 * tau2)

    def to_generic(self, u_a: float, u_b: float) -> tuple[float, float]:
        """(tau1, tau2) = (F/m11, T/m33)."""
        return (u_a / self.m11, u_b / self.m33)
