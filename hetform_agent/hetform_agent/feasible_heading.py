"""Feasible orientation trajectory thetabar(t): the ODE (7), integrated on-line.

With vbar = R(thetabar)^T pbar' (the desired motion in the feasible body frame) and
omegabar = thetabar', the body components change as

    vbar_x' = a_x_b + omegabar vbar_y,   vbar_y' = a_y_b - omegabar vbar_x,
    (a_x_b, a_y_b) = R(thetabar)^T pbar'',

and (7) asks that this motion obey the vehicle's sway equation:
vbar_y' = f_y(vbar, omegabar, thetabar) + (a_y/a_omega) [omegabar' - f_omega(vbar, omegabar, thetabar)].
Three cases (docs/design.md#heading-ode):

- a_y = 0 (diagonal vessel, Remark 2): first order. f_y is affine in omega, so
  a_y_b - omegabar vbar_x = f_y(omegabar) is solved for omegabar; singular at vbar_x = 0, so
  |vbar_x| is floored (0.1 m/s, sign kept) in the divisor and |omegabar| is clamped (10 rad/s).
- nonholonomic robot (v_y = d omega, f_y = d f_omega, a_y = d, a_omega = 1): (7) becomes
  d/dt (vbar_y - d omegabar) = 0; with the constant taken as 0, thetabar' = vbar_y / d.
- a_y != 0 otherwise (PVTOL, coupled vessel): second order,
  omegabar' = (a_omega/a_y) [vbar_y' - f_y] + f_omega, state (thetabar, omegabar).

Sampling: the ODE is integrated over each control period [t_k-1, t_k] at t_k, with RK4 substeps
of at most ``max_substep_s``. By default pbar'' is held at its value from the start of the period
(zero-order hold) and pbar' advanced consistently from it (pbar'(t) = pbar'_k-1 + (t - t_k-1)
pbar''_k-1). The vessel's ODE is stiff (d omegabar / d thetabar about -23 1/s for Eq. (29)), so
that hold leaves an O(h) bias in omegabar (about 4 mrad of heading at 100 Hz). The heading
corrector (docs/design.md#heading-corrector, ``corrector=True``) interpolates pbar'' linearly between
the two samples instead, pbar'(t) integrated from it, which makes the error O(h^2); it falls back
to the hold on the first period after :meth:`FeasibleHeading.initialise` and when the caller
says the inputs jumped (a link change). At the new sample the algebraic quantities (omegabar
in the first-order cases, vbar, vbar') are evaluated with the new pbar', pbar''.
"""
from __future__ import annotations

import math
from typing import Callable, NamedTuple

from .common import Vec2
from .filters import FilteredDerivative
from .rk4 import rk4_step as rk4
from .vehicles import Vehicle


VBAR_X_FLOOR_MPS = 0.1
"""Smallest |vbar_x| used as the divisor of the first-order heading ODE [m/s]."""
OMEGABAR_MAX_RAD_S = 10.0
"""Bound on |omegabar| [rad/s]."""
HEADING_MAX_SUBSTEP_S = 0.01
"""Default longest RK4 substep of ODE (7) [s]: one step per 100 Hz period. Its fastest rate,
d omegabar / d thetabar, is about -23 1/s (vessel Eq. (29)), so h |lambda| = 0.23 is not stiff
for RK4 (stability bound 2.8); 1 ms substeps change Example 1's RMS error by < 0.01 mm
(docs/realtime.md#substeps)."""
_TINY_MOTION = 1e-3
"""Below this norm pbar' (m/s) or pbar'' (m/s^2) gives no direction for thetabar(0)."""


class HeadingModelError(ValueError):
    """A vehicle model the feasible-heading ODE cannot handle."""


