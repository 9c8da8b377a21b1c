"""The feedback transformation of Eqs. (12)-(13), which turns model (1) into the error dynamics (14).

In (12) the paper's vbar_x, vbar_y inside cos(.)(vbar_x - omegabar vbar_y) + sin(.)(vbar_y +
omegabar vbar_x) are the time derivatives vbar_x', vbar_y' of the feasible body velocities:
with those, differentiating z1 of Eq. (8) along model (1) gives z1' = omega z2 + u1 + delta_x
exactly (and (13) gives z3' = u2 + delta_omega).
"""
from __future__ import annotations

import math

from .feasible_heading import HeadingState
from .error_transform import velocity_error


def tau1_surge(f_x: float, v_x: float, v_y: float, omega: float, theta: float, heading: HeadingState,
               lambda_: float, u1: float) -> float:
    """Surge input tau1 of Eq. (12).

    tau1 = -f_x + omega v_y + cos D (vbar_x' - omegabar vbar_y) + sin D (vbar_y' + omegabar vbar_x)
           + lambda ev_x + u1, with D = theta - thetabar and ev_x the surge velocity error.

    :param f_x: the own vehicle's f_x of model (1) at its state.
    :param v_x: own surge velocity [m/s].
    :param v_y: own sway velocity [m/s].
    :param omega: own yaw rate [rad/s].
    :param theta: own heading [rad].
    :param heading: the feasible trajectory at this sample.
    :param lambda_: lambda1 < 0.
    :param u1: the linear input (Eq. (25) or Remark 3).
    :returns: tau1.
    """
    delta = theta - heading.thetabar
    c, s = math.cos(delta), math.sin(delta)
    omegabar, vbar_x, vbar_y = heading.omegabar, heading.vbar_x, heading.vbar_y
    ev_x = velocity_error(v_x, v_y, delta, vbar_x, vbar_y)[0]
    return (-f_x + omega * v_y + c * (heading.vbar_x_dot - omegabar * vbar_y)
            + s * (heading.vbar_y_dot + omegabar * vbar_x) + lambda_ * ev_x + u1)


def tau2_yaw(f_omega: float, a_omega: float, omega: float, heading: HeadingState, lambda_: float,
             u2: float) -> float:
    """Yaw input tau2 of Eq. (13): [-f_omega + omegabar' + lambda (omega - omegabar) + u2] / a_omega.

    :param f_omega: the own vehicle's f_omega of model (1) at its state.
    :param a_omega: the vehicle's a_omega (nonzero).
    :param omega: own yaw rate [rad/s].
    :param heading: the feasible trajectory at this sample.
    :param lambda_: lambda3 < 0.
    :param u2: the angular input of Eq. (21).
    :returns: tau2.
    """
    return (-f_omega + heading.omegabar_dot + lambda_ * (omega - heading.omegabar) + u2) / a_omega
