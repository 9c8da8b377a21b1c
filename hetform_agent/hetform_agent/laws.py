"""The sliding-mode laws of Sec. 4: sat, u2 Eq. (21), s Eq. (22), u1 Eq. (25) and Remark 3.

The discontinuous sign() of the paper is replaced by sat(x) = tanh(x/phi) (Sec. 6 uses
phi = 0.01 at 1 kHz; design-notes section 5: at a control period h the layer is discretely
unstable once h k / phi > 2, so phi is a parameter).
"""
from __future__ import annotations

import math


def sat(x: float, phi: float) -> float:
    """Smooth sign, tanh(x/phi), used for sign() in Eqs. (21) and (25) (Sec. 6).

    :param x: the switching variable.
    :param phi: boundary-layer width, > 0.
    :returns: a value in (-1, 1).
    """
    return math.tanh(x / phi)


def u2_angular(z3: float, k2: float, phi: float) -> float:
    """Angular input u2 = -k2 sat(z3), Eq. (21).

    :param z3: angular error of Eq. (8).
    :param k2: gain, > Delta_omega.
    :param phi: boundary-layer width.
    :returns: u2.
    """
    return -k2 * sat(z3, phi)


def sliding_variable(z1: float, z2: float, omega: float, psi: float, c: float) -> float:
    """Sliding variable s = -omega z1 + Psi + c z2, Eq. (22).

    :param z1: surge error of Eq. (8).
    :param z2: sway error of Eq. (8).
    :param omega: own yaw rate [rad/s].
    :param psi: the interconnection term Psi of Eq. (15).
    :param c: gain, > 0.
    :returns: s.
    """
    return -omega * z1 + psi + c * z2


def u1_remark3(z1: float, k1: float, phi: float) -> float:
    """Linear input of Remark 3, u1 = -k1 sat(z1) (the sliding variable s = z1).

    :param z1: surge error of Eq. (8).
    :param k1: gain, > Delta_x.
    :param phi: boundary-layer width.
    :returns: u1.
    """
    return -k1 * sat(z1, phi)


def u1_sliding(z1: float, z2: float, omega: float, psi: float, s: float, ds_dt: float,
               k1: float, c: float, phi: float) -> float:
    """Linear input of Eq. (25) with ds/dz1 = -omega and ds/dz2 = c (Eq. (22)).

    u1 = -omega z2 - (ds/dz1)^-1 [c (-omega z1 + Psi) + ds/dt + k1 sat(s)]
       = -omega z2 + [c (-omega z1 + Psi) + ds/dt + k1 sat(s)] / omega.
    Singular at omega = 0 (the caller switches to :func:`u1_remark3` below a threshold).

    :param z1: surge error of Eq. (8).
    :param z2: sway error of Eq. (8).
    :param omega: own yaw rate [rad/s], nonzero.
    :param psi: Psi of Eq. (15).
    :param s: the sliding variable of Eq. (22).
    :param ds_dt: the explicit time derivative of s at fixed (z1, z2).
    :param k1: gain satisfying Eq. (27).
    :param c: gain of Eq. (22).
    :param phi: boundary-layer width.
    :returns: u1.
    """
    return -omega * z2 + (c * (-omega * z1 + psi) + ds_dt + k1 * sat(s, phi)) / omega