class HeadingState(NamedTuple):
    """The feasible trajectory at one sample.

    thetabar [rad], omegabar = thetabar' [rad/s], omegabar_dot [rad/s^2];
    vbar_x, vbar_y = R(thetabar)^T pbar' [m/s] and their time derivatives [m/s^2].
    A NamedTuple: the ODE returns one every step.
    """

    thetabar: float
    omegabar: float
    omegabar_dot: float
    vbar_x: float
    vbar_y: float
    vbar_x_dot: float
    vbar_y_dot: float


def body_components(thetabar: float, x: float, y: float) -> Vec2:
    """R(thetabar)^T (x, y): a world vector in the feasible body frame.

    :param thetabar: the frame's heading [rad].
    :param x: world x component.
    :param y: world y component.
    :returns: (forward, left) components.
    """
    c, s = math.cos(thetabar), math.sin(thetabar)
    return (c * x + s * y, -s * x + c * y)


def _clamp(value: float, bound: float) -> float:
    """value limited to [-bound, bound] (bound for a NaN value, as max(-bound, min(bound, value)))."""
    # The comparisons of min() and max() written out: the builtins' call overhead dominated.
    low = value if value < bound else bound
    return low if low > -bound else -bound


def omegabar_first_order(vehicle: Vehicle, thetabar: float, pbar_dot: Vec2, pbar_ddot: Vec2,
                         vbar_x_floor: float = VBAR_X_FLOOR_MPS,
                         omegabar_max: float = OMEGABAR_MAX_RAD_S) -> float:
    """omegabar of the first-order ODE (7) with a_y = 0 (Remark 2).

    a_y_b - omegabar vbar_x = f_y(vbar_x, vbar_y, omegabar, thetabar) with f_y = f0 + f1 omegabar
    (``Vehicle.sway_terms``) gives omegabar = (a_y_b - f0) / (vbar_x + f1); the
    divisor uses vbar_x with |vbar_x| floored at ``vbar_x_floor`` (sign kept).

    :param vehicle: a kind with a_y = 0 and f_y affine in omega.
    :param thetabar: feasible heading [rad].
    :param pbar_dot: world pbar' [m/s].
    :param pbar_ddot: world pbar'' [m/s^2].
    :param vbar_x_floor: smallest |vbar_x| in the divisor [m/s].
    :param omegabar_max: bound on |omegabar| [rad/s].
    :returns: omegabar [rad/s].
    """
    c, s = math.cos(thetabar), math.sin(thetabar)
    vbar_x = c * pbar_dot[0] + s * pbar_dot[1]
    vbar_y = -s * pbar_dot[0] + c * pbar_dot[1]
    a_y_b = -s * pbar_ddot[0] + c * pbar_ddot[1]
    f0, f1 = vehicle.sway_terms(vbar_x, vbar_y, thetabar)
    if abs(vbar_x) >= vbar_x_floor:
        divisor = vbar_x + f1
    else:
        v_div = math.copysign(vbar_x_floor, vbar_x)
        divisor = v_div + vehicle.sway_terms(v_div, vbar_y, thetabar)[1]
    if divisor == 0.0:
        return 0.0
    return _clamp((a_y_b - f0) / divisor, omegabar_max)


def omegabar_nonholonomic(lever: float, thetabar: float, pbar_dot: Vec2,
                          omegabar_max: float = OMEGABAR_MAX_RAD_S) -> float:
    """omegabar = vbar_y / d, the robot's ODE (7) with d/dt (vbar_y - d omegabar) = 0 and constant 0.

    :param lever: d of the constraint v_y = d omega [m], > 0.
    :param thetabar: feasible heading [rad].
    :param pbar_dot: world pbar' [m/s].
    :param omegabar_max: bound on |omegabar| [rad/s].
    :returns: omegabar [rad/s].
    """
    vbar_y = -math.sin(thetabar) * pbar_dot[0] + math.cos(thetabar) * pbar_dot[1]
    return _clamp(vbar_y / lever, omegabar_max)


