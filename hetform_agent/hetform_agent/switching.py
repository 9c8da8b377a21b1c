"""Switching terms for the sign() of Eqs. (21) and (25) / Remark 3 under sampling.

The paper replaces sign() by tanh(./phi) (Sec. 6, :func:`hetform_agent.laws.sat`). Sampled at
period h that layer is discretely unstable once h k / phi > 2, and a stable phi leaves a floor of
about phi Delta / k (docs/design.md#boundary-layer). The implicit (projected) term
(docs/design.md#implicit-switching) is the sampled form of k sign(z) for a channel z' = a + u + d (a the known drift):
with the predicted value zp = z + h a,

    u = -dhat - k proj(zp / (k h)),   proj(x) = max(-1, min(1, x)),

so u = -dhat - zp / h inside the layer |zp| <= k h (the next sample lands on z = h (d - dhat):
deadbeat) and u = -dhat - k sign(zp) outside it (the paper's reaching law, never chattering).
Deadbeat is gain 1/h on the measured z, which noisy sensors do not afford; with a horizon of
n >= 1 periods, u = -dhat - k proj(zp / (k n h)), the predicted error is removed at the rate
1/(n h) instead (n = 1: deadbeat).
"""
from __future__ import annotations

import math

SWITCHING_KINDS = ("tanh", "implicit")
"""``tanh``: the paper's tanh(./phi); ``implicit``: the projected term of docs/design.md#implicit-switching."""


class SwitchingError(ValueError):
    """A switching term asked for with a non-positive gain, width or period."""


def proj(x: float) -> float:
    """Projection onto [-1, 1], the set-valued sign() made single-valued (docs/design.md#implicit-switching).

    :param x: any number.
    :returns: max(-1, min(1, x)).
    """
    return max(-1.0, min(1.0, x))


def predicted(z: float, drift: float, h: float) -> float:
    """zp = z + h a: where z' = a + u + d would go over one period without input or disturbance.

    For z3 of Eq. (14) a = 0; for z1 a = omega z2.

    :param z: the channel's value at the sample.
    :param drift: its known drift a at the sample.
    :param h: control period [s].
    :returns: zp.
    """
    return z + h * drift


def implicit_switch(zp: float, k: float, horizon_s: float) -> float:
    """The implicit switching term k proj(zp / (k T)) that replaces k sign(z) (docs/design.md#implicit-switching).

    :param zp: the predicted value of the channel (:func:`predicted`).
    :param k: switching gain, > the disturbance bound (k1 or k2 of Eqs. (21), (27)).
    :param horizon_s: T, the time over which the predicted error is removed: the control period
        h for deadbeat, a multiple of it to lower the gain 1/T on noise [s].
    :returns: a value in [-k, k]; zp / T inside the layer |zp| <= k T.
    :raises SwitchingError: for k <= 0 or T <= 0.
    """
    if not (k > 0.0 and horizon_s > 0.0):
        raise SwitchingError(f"implicit switching needs k > 0 and a horizon > 0, got k = {k!r}, T = {horizon_s!r}")
    return k * proj(zp / (k * horizon_s))


def switch(kind: str, z: float, drift: float, k: float, phi: float, h: float, periods: float = 1.0) -> float:
    """The term k sign(z) of a law, in the chosen sampled form.

    :param kind: ``tanh`` (k tanh(z/phi), Sec. 6) or ``implicit`` (:func:`implicit_switch` of zp).
    :param z: the channel's value at the sample.
    :param drift: its known drift (used by ``implicit`` only).
    :param k: switching gain.
    :param phi: tanh layer width (used by ``tanh`` only).
    :param h: control period [s] (used by ``implicit`` only).
    :param periods: horizon of the implicit term in control periods, >= 1 (1: deadbeat).
    :returns: the switching term, to be subtracted from the input.
    :raises SwitchingError: for an unknown kind.
    """
    if kind == "tanh":
        return k * math.tanh(z / phi)
    if kind == "implicit":
        return implicit_switch(predicted(z, drift, h), k, periods * h)
    raise SwitchingError(f"switching must be one of {', '.join(SWITCHING_KINDS)}, got {kind!r}")
