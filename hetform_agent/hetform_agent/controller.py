"""FormationController: one control step of agent i, composed from the pure pieces.

Order of a step at sample t_k (own motion and the neighbors' samples):
link bookkeeping -> optional low-pass on the neighbors' accelerations -> fusion, Eq. (6) ->
feasible heading over [t_k-1, t_k], ODE (7) (optionally with the heading corrector) ->
u2, Eq. (21), and tau2, Eq. (13) -> Psi, Eq. (15) (with the nominal vdot_y = f_y + a_y tau2) ->
s, Eq. (22), and u1 (Remark 3, or Eq. (25) with the Remark 3 branch when |omega| < omega_min)
-> tau1, Eq. (12) -> physical inputs -> optional actuator limits.

Sampling options (docs/design.md#sampling-safe; :func:`controller_preset` names three sets):
``switching`` ``tanh`` (the paper's tanh(./phi)) or ``implicit`` (projected, deadbeat inside
the layer, or with a horizon of ``implicit_periods`` periods; in u2 and the Remark 3 u1, law
(25) keeps tanh(s/phi)); ``disturbance_estimate``
(a one-step estimate of delta_x and delta_omega subtracted from u1 and u2, with an optional
low-pass ``estimate_lowpass_s`` and anti-windup: it is computed from the inputs actually
applied after the actuator limits; held for one sample after a link change, restarted with
the feasible trajectory); ``heading_corrector`` (pbar'' interpolated linearly over each period
of ODE (7)); ``accel_lowpass_s`` (low-pass on the neighbors' accelerations, their velocities
blended complementarily, for noisy sensors).

Guidance (beyond the paper, docs/guidance.md): ``guidance`` ``none`` drives ODE (7) with the fused
pbar', pbar'' as the paper does; ``los`` drives it with the line-of-sight corrected v_r, a_r of
:mod:`hetform_agent.guidance` (gains ``los_k_l``, ``los_c_max``, ``los_t_max``, integral
``los_k_i``, ``los_e_i``, ``los_i_max``), so the heading turns towards the desired point and a
lateral error closes without the formation turning; z1, z2, (12) and Psi keep the true pbar'.
It acts on the kinds with a first-order ODE (7) (diagonal vessel, robot) only; the coupled vessel
and the PVTOL keep the paper's ODE (7) under ``los`` (:func:`hetform_agent.guidance.acts_on`).

Modes (FormationStatus.mode): NOMINAL; HYBRID when law (25)'s Remark 3 branch is active;
DEGRADED when a configured neighbor is not in use (dropped after its link timeout, or never
heard) and the weights are renormalised; HOLD with no neighbor at all. DEGRADED outranks
HYBRID. In HOLD the vehicle is brought to rest actively by :func:`~hetform_agent.rest.rest_inputs`
(v_x' = -k1 sat(v_x), omega' = -k2 sat(omega), within the actuator limits). The formation
error, z and s are unknown there and reported as NaN; the feasible heading restarts, as on the
first step, when a neighbor returns.

The leader runs the same controller with one neighbor, id 0, weight 1 and zero offset, whose
sample :func:`hetform_agent.paths.reference_sample` builds from its reference path (docs/design.md#graph).
"""
from __future__ import annotations

import enum
import math
import numbers as numbers_abc
from dataclasses import dataclass, fields
from typing import Mapping, NamedTuple, Protocol

from .common import Vec2
from .error_transform import error_z, psi
from .feasible_heading import (HEADING_MAX_SUBSTEP_S, OMEGABAR_MAX_RAD_S, VBAR_X_FLOOR_MPS, FeasibleHeading,
                               HeadingState)
from .acceleration_filter import AccelerationLowPass
from .disturbance_estimate import DisturbanceEstimate
from .feedback_transformation import tau1_surge, tau2_yaw
from .filters import FilteredDerivative
from .guidance import GUIDANCE_KINDS, GuidanceParameterError, LosGains, LosGuidance, acts_on, true_motion_state
from .laws import sliding_variable, u1_remark3, u1_sliding, u2_angular
from .motion import Motion, NeighborSample
from .neighbors import FusionTerm, LinkBook, fuse
from .paths import wrap_angle
from .rest import rest_inputs
from .switching import SWITCHING_KINDS
from .vehicles import Vehicle

LINEAR_LAWS = ("remark3", "paper")
CONTROLLER_OPTIONS = ("switching", "disturbance_estimate", "estimate_lowpass_s", "heading_corrector",
                      "accel_lowpass_s", "implicit_periods", "guidance", "los_k_l", "los_c_max", "los_t_max",
                      "los_k_i", "los_e_i", "los_i_max")