def omegabar_rate_second_order(vehicle: Vehicle, thetabar: float, omegabar: float, pbar_dot: Vec2,
                               pbar_ddot: Vec2) -> float:
    """omegabar' = (a_omega/a_y) [vbar_y' - f_y] + f_omega, ODE (7) for a_y != 0.

    vbar_y' = a_y_b - omegabar vbar_x; f_y, f_omega at (vbar_x, vbar_y, omegabar, thetabar).

    :param vehicle: a kind with a_y != 0.
    :param thetabar: feasible heading [rad].
    :param omegabar: feasible yaw rate [rad/s].
    :param pbar_dot: world pbar' [m/s].
    :param pbar_ddot: world pbar'' [m/s^2].
    :returns: omegabar' [rad/s^2].
    """
    c, s = math.cos(thetabar), math.sin(thetabar)
    vbar_x = c * pbar_dot[0] + s * pbar_dot[1]
    vbar_y = -s * pbar_dot[0] + c * pbar_dot[1]
    a_y_b = -s * pbar_ddot[0] + c * pbar_ddot[1]
    _, f_y, f_omega = vehicle.generic_terms(vbar_x, vbar_y, omegabar, thetabar)
    return vehicle.a_omega / vehicle.a_y * (a_y_b - omegabar * vbar_x - f_y) + f_omega


def initial_thetabar(pbar_dot: Vec2, pbar_ddot: Vec2, fallback: float) -> float:
    """thetabar(0): along the desired velocity pbar', else along pbar'', else ``fallback``.

    A direction is used once its vector is longer than 1e-3 (m/s or m/s^2).

    :param pbar_dot: world pbar' [m/s].
    :param pbar_ddot: world pbar'' [m/s^2].
    :param fallback: heading to use when the desired motion gives none (the own heading).
    :returns: the initial feasible heading [rad].
    """
    for x, y in (pbar_dot, pbar_ddot):
        if math.hypot(x, y) > _TINY_MOTION:
            return math.atan2(y, x)
    return fallback


