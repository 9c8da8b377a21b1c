"""Low-pass on the neighbors' broadcast accelerations before the fusion of Eq. (6).

docs/design.md#noise: a vessel's feasible heading is algebraic in pbar'' (ODE (7) with
a_y = 0), i.e. in its neighbors' accelerations, and its omegabar' is a numerical derivative of
that; a robot's omegabar = vbar_y / d is algebraic in pbar'. Sensor noise, and the real jitter of
a neighbor that acts on its own noisy sensing, therefore reach tau2 of Eq. (13) amplified by 1/h
or 1/d. Per neighbor, in the world frame (pdot_j, pddot_j of Eq. (6)), with a time constant tau:

- the acceleration goes through a critically damped tracking loop (a "type-2" low-pass),
  a_f' = j_f + (2/tau) (pddot_j - a_f), j_f' = (pddot_j - a_f) / tau^2, i.e.
  a_f = (1 + 2 tau s) / (1 + tau s)^2 pddot_j: it follows a steadily changing acceleration without
  lag (a first-order low-pass lags it by tau, 0.1 m/s^2 on example2's sine path at 0.1 s) and
  passes 5 h / (4 tau) of the variance of white noise sampled at h;
- the velocity is blended complementarily with it, v_p = v_f + h (a_f,old + a_f) / 2,
  v_f <- v_p + g (pdot_j - v_p), g = h / (tau + h): white velocity noise keeps g / (2 - g) of its
  variance, and a velocity that a_f explains passes unchanged.

Backward Euler throughout (unconditionally stable). The price of the filter is its response to
the fast part of the neighbors' motion, which costs noise-free accuracy (bench/accuracy.py).
"""
from __future__ import annotations

import math
from typing import Mapping

from .common import Vec2
from .motion import NeighborSample, with_world_motion, world_motion



class AccelerationFilterError(ValueError):
    """A time constant that is not a finite number >= 0."""


class AccelerationLowPass:
    """The per-neighbor world-frame filter of the module docstring.

    A neighbor's filter starts at its first sample in use (so a neighbor that returns after a
    drop brings no stale memory) and is forgotten when it is no longer in use; tau = 0 passes the
    samples through unchanged.
    """

    def __init__(self, tau_s: float) -> None:
        """:param tau_s: time constant [s], >= 0."""
        if not (math.isfinite(tau_s) and tau_s >= 0.0):
            raise AccelerationFilterError(f"acceleration low-pass must be finite and >= 0, got {tau_s!r}")
        self._tau_s = float(tau_s)
        self._state: dict[int, tuple[Vec2, Vec2, Vec2]] = {}

    def reset(self) -> None:
        """Forget every neighbor (the next samples start their filters afresh)."""
        self._state.clear()

    def filter(self, samples: Mapping[int, NeighborSample], h: float) -> dict[int, NeighborSample]:
        """The samples in use with their velocity and acceleration filtered.

        :param samples: the neighbors in use at this step, by id.
        :param h: time since the previous step [s]; h <= 0 holds the filters.
        :returns: the same samples with v_x, v_y, dv_x, dv_y replaced so that
            :func:`~hetform_agent.motion.world_motion` of their motion gives the filtered world
            velocity and acceleration (heading, omega, the pose and domega unchanged).
        """
        if self._tau_s == 0.0:
            return dict(samples)
        tau = self._tau_s
        gain = h / (tau + h) if h > 0.0 else 0.0
        # Backward Euler of the tracking loop: with q = a_f + h j_f, a_f <- q + c (a - q).
        c = (2.0 * h / tau + (h / tau) ** 2) / (1.0 + 2.0 * h / tau + (h / tau) ** 2) if h > 0.0 else 0.0
        keep, jerk_gain = 1.0 - c, h / tau ** 2
        state: dict[int, tuple[Vec2, Vec2, Vec2]] = {}
        out: dict[int, NeighborSample] = {}
        for j, sample in samples.items():
            (v_x, v_y), (a_x, a_y) = world_motion(sample.motion)
            last = self._state.get(j)
            if last is None:
                jerk = (0.0, 0.0)
            else:
                (fv_x, fv_y), (fa_x, fa_y), (fj_x, fj_y) = last
                q_x, q_y = fa_x + h * fj_x, fa_y + h * fj_y
                r_x, r_y = keep * (a_x - q_x), keep * (a_y - q_y)  # a - a_f after the update
                na_x, na_y = a_x - r_x, a_y - r_y
                jerk = (fj_x + jerk_gain * r_x, fj_y + jerk_gain * r_y)
                pv_x, pv_y = fv_x + 0.5 * h * (fa_x + na_x), fv_y + 0.5 * h * (fa_y + na_y)
                v_x, v_y = pv_x + gain * (v_x - pv_x), pv_y + gain * (v_y - pv_y)
                a_x, a_y = na_x, na_y
            state[j] = ((v_x, v_y), (a_x, a_y), jerk)
            out[j] = NeighborSample(sample.id, sample.pose, with_world_motion(sample.motion, (v_x, v_y), (a_x, a_y)))
        self._state = state
        return out