"""ControllerConfig fields a preset sets and a scenario's ``controller:`` or the node's
``controller.<field>`` overrides one by one (docs/design.md#sampling-safe, docs/guidance.md)."""
_LOS_DEFAULTS: dict[str, object] = {f"los_{f.name}": f.default for f in fields(LosGains)}
"""The LOS gains of every preset (one set for every scenario, docs/guidance.md)."""
CONTROLLER_PRESETS: dict[str, dict[str, object]] = {
    "paper": {"switching": "tanh", "disturbance_estimate": False, "estimate_lowpass_s": 0.0,
              "heading_corrector": False, "accel_lowpass_s": 0.0, "implicit_periods": 1.0,
              "guidance": "none", **_LOS_DEFAULTS},
    "precise": {"switching": "implicit", "disturbance_estimate": True, "estimate_lowpass_s": 0.0,
                "heading_corrector": True, "accel_lowpass_s": 0.0, "implicit_periods": 1.0,
                "guidance": "los", **_LOS_DEFAULTS},
    "robust": {"switching": "implicit", "disturbance_estimate": True, "estimate_lowpass_s": 0.1,
               "heading_corrector": True, "accel_lowpass_s": 0.1, "implicit_periods": 4.0,
               "guidance": "los", **_LOS_DEFAULTS},
}
"""The sampling options of :class:`ControllerConfig` by preset name (see :func:`controller_preset`)."""
DEFAULT_PRESET = "robust"
"""The preset the node and the scenarios use when none is given (bench/accuracy.py): within 1.5 mm
(Example 1) and 3 mm (Example 2) of ``precise`` with exact sensors, better than ``paper``
everywhere, and the only one that keeps centimetres under sensor noise (``precise``: metres);
behind the drifting PVTOL leader of example2_pvtol_leader ``precise`` diverges. The field
defaults of :class:`ControllerConfig` stay the paper's form."""
_FLAGS = ("disturbance_estimate", "heading_corrector")


class Mode(enum.IntEnum):
    """FormationStatus.mode constants."""

    NOMINAL = 0
    HYBRID = 1
    DEGRADED = 2
    HOLD = 3


class ControllerConfigError(ValueError):
    """A controller configuration that cannot work (bad gains, limits or neighbors)."""


class ControllerInputError(ValueError):
    """An own-motion sample that is non-finite or older than the previous step."""


class OffsetLike(Protocol):
    """An offset d_ij(t) in the world frame (``hetform_agent.offsets.Offset``)."""

    def evaluate(self, t: float) -> tuple[Vec2, Vec2, Vec2]:
        """(d, d', d'') at time t, each an (x, y) pair."""


