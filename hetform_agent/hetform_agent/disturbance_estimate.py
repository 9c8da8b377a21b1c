"""One-step disturbance estimate for a channel z' = a + u + d of the error dynamics (14).

See docs/design.md#disturbance-estimate. Between two samples the channel moved by z_k - z_{k-1}; the drift a and
the input u account for h (a_{k-1} + u_{k-1}); the rest is the disturbance averaged over the
period (with everything else the model misses: the zero-order hold of the feedback
transformation, the feasible trajectory's sampling error). So

    dhat_k = (z_k - z_{k-1}) / h - a_{k-1} - u_{k-1},

with u_{k-1} the input actually applied (back-computed from the clamped actuators, so the
estimate does not wind up against actuator limits). Subtracting it from the next input leaves
z_{k+1} = h (d_k - d_{k-1}) = O(h^2) inside the implicit layer. Because it differentiates z it
amplifies measurement noise by about 1/h; an optional first-order low-pass (time constant
``lowpass_s``, backward Euler as in :mod:`hetform_agent.filters`) trades lag for noise. It is
not bounded by the disturbance bound of Eq. (2): it also carries the model's sampling errors,
which in Example 1 exceed the gain k (clipping it at k doubled the floor of the vessels that
follow the leader).
"""
from __future__ import annotations

import math


class EstimateParameterError(ValueError):
    """A low-pass time constant that is not a finite number >= 0."""


class DisturbanceEstimate:
    """dhat of one channel (z1 with u1, or z3 with u2), docs/design.md#disturbance-estimate.

    Use per sample: :meth:`update` with the new z (after :meth:`hold` if the links changed),
    then :meth:`applied` with the drift and the input that really went out.
    """

    def __init__(self, lowpass_s: float = 0.0) -> None:
        """:param lowpass_s: time constant of the low-pass on dhat [s], >= 0 (0: none)."""
        if not (math.isfinite(lowpass_s) and lowpass_s >= 0.0):
            raise EstimateParameterError(f"estimate low-pass must be finite and >= 0, got {lowpass_s!r}")
        self._lowpass_s = float(lowpass_s)
        self._dhat = 0.0
        self._last: tuple[float, float, float] | None = None

    @property
    def value(self) -> float:
        """The current estimate dhat (0 until the second sample)."""
        return self._dhat

    def reset(self) -> None:
        """Start over: dhat = 0 and no previous sample (a restarted feasible trajectory)."""
        self._dhat = 0.0
        self._last = None

    def hold(self) -> None:
        """Keep dhat through the next sample: z jumps when the fused weights change (a link
        change), and that jump is no disturbance."""
        self._last = None

    def update(self, z: float, h: float) -> float:
        """Estimate the disturbance over the period that ended at this sample.

        :param z: the channel's value now.
        :param h: time since the previous sample [s]; h <= 0 (or no previous sample) holds dhat.
        :returns: dhat.
        """
        if self._last is None or h <= 0.0:
            return self._dhat
        z_last, drift_last, u_last = self._last
        raw = (z - z_last) / h - drift_last - u_last
        self._dhat += h / (self._lowpass_s + h) * (raw - self._dhat)
        return self._dhat

    def applied(self, z: float, drift: float, u: float) -> None:
        """Record this sample's channel value, drift a and the input u actually applied.

        :param z: the channel's value now.
        :param drift: its known drift a now (omega z2 for z1, 0 for z3).
        :param u: the input that went out (after actuator limits).
        """
        self._last = (z, drift, u)
