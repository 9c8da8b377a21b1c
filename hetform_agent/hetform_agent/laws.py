"""The sliding-mode laws of Sec. 4: sat, u2 Eq. (21), s Eq. (22), u1 Eq. (25) and Remark 3.

The discontinuous sign() of the paper is replaced by sat(x) = tanh(x/phi) (Sec. 6 uses
phi = 0.01 at 1 kHz; docs/design.md#boundary-layer: at a control period h the layer is discretely
unstable once h k / phi > 2, so phi is a parameter), or in u2 and the Remark 3 u1 by the
implicit projected term of :mod:`hetform_agent.switching` (docs/design.md#implicit-switching). Each input
can subtract a disturbance estimate dhat (:mod:`hetform_agent.disturbance_estimate`).
"""
from __future__ import annotations

import math

from .switching import switch


def sat(x: float, phi: float) -> float:
    """Smooth sign, tanh(x/phi), used for sign() in Eqs. (21) and (25) (Sec. 6).

    :param x: the switching variable.
    :param phi: boundary-layer width, > 0.
    :returns: a value in (-1, 1).
    """
    return math.tanh(x / phi)


def u2_angular(z3: float, k2: float, phi: float, switching: str = "tanh", h: float = 0.0,
               dhat: float = 0.0, periods: float = 1.0) -> float:
    """Angular input u2 = -dhat - k2 sign(z3), Eq. (21) (z3' = u2 + delta_omega, Eq. (14)).

    :param z3: angular error of Eq. (8).
    :param k2: gain, > Delta_omega.
    :param phi: boundary-layer width (``tanh``).
    :param switching: ``tanh`` (sign ~ tanh(./phi)) or ``implicit`` (k2 proj(z3 / (k2 h))).
    :param h: control period [s] (``implicit``).
    :param dhat: estimate of delta_omega (0: none).
    :param periods: horizon of the implicit term in control periods (1: deadbeat).
    :returns: u2.
    """
    return -dhat - switch(switching, z3, 0.0, k2, phi, h, periods)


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


def u1_remark3(z1: float, k1: float, phi: float, switching: str = "tanh", drift: float = 0.0,
               h: float = 0.0, dhat: float = 0.0, periods: float = 1.0) -> float:
    """Linear input of Remark 3, u1 = -dhat - k1 sign(z1) (the sliding variable s = z1).

    z1' = omega z2 + u1 + delta_x (Eq. (14)); the ``implicit`` term uses the predicted
    z1 + h omega z2, so ``drift`` is omega z2.

    :param z1: surge error of Eq. (8).
    :param k1: gain, > Delta_x.
    :param phi: boundary-layer width (``tanh``).
    :param switching: ``tanh`` or ``implicit`` (:func:`hetform_agent.switching.switch`).
    :param drift: omega z2 (``implicit``).
    :param h: control period [s] (``implicit``).
    :param dhat: estimate of delta_x (0: none).
    :param periods: horizon of the implicit term in control periods (1: deadbeat).
    :returns: u1.
    """
    return -dhat - switch(switching, z1, drift, k1, phi, h, periods)


def u1_sliding(z1: float, z2: float, omega: float, psi: float, s: float, ds_dt: float,
               k1: float, c: float, phi: float, dhat: float = 0.0) -> float:
    """Linear input of Eq. (25) with ds/dz1 = -omega and ds/dz2 = c (Eq. (22)).

    u1 = -omega z2 - (ds/dz1)^-1 [c (-omega z1 + Psi) + ds/dt + k1 sat(s)]
       = -omega z2 + [c (-omega z1 + Psi) + ds/dt + k1 sat(s)] / omega.
    Singular at omega = 0 (the caller switches to :func:`u1_remark3` below a threshold).
    delta_x enters z1' next to u1, so an estimate dhat of it is subtracted as in Remark 3; the
    switching on s stays tanh(s/phi).

    :param z1: surge error of Eq. (8).
    :param z2: sway error of Eq. (8).
    :param omega: own yaw rate [rad/s], nonzero.
    :param psi: Psi of Eq. (15).
    :param s: the sliding variable of Eq. (22).
    :param ds_dt: the explicit time derivative of s at fixed (z1, z2).
    :param k1: gain satisfying Eq. (27).
    :param c: gain of Eq. (22).
    :param phi: boundary-layer width.
    :param dhat: estimate of delta_x (0: none).
    :returns: u1.
    """
    return -dhat - omega * z2 + (c * (-omega * z1 + psi) + ds_dt + k1 * sat(s, phi)) / omega