@dataclass(frozen=True)
class ControllerConfig:
    """Gains, law, limits and neighbors of one agent.

    neighbors: j -> (w_ij > 0, d_ij); weights are renormalised over the neighbors in use.
    lambda_: lambda1 = lambda2 = lambda3 < 0 of Eq. (8). k1, k2, c: gains of Eqs. (21), (22),
    (25) / Remark 3. phi: width of the tanh boundary layer replacing sign().
    linear_law: 'remark3' (u1 = -k1 sat(z1) at all times, the default, docs/design.md#law-25)
    or 'paper' (Eq. (25), with the Remark 3 branch when |omega| < omega_min [rad/s]).
    control_period_s: nominal period; the filtered derivatives use derivative_tau_s
    (default: one period). link_timeout_s: hold time of a silent neighbor.
    actuator_min/max: physical input limits (Vehicle.actuator_names order), None = none.
    max_substep_s: RK4 substep of the heading ODE. vbar_x_floor_mps, omegabar_max_rad_s:
    guards of the first-order heading ODE.
    Sampling options (module docstring, docs/design.md#sampling-safe): switching ('tanh' | 'implicit';
    phi is unused by 'implicit', whose layer is k h), disturbance_estimate (bool),
    estimate_lowpass_s [s] (>= 0, 0 = none), heading_corrector (bool), accel_lowpass_s [s]
    (>= 0, 0 = none), implicit_periods (>= 1, the implicit term's horizon in control periods,
    1 = deadbeat). The defaults are the paper's form (preset ``paper``).
    Guidance (module docstring): guidance ('none' | 'los'); los_k_l [1/s] > 0, los_c_max [m/s] > 0,
    los_t_max > 0, los_k_i [1/s] >= 0, los_e_i [m] > 0, los_i_max [m] >= 0
    (:class:`hetform_agent.guidance.LosGains`).
    """

    neighbors: Mapping[int, tuple[float, OffsetLike]]
    lambda_: float = -1.0
    k1: float = 3.0
    k2: float = 3.0
    c: float = 3.0
    phi: float = 0.05
    linear_law: str = "remark3"
    omega_min: float = 0.1
    control_period_s: float = 0.01
    link_timeout_s: float = 0.03
    actuator_min: tuple[float, float] | None = None
    actuator_max: tuple[float, float] | None = None
    max_substep_s: float = HEADING_MAX_SUBSTEP_S
    derivative_tau_s: float | None = None
    vbar_x_floor_mps: float = VBAR_X_FLOOR_MPS
    omegabar_max_rad_s: float = OMEGABAR_MAX_RAD_S
    switching: str = "tanh"
    disturbance_estimate: bool = False
    estimate_lowpass_s: float = 0.0
    heading_corrector: bool = False
    accel_lowpass_s: float = 0.0
    implicit_periods: float = 1.0
    guidance: str = "none"
    los_k_l: float = LosGains.k_l
    los_c_max: float = LosGains.c_max
    los_t_max: float = LosGains.t_max
    los_k_i: float = LosGains.k_i
    los_e_i: float = LosGains.e_i
    los_i_max: float = LosGains.i_max

    def __post_init__(self) -> None:
        if not self.neighbors:
            raise ControllerConfigError("a controller needs at least one neighbor")
        for j, (weight, offset) in self.neighbors.items():
            if not (math.isfinite(weight) and weight > 0.0):
                raise ControllerConfigError(f"weight of neighbor {j} must be > 0, got {weight!r}")
            if not callable(getattr(offset, "evaluate", None)):
                raise ControllerConfigError(f"offset of neighbor {j} has no evaluate(t)")
        numbers = {f.name: getattr(self, f.name) for f in fields(self)
                   if f.name not in ("neighbors", "linear_law", "actuator_min", "actuator_max",
                                     "derivative_tau_s", "switching", "guidance") + _FLAGS}
        for name, value in numbers.items():
            if isinstance(value, bool) or not isinstance(value, numbers_abc.Real) or not math.isfinite(value):
                raise ControllerConfigError(f"{name} must be a finite number, got {value!r}")
        if not self.lambda_ < 0.0:
            raise ControllerConfigError(f"lambda_ must be < 0, got {self.lambda_!r}")
        for name in ("k1", "k2", "c", "phi", "control_period_s", "max_substep_s", "vbar_x_floor_mps",
                     "omegabar_max_rad_s"):
            if not numbers[name] > 0.0:
                raise ControllerConfigError(f"{name} must be > 0, got {numbers[name]!r}")
        if self.omega_min < 0.0 or self.link_timeout_s < 0.0:
            raise ControllerConfigError("omega_min and link_timeout_s must be >= 0")
        for name in ("estimate_lowpass_s", "accel_lowpass_s"):
            if numbers[name] < 0.0:
                raise ControllerConfigError(f"{name} must be >= 0, got {numbers[name]!r}")
        if not self.implicit_periods >= 1.0:
            raise ControllerConfigError(f"implicit_periods must be >= 1, got {self.implicit_periods!r}")
        for name in _FLAGS:
            if not isinstance(getattr(self, name), bool):
                raise ControllerConfigError(f"{name} must be true or false, got {getattr(self, name)!r}")
        if self.switching not in SWITCHING_KINDS:
            raise ControllerConfigError(
                f"switching must be one of {', '.join(SWITCHING_KINDS)}, got {self.switching!r}")
        if self.guidance not in GUIDANCE_KINDS:
            raise ControllerConfigError(
                f"guidance must be one of {', '.join(GUIDANCE_KINDS)}, got {self.guidance!r}")
        try:
            self.los_gains
        except GuidanceParameterError as err:
            raise ControllerConfigError(str(err)) from None
        if self.derivative_tau_s is not None and not (math.isfinite(self.derivative_tau_s)
                                                      and self.derivative_tau_s >= 0.0):
            raise ControllerConfigError(f"derivative_tau_s must be >= 0, got {self.derivative_tau_s!r}")
        if self.linear_law not in LINEAR_LAWS:
            raise ControllerConfigError(f"linear_law must be one of {', '.join(LINEAR_LAWS)}, got {self.linear_law!r}")
        for name in ("actuator_min", "actuator_max"):
            limit = getattr(self, name)
            if limit is not None and (len(limit) != 2 or not all(math.isfinite(v) for v in limit)):
                raise ControllerConfigError(f"{name} must be two finite numbers, got {limit!r}")
        if (self.actuator_min is not None and self.actuator_max is not None
                and any(lo > hi for lo, hi in zip(self.actuator_min, self.actuator_max))):
            raise ControllerConfigError(f"actuator_min {self.actuator_min} exceeds actuator_max {self.actuator_max}")

    @property
    def los_gains(self) -> LosGains:
        """The LOS gains (used when guidance is 'los')."""
        return LosGains(self.los_k_l, self.los_c_max, self.los_t_max, self.los_k_i, self.los_e_i, self.los_i_max)

    @property
    def filter_tau_s(self) -> float:
        """Time constant of the filtered derivatives [s]."""
        return self.control_period_s if self.derivative_tau_s is None else self.derivative_tau_s


