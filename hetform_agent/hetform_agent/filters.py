"""Filtered numerical derivative (a "dirty derivative") for the controller's derivative terms.

docs/design.md#filtered-derivatives: the derivative of omegabar for vessels (their feasible heading is
algebraic in the neighbors' accelerations, so its derivative needs their jerk) and the
derivative of Psi in ds/dt (law (25)) come from filtered numerical derivatives with a time
constant of about one control period, reset on link changes so a weight jump gives no kick.
"""
from __future__ import annotations

import math


class FilterParameterError(ValueError):
    """A filter time constant that is not a positive finite number."""


class FilteredDerivative:
    """First-order filtered derivative y = s/(tau s + 1) x, discretised by backward Euler.

    Each update with period h gives y_k = (tau y_{k-1} + x_k - x_{k-1}) / (tau + h), which is
    unconditionally stable and reduces to the plain difference quotient for tau = 0.
    """

    def __init__(self, tau_s: float) -> None:
        """:param tau_s: time constant [s], >= 0 (0 gives the unfiltered difference quotient)."""
        if not (math.isfinite(tau_s) and tau_s >= 0.0):
            raise FilterParameterError(f"derivative time constant must be finite and >= 0, got {tau_s!r}")
        self._tau_s = float(tau_s)
        self._last_input: float | None = None
        self._rate = 0.0

    @property
    def value(self) -> float:
        """The current derivative estimate (0 before the second sample)."""
        return self._rate

    def reset(self) -> None:
        """Re-seat the filter memory at the next sample without a kick.

        The next :meth:`update` only stores its input and returns the held estimate, so a jump
        of the input across the reset (a link change, a weight renormalisation) is not
        differentiated.
        """
        self._last_input = None

    def update(self, x: float, h: float) -> float:
        """Feed the sample x taken h seconds after the previous one.

        :param x: the signal to differentiate.
        :param h: time since the previous sample [s]; h <= 0 leaves the filter untouched.
        :returns: the derivative estimate dx/dt.
        """
        if self._last_input is None:
            self._last_input = x
            return self._rate
        if h <= 0.0:
            return self._rate
        self._rate = (self._tau_s * self._rate + (x - self._last_input)) / (self._tau_s + h)
        self._last_input = x
        return self._rate
