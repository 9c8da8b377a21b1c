"""Line-of-sight (LOS) guidance: a bounded lateral correction of the velocity that drives ODE (7).

The paper's feasible heading thetabar depends on pbar', pbar'' only, so once z1, z3 -> 0 the
lateral error decays only through the turning of the formation (docs/guidance.md). LOS steers
the heading towards the desired point instead: with U = |pbar'|, n = R(+90 deg) pbar' / U (the
left normal of the desired velocity), e = p - pbar and e_n = n . e,

    c_lim(U) = c_max t_max U / sqrt((t_max U)^2 + c_max^2)    (a smooth min of c_max and t_max U)
    sigma(eta) = k_l eta / sqrt(1 + (k_l eta / c_lim)^2),    eta = e_n + k_i I,
    c = -sigma n,    I' = e_n / (1 + (e_n / e_I)^2),    |k_i I| <= I_max,

and ODE (7) is driven by v_r = pbar' + c and a_r = pbar'' + c' (c' analytic, from pbar'' and the
velocity error e' = p' - pbar': no jerk). The corrected heading theta_c, omega_c, omega_c' replace
thetabar, omegabar, omegabar' in z3 of Eq. (8) and in the angular transformation (13); z1, z2 of
Eq. (8), the surge transformation (12) and Psi (15) keep the true pbar', pbar''
(:func:`true_motion_state`). Properties: c = 0 at U = 0, c is normal to pbar' so |v_r| >= U (it
never reverses the desired direction), the LOS angle atan(sigma / U) <= atan(t_max), and the
look-ahead distance is U / k_l. This is beyond the paper: Theorem 1 does not cover it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from .common import Vec2
from .feasible_heading import HeadingState, body_components
from .vehicles import Vehicle

GUIDANCE_KINDS = ("none", "los")
"""``guidance`` option: ``none`` (the paper's ODE (7)) or ``los`` (this module)."""
_REST_SPEED_MPS = 1e-3
"""Below this desired speed pbar' gives no direction: no correction (the feasible heading's own
threshold for a direction, ``feasible_heading._TINY_MOTION``)."""


def acts_on(vehicle: Vehicle) -> bool:
    """Whether ``guidance: los`` corrects this vehicle: the kinds with a first-order ODE (7).

    The diagonal vessel (a_y = 0) and the robot are; the coupled vessel and the PVTOL (second-order
    ODE (7)) are not: their ODE amplifies c' by a_omega / a_y and loses the heading (measured in
    docs/guidance.md), so they keep the paper's ODE (7) under ``los``.

    :param vehicle: the own vehicle model.
    :returns: True for the kinds LOS guidance acts on.
    """
    return vehicle.nonholonomic_lever is not None or vehicle.a_y == 0.0


class GuidanceParameterError(ValueError):
    """LOS gains that cannot work (not finite, or out of range)."""


@dataclass(frozen=True)
class LosGains:
    """Gains of the LOS correction.

    k_l [1/s] > 0: lateral gain (the decay rate of small lateral errors, look-ahead U / k_l);
    c_max [m/s] > 0: largest lateral correction speed; t_max > 0: tangent of the largest LOS
    angle; k_i [1/s] >= 0: integral gain (0: no integral); e_I [m] > 0: the integrand's gate
    (errors well above it are not integrated); I_max [m] >= 0: bound on |k_i I|.
    """

    k_l: float = 0.5
    c_max: float = 0.5
    t_max: float = 1.0
    k_i: float = 0.0
    e_i: float = 0.1
    i_max: float = 1.0

    def __post_init__(self) -> None:
        for name in ("k_l", "c_max", "t_max", "k_i", "e_i", "i_max"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise GuidanceParameterError(f"los_{name} must be a finite number, got {value!r}")
        for name in ("k_l", "c_max", "t_max", "e_i"):
            if not getattr(self, name) > 0.0:
                raise GuidanceParameterError(f"los_{name} must be > 0, got {getattr(self, name)!r}")
        for name in ("k_i", "i_max"):
            if getattr(self, name) < 0.0:
                raise GuidanceParameterError(f"los_{name} must be >= 0, got {getattr(self, name)!r}")


class LosCorrection(NamedTuple):
    """One evaluation of the correction.

    c, c_dot: the world correction and its time derivative [m/s, m/s^2]; v_r = pbar' + c and
    a_r = pbar'' + c' drive ODE (7); e_n: the lateral error [m]; integrand: I' [m].
    A NamedTuple: the guidance returns one every step.
    """

    c: Vec2
    c_dot: Vec2
    v_r: Vec2
    a_r: Vec2
    e_n: float
    integrand: float


def correction_limit(speed: float, gains: LosGains) -> tuple[float, float]:
    """c_lim(U) = c_max t_max U / sqrt((t_max U)^2 + c_max^2) and dc_lim/dU.

    :param speed: U = |pbar'| [m/s], >= 0.
    :param gains: the LOS gains.
    :returns: (c_lim [m/s], dc_lim/dU [-]).
    """
    a, b = gains.t_max, gains.c_max
    root = math.sqrt((a * speed) ** 2 + b * b)
    return b * a * speed / root, a * b ** 3 / root ** 3


def lateral_speed(eta: float, limit: float, k_l: float) -> tuple[float, float, float]:
    """sigma(eta) = k_l eta / sqrt(1 + (k_l eta / c_lim)^2) and its partial derivatives.

    :param eta: the (integral-augmented) lateral error [m].
    :param limit: c_lim > 0 [m/s].
    :param k_l: lateral gain [1/s].
    :returns: (sigma [m/s], d sigma / d eta [1/s], d sigma / d c_lim [-]); |sigma| < c_lim.
    """
    q2 = (k_l * eta / limit) ** 2
    root = math.sqrt(1.0 + q2)
    sigma = k_l * eta / root
    return sigma, k_l / root ** 3, sigma * q2 / (limit * (1.0 + q2))


def integrand(e_n: float, e_i: float) -> float:
    """I' = e_n / (1 + (e_n / e_I)^2): integrates small lateral errors only (at most e_I / 2).

    :param e_n: lateral error [m].
    :param e_i: the gate e_I [m], > 0.
    :returns: I' [m].
    """
    return e_n / (1.0 + (e_n / e_i) ** 2)


def los_correction(pbar_dot: Vec2, pbar_ddot: Vec2, e: Vec2, e_dot: Vec2, gains: LosGains,
                   integral: float = 0.0) -> LosCorrection:
    """The LOS correction c, c' and the corrected inputs v_r, a_r of ODE (7).

    c' = -sigma' n - sigma n', with n' = R(+90 deg) (pbar'' - t U') / U, U' = t . pbar''
    (t = pbar' / U), e_n' = n' . e + n . e' and sigma' = (d sigma / d eta) eta'
    + (d sigma / d c_lim) c_lim'(U) U'. The integral term counts in eta' only while it is inside
    its bound (a clipped integral is constant).

    :param pbar_dot: world pbar' [m/s].
    :param pbar_ddot: world pbar'' [m/s^2].
    :param e: world position error p - pbar [m].
    :param e_dot: world velocity error p' - pbar' [m/s].
    :param gains: the LOS gains.
    :param integral: the integral state I [m].
    :returns: the correction; zero when U is below 1e-3 m/s (no correction at rest).
    """
    speed = math.hypot(*pbar_dot)
    if speed < _REST_SPEED_MPS:
        return LosCorrection((0.0, 0.0), (0.0, 0.0), pbar_dot, pbar_ddot, 0.0, 0.0)
    t_x, t_y = pbar_dot[0] / speed, pbar_dot[1] / speed
    n_x, n_y = -t_y, t_x
    speed_dot = t_x * pbar_ddot[0] + t_y * pbar_ddot[1]
    # t' = (pbar'' - t U') / U, and n' = R(+90 deg) t'.
    tp_x, tp_y = (pbar_ddot[0] - t_x * speed_dot) / speed, (pbar_ddot[1] - t_y * speed_dot) / speed
    np_x, np_y = -tp_y, tp_x
    e_n = n_x * e[0] + n_y * e[1]
    e_n_dot = np_x * e[0] + np_y * e[1] + n_x * e_dot[0] + n_y * e_dot[1]
    rate = integrand(e_n, gains.e_i)
    held = gains.k_i * integral
    if abs(held) >= gains.i_max:
        held = math.copysign(gains.i_max, held)
        eta_dot = e_n_dot
    else:
        eta_dot = e_n_dot + gains.k_i * rate
    limit, limit_slope = correction_limit(speed, gains)
    sigma, d_eta, d_limit = lateral_speed(e_n + held, limit, gains.k_l)
    sigma_dot = d_eta * eta_dot + d_limit * limit_slope * speed_dot
    c = (-sigma * n_x, -sigma * n_y)
    c_dot = (-sigma_dot * n_x - sigma * np_x, -sigma_dot * n_y - sigma * np_y)
    return LosCorrection(c, c_dot, (pbar_dot[0] + c[0], pbar_dot[1] + c[1]),
                         (pbar_ddot[0] + c_dot[0], pbar_ddot[1] + c_dot[1]), e_n, rate)


class LosGuidance:
    """The LOS correction with its integral state, one per controller.

    Each control step: :meth:`correct` with the fused desired motion and the errors, then the
    returned v_r, a_r drive ODE (7). :meth:`reset` on a restarted feasible trajectory.
    """

    def __init__(self, gains: LosGains) -> None:
        """:param gains: the LOS gains (k_i = 0: no integral)."""
        self.gains = gains
        self.integral = 0.0

    def reset(self) -> None:
        """Start over with I = 0."""
        self.integral = 0.0

    def correct(self, h: float, pbar_dot: Vec2, pbar_ddot: Vec2, e: Vec2, e_dot: Vec2) -> LosCorrection:
        """The correction at this sample; then I advances by h I' (explicit Euler, clipped).

        :param h: time to the next sample, taken as the last period [s] (0 on the first step).
        :param pbar_dot: world pbar' [m/s].
        :param pbar_ddot: world pbar'' [m/s^2].
        :param e: world p - pbar [m].
        :param e_dot: world p' - pbar' [m/s].
        :returns: :func:`los_correction` at the current integral.
        """
        gains = self.gains
        out = los_correction(pbar_dot, pbar_ddot, e, e_dot, gains, self.integral)
        if gains.k_i > 0.0 and h > 0.0:
            bound = gains.i_max / gains.k_i
            self.integral = max(-bound, min(bound, self.integral + h * out.integrand))
        return out


def true_motion_state(corrected: HeadingState, pbar_dot: Vec2, pbar_ddot: Vec2) -> HeadingState:
    """The corrected heading with the true desired motion, for Eqs. (8), (12), (15).

    theta_c, omega_c, omega_c' are kept (z3 of Eq. (8) and Eq. (13) use them); vbar and its
    derivatives are recomputed from the true pbar', pbar'' in the theta_c frame, so that z1, z2
    of Eq. (8), tau1 of Eq. (12) and Psi of Eq. (15), which depend on the frame only through
    R(theta)^T pbar' and R(theta)^T pbar'', are exactly the paper's.

    :param corrected: the feasible trajectory of ODE (7) driven by v_r, a_r.
    :param pbar_dot: the true world pbar' [m/s].
    :param pbar_ddot: the true world pbar'' [m/s^2].
    :returns: the state to use in the error transform and the feedback transformation.
    """
    theta, omega = corrected.thetabar, corrected.omegabar
    vbar_x, vbar_y = body_components(theta, *pbar_dot)
    a_x, a_y = body_components(theta, *pbar_ddot)
    return HeadingState(theta, omega, corrected.omegabar_dot, vbar_x, vbar_y,
                        a_x + omega * vbar_y, a_y - omega * vbar_x)


__all__ = ["GUIDANCE_KINDS", "acts_on", "GuidanceParameterError", "LosCorrection", "LosGains", "LosGuidance",
           "correction_limit", "integrand", "lateral_speed", "los_correction", "true_motion_state"]