class ControlOutput(NamedTuple):
    """One step's command and status (ControlInput and FormationStatus).

    tau1, tau2: generic inputs of model (1) actually commanded (after actuator limits);
    actuators: the same in physical inputs; formation_error: q_i - qbar_i in the world frame
    (x, y [m], wrapped theta - thetabar [rad]); z: Eq. (8); s: Eq. (22); mode: :class:`Mode`;
    neighbors_used / weights_used: the fusion's neighbors and renormalised weights;
    saturated: a limit clipped the command; rejected: samples rejected this step;
    thetabar, omegabar: the feasible trajectory (NaN in HOLD); neighbors_age_s: per neighbor
    used, the step time minus its sample's stamp [s] (a delay or a hold). A NamedTuple: the
    controller builds one every step.
    """

    tau1: float
    tau2: float
    actuators: tuple[float, float]
    formation_error: tuple[float, float, float]
    z: tuple[float, float, float]
    s: float
    mode: Mode
    neighbors_used: tuple[int, ...]
    weights_used: tuple[float, ...]
    saturated: bool
    rejected: int
    thetabar: float
    omegabar: float
    neighbors_age_s: tuple[float, ...] = ()


_NAN3 = (math.nan, math.nan, math.nan)


class FormationController:
    """The formation controller of agent i: Eqs. (6)-(8), (12)-(15), (21)-(22), (25) / Remark 3."""

    def __init__(self, vehicle: Vehicle, config: ControllerConfig) -> None:
        """:param vehicle: the own vehicle model (form (1) terms and the input map).
        :param config: gains, law, limits and neighbors.
        """
        self.vehicle = vehicle
        self.config = config
        self._offsets = {int(j): (float(w), offset) for j, (w, offset) in config.neighbors.items()}
        self._links = LinkBook(self._offsets, config.link_timeout_s)
        self._heading = FeasibleHeading(vehicle, config.max_substep_s, config.filter_tau_s,
                                        config.vbar_x_floor_mps, config.omegabar_max_rad_s,
                                        config.heading_corrector)
        self._psi_rate = FilteredDerivative(config.filter_tau_s)
        self._accelerations = AccelerationLowPass(config.accel_lowpass_s)
        # One estimate per actuated channel of (14): z1 with u1 (delta_x), z3 with u2 (delta_omega).
        self._estimates = ((DisturbanceEstimate(config.estimate_lowpass_s),
                            DisturbanceEstimate(config.estimate_lowpass_s))
                           if config.disturbance_estimate else None)
        self._guidance = (LosGuidance(config.los_gains) if config.guidance == "los" and acts_on(vehicle)
                          else None)
        self._heading_live = False
        self._t: float | None = None

    @property
    def rejected_total(self) -> dict[int, int]:
        """Neighbor samples rejected so far, by id."""
        return self._links.rejected_total

    @property
    def heading(self) -> HeadingState | None:
        """The feasible trajectory of the last step (None before the first or in HOLD)."""
        return self._heading.state if self._heading_live else None

    def step(self, own: Motion, samples: Mapping[int, NeighborSample]) -> ControlOutput:
        """Compute the command for the sample time ``own.t``.

        :param own: the own motion at t_k.
        :param samples: neighbor samples received since the last step, by id.
        :returns: the command and the status.
        :raises ControllerInputError: a non-finite own motion or a time before the last step.
        """
        if not all(map(math.isfinite, own)):
            raise ControllerInputError(f"own motion at t = {own.t!r} is not finite")
        if self._t is not None and own.t < self._t:
            raise ControllerInputError(f"own motion went back in time: {own.t!r} < {self._t!r}")
        h = 0.0 if self._t is None else own.t - self._t
        self._t = own.t
        links = self._links.update(own, samples)
        vehicle, cfg = self.vehicle, self.config
        in_use = self._accelerations.filter(links.samples, h) if cfg.accel_lowpass_s > 0.0 else links.samples
        if not in_use:
            self._heading_live = False
            tau1, tau2 = rest_inputs(vehicle, own.v_x, own.v_y, own.omega, own.heading, cfg.k1, cfg.k2, cfg.phi)
            return self._output(tau1, tau2, _NAN3, _NAN3, math.nan, Mode.HOLD, (), (), links.rejected,
                                math.nan, math.nan)

        f_x, f_y, f_omega = vehicle.generic_terms(own.v_x, own.v_y, own.omega, own.heading)
        terms = []
        for j, sample in in_use.items():
            weight, offset = self._offsets[j]
            d, d_dot, d_ddot = offset.evaluate(own.t)
            terms.append(FusionTerm(weight, sample, d, d_dot, d_ddot))
        fusion = fuse(own.heading, terms)
        c, s_h = math.cos(own.heading), math.sin(own.heading)
        e_x, e_y = fusion.e_b
        e_world = (c * e_x - s_h * e_y, s_h * e_x + c * e_y)
        estimates = self._estimates
        drive_dot, drive_ddot = self._ode_inputs(own, fusion.pbar_dot, fusion.pbar_ddot, e_world, h)
        if not self._heading_live:
            heading = self._heading.initialise(drive_dot, drive_ddot, own.heading)
            self._psi_rate = FilteredDerivative(cfg.filter_tau_s)
            if estimates is not None:
                for estimate in estimates:
                    estimate.reset()
            self._heading_live = True
        else:
            if links.changed:
                self._heading.reset_derivative()
                self._psi_rate.reset()
                if estimates is not None:
                    for estimate in estimates:
                        estimate.hold()
            heading = self._heading.advance(h, drive_dot, drive_ddot, continuous=not links.changed)
        if self._guidance is not None:
            heading = true_motion_state(heading, fusion.pbar_dot, fusion.pbar_ddot)

        lam = cfg.lambda_
        period = cfg.control_period_s
        z1, z2, z3 = error_z(own.v_x, own.v_y, own.omega, own.heading, fusion.e_b, heading, lam)
        drift1 = own.omega * z2  # z1' = omega z2 + u1 + delta_x, Eq. (14)
        dhat1, dhat3 = (estimates[0].update(z1, h), estimates[1].update(z3, h)) if estimates else (0.0, 0.0)
        u2 = u2_angular(z3, cfg.k2, cfg.phi, cfg.switching, period, dhat3, cfg.implicit_periods)
        tau2 = tau2_yaw(f_omega, vehicle.a_omega, own.omega, heading, lam, u2)
        psi_value = psi(own.v_x, own.v_y, own.omega, own.heading, f_y + vehicle.a_y * tau2, heading, lam)
        s = sliding_variable(z1, z2, own.omega, psi_value, cfg.c)
        hybrid = False
        if cfg.linear_law == "paper":
            # s(z1, z2, t) = -omega(t) z1 + Psi(t) + c z2: its explicit time derivative at fixed z
            # is -omega' z1 + Psi', with omega' measured and Psi' a filtered numerical derivative.
            psi_dot = self._psi_rate.update(psi_value, h)
            if abs(own.omega) >= cfg.omega_min:
                u1 = u1_sliding(z1, z2, own.omega, psi_value, s, -own.domega * z1 + psi_dot,
                                cfg.k1, cfg.c, cfg.phi, dhat1)
            else:
                hybrid = True
                u1 = u1_remark3(z1, cfg.k1, cfg.phi, cfg.switching, drift1, period, dhat1, cfg.implicit_periods)
        else:
            u1 = u1_remark3(z1, cfg.k1, cfg.phi, cfg.switching, drift1, period, dhat1, cfg.implicit_periods)
        tau1 = tau1_surge(f_x, own.v_x, own.v_y, own.omega, own.heading, heading, lam, u1)

        if len(fusion.neighbors) < len(self._offsets):
            mode = Mode.DEGRADED
        else:
            mode = Mode.HYBRID if hybrid else Mode.NOMINAL
        formation_error = (*e_world, wrap_angle(own.heading - heading.thetabar))
        out = self._output(tau1, tau2, formation_error, (z1, z2, z3), s, mode, fusion.neighbors,
                           fusion.weights, links.rejected, heading.thetabar, heading.omegabar,
                           tuple(links.ages[j] for j in fusion.neighbors))
        if estimates is not None:
            # Anti-windup: the estimate must see the inputs the plant got, not the clipped-off excess.
            estimates[0].applied(z1, drift1, u1 + (out.tau1 - tau1))
            estimates[1].applied(z3, 0.0, u2 + vehicle.a_omega * (out.tau2 - tau2))
        return out

    def _ode_inputs(self, own: Motion, pbar_dot: Vec2, pbar_ddot: Vec2, e_world: Vec2,
                    h: float) -> tuple[Vec2, Vec2]:
        """The inputs of ODE (7): pbar', pbar'' (guidance 'none') or the LOS corrected v_r, a_r.

        The LOS integral restarts with the feasible trajectory (first step, after HOLD).
        """
        guidance = self._guidance
        if guidance is None:
            return pbar_dot, pbar_ddot
        if not self._heading_live:
            guidance.reset()
        c, s = math.cos(own.heading), math.sin(own.heading)
        e_dot = (c * own.v_x - s * own.v_y - pbar_dot[0], s * own.v_x + c * own.v_y - pbar_dot[1])
        los = guidance.correct(h, pbar_dot, pbar_ddot, e_world, e_dot)
        return los.v_r, los.a_r

    def _output(self, tau1: float, tau2: float, formation_error: tuple[float, float, float],
                z: tuple[float, float, float], s: float, mode: Mode, neighbors: tuple[int, ...],
                weights: tuple[float, ...], rejected: int, thetabar: float, omegabar: float,
                ages: tuple[float, ...] = ()) -> ControlOutput:
        """Map (tau1, tau2) to physical inputs, apply the actuator limits and pack the output."""
        u_a, u_b = self.vehicle.to_physical(tau1, tau2)
        lo, hi = self.config.actuator_min, self.config.actuator_max
        clipped_a, clipped_b = u_a, u_b
        if lo is not None:
            clipped_a, clipped_b = max(clipped_a, lo[0]), max(clipped_b, lo[1])
        if hi is not None:
            clipped_a, clipped_b = min(clipped_a, hi[0]), min(clipped_b, hi[1])
        saturated = (clipped_a, clipped_b) != (u_a, u_b)
        if saturated:
            tau1, tau2 = self.vehicle.to_generic(clipped_a, clipped_b)
        return ControlOutput(tau1, tau2, (clipped_a, clipped_b), formation_error, z, s, mode, neighbors,
                             weights, saturated, rejected, thetabar, omegabar, ages)