class FeasibleHeading:
    """On-line integrator of ODE (7) for one vehicle, with omegabar' for the feedback (13).

    omegabar' is exact from the ODE for the second-order kinds and for the robot
    (omegabar' = vbar_y'/d); for the first-order vessel omegabar is algebraic in pbar'' so its
    derivative needs the jerk: it is a filtered numerical derivative (docs/design.md#filtered-derivatives),
    which :meth:`reset_derivative` re-seats on a link change.

    ``order`` is 1 (thetabar is the state) or 2 (thetabar and omegabar); ``state`` the
    trajectory at the last sample.
    """

    def __init__(self, vehicle: Vehicle, max_substep_s: float = HEADING_MAX_SUBSTEP_S, derivative_tau_s: float = 0.01,
                 vbar_x_floor: float = VBAR_X_FLOOR_MPS, omegabar_max: float = OMEGABAR_MAX_RAD_S,
                 corrector: bool = False) -> None:
        """:param vehicle: the own vehicle model.
        :param max_substep_s: longest RK4 substep [s], > 0.
        :param derivative_tau_s: time constant of the omegabar' filter (first-order vessel) [s].
        :param vbar_x_floor: smallest |vbar_x| in the first-order divisor [m/s].
        :param omegabar_max: bound on |omegabar| [rad/s].
        :param corrector: interpolate pbar'' linearly over each period (docs/design.md#heading-corrector)
            instead of holding it.
        """
        if not max_substep_s > 0.0:
            raise HeadingModelError(f"max_substep_s must be > 0, got {max_substep_s!r}")
        self._vehicle = vehicle
        self._max_substep_s = float(max_substep_s)
        self._vbar_x_floor = float(vbar_x_floor)
        self._omegabar_max = float(omegabar_max)
        lever = vehicle.nonholonomic_lever
        self._lever = lever
        if lever is not None:
            self.order = 1
        elif vehicle.a_y == 0.0:
            _require_affine_in_omega(vehicle)
            self.order = 1
        else:
            self.order = 2
        self._rate = self._first_order_rate() if self.order == 1 else None
        self._derivative_tau_s = float(derivative_tau_s)
        self._omegabar_filter = FilteredDerivative(derivative_tau_s)
        self._thetabar = 0.0
        self._omegabar = 0.0
        self._inputs: tuple[Vec2, Vec2] | None = None
        self._corrector = bool(corrector)
        self._interpolable = False
        self.state: HeadingState | None = None

    def _first_order_rate(self) -> Callable[[float, Vec2, Vec2], float]:
        """thetabar' = omegabar(thetabar, pbar', pbar'') of the first-order kinds."""
        if self._lever is not None:
            lever, bound = self._lever, self._omegabar_max
            return lambda thetabar, pd, pdd: omegabar_nonholonomic(lever, thetabar, pd, bound)
        vehicle, floor, bound = self._vehicle, self._vbar_x_floor, self._omegabar_max
        return lambda thetabar, pd, pdd: omegabar_first_order(vehicle, thetabar, pd, pdd, floor, bound)

    def initialise(self, pbar_dot: Vec2, pbar_ddot: Vec2, fallback_heading: float,
                   thetabar0: float | None = None) -> HeadingState:
        """Start the trajectory at the current sample.

        :param pbar_dot: world pbar' now [m/s].
        :param pbar_ddot: world pbar'' now [m/s^2].
        :param fallback_heading: used by :func:`initial_thetabar` when the desired motion is tiny.
        :param thetabar0: an explicit thetabar(0) instead of :func:`initial_thetabar`.
        :returns: the feasible trajectory now (omegabar(0) = 0 for second-order kinds).
        """
        self._thetabar = initial_thetabar(pbar_dot, pbar_ddot, fallback_heading) if thetabar0 is None else thetabar0
        self._omegabar = 0.0
        self._omegabar_filter = FilteredDerivative(self._derivative_tau_s)
        self._interpolable = False
        return self._evaluate(pbar_dot, pbar_ddot)

    def reset_derivative(self) -> None:
        """Re-seat the filtered omegabar' without a kick (call when the link set changes)."""
        self._omegabar_filter.reset()

    def advance(self, h: float, pbar_dot: Vec2, pbar_ddot: Vec2, continuous: bool = True) -> HeadingState:
        """Integrate ODE (7) over the last period of length h and evaluate at the new sample.

        :param h: time since the previous sample [s]; h <= 0 only re-evaluates.
        :param pbar_dot: world pbar' at the new sample [m/s].
        :param pbar_ddot: world pbar'' at the new sample [m/s^2].
        :param continuous: False when pbar'' jumped since the last sample (a link change): the
            corrector then holds pbar'' over this period instead of interpolating.
        :returns: the feasible trajectory at the new sample.
        :raises HeadingModelError: before :meth:`initialise`.
        """
        if self._inputs is None:
            raise HeadingModelError("the feasible heading must be initialised before it is advanced")
        if h > 0.0:
            pd0, pdd0 = self._inputs
            if self._corrector and self._interpolable and continuous:
                jerk = ((pbar_ddot[0] - pdd0[0]) / h, (pbar_ddot[1] - pdd0[1]) / h)
            else:
                jerk = (0.0, 0.0)
            n = max(1, math.ceil(h / self._max_substep_s - 1e-9))
            if self._rate is not None:  # first order
                self._thetabar = _rk4_first_order(self._rate, self._thetabar, pd0, pdd0, jerk, h, n)
            else:
                self._thetabar, self._omegabar = _rk4_second_order(
                    self._vehicle, self._thetabar, self._omegabar, pd0, pdd0, jerk, h, n, self._omegabar_max)
            self._interpolable = True
        return self._evaluate(pbar_dot, pbar_ddot, h)

    def _evaluate(self, pbar_dot: Vec2, pbar_ddot: Vec2, h: float = 0.0) -> HeadingState:
        self._inputs = (pbar_dot, pbar_ddot)
        thetabar = self._thetabar
        vbar_x, vbar_y = body_components(thetabar, *pbar_dot)
        a_x_b, a_y_b = body_components(thetabar, *pbar_ddot)
        if self._rate is None:  # second order
            omegabar = self._omegabar
            omegabar_dot = omegabar_rate_second_order(self._vehicle, thetabar, omegabar, pbar_dot, pbar_ddot)
        else:
            omegabar = self._rate(thetabar, pbar_dot, pbar_ddot)
            if self._lever is not None:
                omegabar_dot = (a_y_b - omegabar * vbar_x) / self._lever
            else:
                omegabar_dot = self._omegabar_filter.update(omegabar, h)
        self.state = HeadingState(thetabar, omegabar, omegabar_dot, vbar_x, vbar_y,
                                  a_x_b + omegabar * vbar_y, a_y_b - omegabar * vbar_x)
        return self.state


