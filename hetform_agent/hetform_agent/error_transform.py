"""The error transformation z of Eq. (8) and the interconnection term Psi of Eq. (15).

Both are computed from relative quantities only: the position error in the own body frame
e_b = R(theta)^T (p - pbar) (from the neighbor fusion, Eq. (6)) and the feasible trajectory
(thetabar, vbar, omegabar). With Delta = theta - thetabar,

    J(theta)^T (qdot - qbardot) = (v_x - cos D vbar_x - sin D vbar_y,
                                   v_y + sin D vbar_x - cos D vbar_y,
                                   omega - omegabar)

(the first two are the body velocity error ev). The body-frame form of Lambda (p - pbar) needs
lambda1 = lambda2, as the paper's examples use: R(theta)^T diag(l, l) (p - pbar) = l e_b. One
lambda serves all three channels here, as in Sec. 6 (lambda1 = lambda2 = lambda3 = -1).
"""
from __future__ import annotations

import math

from .common import Vec2
from .feasible_heading import HeadingState
from .paths import wrap_angle



def velocity_error(v_x: float, v_y: float, delta: float, vbar_x: float, vbar_y: float) -> Vec2:
    """Body velocity error ev = v - R(thetabar - theta) vbar, the first two rows of J^T (qdot - qbardot).

    :param v_x: own surge velocity [m/s].
    :param v_y: own sway velocity [m/s].
    :param delta: theta - thetabar [rad].
    :param vbar_x: feasible surge velocity [m/s].
    :param vbar_y: feasible sway velocity [m/s].
    :returns: (ev_x, ev_y) [m/s].
    """
    c, s = math.cos(delta), math.sin(delta)
    return (v_x - c * vbar_x - s * vbar_y, v_y + s * vbar_x - c * vbar_y)


def error_z(v_x: float, v_y: float, omega: float, theta: float, e_b: Vec2, heading: HeadingState,
            lambda_: float) -> tuple[float, float, float]:
    """The transformed error z = J(theta)^T [(qdot - qbardot) - Lambda (q - qbar)], Eq. (8).

    z1 = ev_x - lambda e_b,x;  z2 = ev_y - lambda e_b,y;
    z3 = (omega - omegabar) - lambda wrap(theta - thetabar).

    :param v_x: own surge velocity [m/s].
    :param v_y: own sway velocity [m/s].
    :param omega: own yaw rate [rad/s].
    :param theta: own heading [rad].
    :param e_b: R(theta)^T (p - pbar) [m].
    :param heading: the feasible trajectory at this sample.
    :param lambda_: lambda1 = lambda2 = lambda3 < 0.
    :returns: (z1, z2, z3).
    """
    delta = wrap_angle(theta - heading.thetabar)
    ev_x, ev_y = velocity_error(v_x, v_y, delta, heading.vbar_x, heading.vbar_y)
    return (ev_x - lambda_ * e_b[0], ev_y - lambda_ * e_b[1],
            (omega - heading.omegabar) - lambda_ * delta)


def psi(v_x: float, v_y: float, omega: float, theta: float, vdot_y: float, heading: HeadingState,
        lambda_: float) -> float:
    """Interconnection term Psi of Eq. (15).

    Psi = vdot_y + omega v_x + sin D (vbar_x' - omegabar vbar_y) - cos D (vbar_y' + omegabar vbar_x)
          - lambda ev_y, with vdot_y the nominal sway acceleration f_y + a_y tau2 (tau2 of (13))
    and vbar_x', vbar_y' the time derivatives of the feasible body velocities.

    :param v_x: own surge velocity [m/s].
    :param v_y: own sway velocity [m/s].
    :param omega: own yaw rate [rad/s].
    :param theta: own heading [rad].
    :param vdot_y: nominal sway acceleration f_y + a_y tau2 [m/s^2].
    :param heading: the feasible trajectory at this sample.
    :param lambda_: lambda2 < 0.
    :returns: Psi [m/s^2].
    """
    delta = theta - heading.thetabar
    c, s = math.cos(delta), math.sin(delta)
    omegabar, vbar_x, vbar_y = heading.omegabar, heading.vbar_x, heading.vbar_y
    ev_y = velocity_error(v_x, v_y, delta, vbar_x, vbar_y)[1]
    return (vdot_y + omega * v_x + s * (heading.vbar_x_dot - omegabar * vbar_y)
            - c * (heading.vbar_y_dot + omegabar * vbar_x) - lambda_ * ev_y)