def controller_preset(name: str) -> dict[str, object]:
    """The sampling options of a named preset, as :class:`ControllerConfig` keyword arguments.

    ``paper``: the paper's form, tanh(./phi) with no estimate and no corrector (phi is a gain:
    its rate-aware default is the scenario's, 0.05 at 100 Hz). ``precise``: deadbeat implicit
    switching, one-step disturbance estimate and heading corrector (docs/design.md#sampling-safe),
    which lower the sampled floor about tenfold with exact sensors. ``robust``: ``precise`` for
    noisy sensors: the neighbors' accelerations low-passed (0.1 s), the estimate low-passed
    (0.1 s) and the implicit horizon 4 periods, which keeps centimetres under the ``realistic``
    sensor noise at a cost in the noise-free floor (bench/accuracy.py). ``precise`` and ``robust``
    also turn on the LOS guidance (docs/guidance.md), which closes lateral errors without the
    formation turning; ``paper`` keeps ``guidance: none``. Every preset has the same LOS gains.

    :param name: a key of :data:`CONTROLLER_PRESETS`.
    :returns: a fresh dict of option fields.
    :raises ControllerConfigError: for an unknown name.
    """
    try:
        return dict(CONTROLLER_PRESETS[name])
    except KeyError:
        raise ControllerConfigError(
            f"unknown controller preset {name!r} (known: {', '.join(CONTROLLER_PRESETS)})") from None


__all__ = [
    "CONTROLLER_OPTIONS", "CONTROLLER_PRESETS", "DEFAULT_PRESET", "ControlOutput", "ControllerConfig",
    "ControllerConfigError",
    "ControllerInputError", "FormationController", "LINEAR_LAWS", "Mode", "controller_preset",
]