def _require_affine_in_omega(vehicle: Vehicle) -> None:
    """The first-order solve needs f_y affine in omega; check it at a generic point."""
    samples = [vehicle.generic_terms(1.3, 0.4, w, 0.3)[1] for w in (0.0, 1.0, 2.0)]
    curvature = samples[2] - 2.0 * samples[1] + samples[0]
    if abs(curvature) > 1e-9 * (1.0 + max(abs(v) for v in samples)):
        raise HeadingModelError(
            f"{vehicle.kind}: a_y = 0 needs f_y affine in omega for the first-order heading ODE (7)")


def _motion_at(pd0: Vec2, pdd0: Vec2, jerk: Vec2, t: float) -> tuple[Vec2, Vec2]:
    """pbar'(t), pbar''(t) at t after the sample, with pbar'' = pdd0 + t jerk (jerk 0: hold)."""
    ax, ay = pdd0[0] + t * jerk[0], pdd0[1] + t * jerk[1]
    return ((pd0[0] + 0.5 * t * (pdd0[0] + ax), pd0[1] + 0.5 * t * (pdd0[1] + ay)), (ax, ay))


_Stages = tuple[tuple[Vec2, Vec2], tuple[Vec2, Vec2], tuple[Vec2, Vec2]]


def _stage_motions(pd0: Vec2, pdd0: Vec2, jerk: Vec2, h: float, n: int) -> list[_Stages]:
    """(start, midpoint, end) of pbar', pbar'' for each of n substeps of h (a substep's end is the next's start)."""
    step = h / n
    stages: list[_Stages] = []
    start = (pd0, pdd0)
    for i in range(n):
        t = i * step
        mid = _motion_at(pd0, pdd0, jerk, t + 0.5 * step)
        end = _motion_at(pd0, pdd0, jerk, t + step)
        stages.append((start, mid, end))
        start = end
    return stages


def _rk4_first_order(rate: Callable[[float, Vec2, Vec2], float], thetabar: float, pd0: Vec2, pdd0: Vec2,
                     jerk: Vec2, h: float, n: int) -> float:
    """n RK4 substeps of thetabar' = rate(thetabar, pbar'(t), pbar''(t)) over h."""
    step = h / n
    for motions in _stage_motions(pd0, pdd0, jerk, h, n):
        thetabar = rk4(lambda stage, y: (rate(y[0], *motions[stage]),), (thetabar,), step)[0]
    return thetabar


def _rk4_second_order(vehicle: Vehicle, thetabar: float, omegabar: float, pd0: Vec2, pdd0: Vec2, jerk: Vec2,
                      h: float, n: int, omegabar_max: float) -> tuple[float, float]:
    """n RK4 substeps of (thetabar, omegabar)' = (omegabar, ODE (7)) over h."""
    step = h / n
    rate = omegabar_rate_second_order
    for motions in _stage_motions(pd0, pdd0, jerk, h, n):
        thetabar, omegabar = rk4(lambda stage, y: (y[1], rate(vehicle, y[0], y[1], *motions[stage])),
                                 (thetabar, omegabar), step)
        omegabar = _clamp(omegabar, omegabar_max)
    return thetabar, omegabar
