"""Neighbor fusion, Eq. (6), and the link bookkeeping around it (docs/design.md#lost-links).

Agent i never knows a world position. From its ranging of neighbor j (j's pose in i's body
frame), j's broadcast body motion and the offsets d_ij(t) it forms, in the world frame,

    pbar - p_i   = sum_j w_j (R(theta_i) rel_j + d_ij)                  (Eq. (6) minus p_i)
    pbar'        = sum_j w_j (R(theta_j) v_j + d_ij')
    pbar''       = sum_j w_j (R(theta_j) (v_j' + omega_j x v_j) + d_ij'')

and the position error in its own body frame e_b = R(theta_i)^T (p_i - pbar). The weights are
renormalised over the neighbors in use, so they sum to 1 after a link is lost.
"""
from __future__ import annotations

import math
from typing import Iterable, Mapping, NamedTuple, Sequence

from .common import Vec2
from .motion import Motion, NeighborSample, RelativePose, world_motion
from .paths import wrap_angle


_STAMP_TOLERANCE_S = 1e-9
"""Slack on the timeout comparison so a gap of exactly link_timeout_s survives float rounding."""


class FusionTerm(NamedTuple):
    """One neighbor's contribution to Eq. (6): its weight, measurement and offset d_ij(t).

    d, d_dot, d_ddot are the offset and its derivatives in the world frame. A NamedTuple: the
    controller builds one per neighbor every step.
    """

    weight: float
    sample: NeighborSample
    d: Vec2
    d_dot: Vec2
    d_ddot: Vec2


class Fusion(NamedTuple):
    """The fused desired motion of Eq. (6) and its derivatives as agent i sees it.

    e_b: R(theta_i)^T (p_i - pbar), the position error in i's body frame [m].
    pbar_dot, pbar_ddot: world-frame derivatives of pbar [m/s, m/s^2].
    neighbors, weights: the neighbors used and their renormalised weights (sum 1).
    A NamedTuple, like :class:`FusionTerm`.
    """

    e_b: Vec2
    pbar_dot: Vec2
    pbar_ddot: Vec2
    neighbors: tuple[int, ...]
    weights: tuple[float, ...]


class FusionError(ValueError):
    """Fusion asked for with no neighbor or weights that do not sum to a positive number."""


class LinkTimeoutError(ValueError):
    """A link timeout that is negative or not finite."""


def fuse(own_heading: float, terms: Sequence[FusionTerm]) -> Fusion:
    """Desired position of Eq. (6) relative to agent i, and its world derivatives.

    e_b = R(theta_i)^T (p_i - pbar) = -sum_j w_j (rel_j + R(theta_i)^T d_ij);
    pbar' = sum_j w_j (pdot_j + d_ij'); pbar'' = sum_j w_j (pddot_j + d_ij''),
    with the weights renormalised to sum 1 over ``terms``.

    :param own_heading: theta_i, world frame [rad].
    :param terms: the neighbors in use with their weights and offsets.
    :returns: the fused desired motion.
    :raises FusionError: with no terms or a non-positive weight sum.
    """
    total = sum(term.weight for term in terms)
    if not terms or not total > 0.0:
        raise FusionError("fusion needs at least one neighbor with positive weight")
    c, s = math.cos(own_heading), math.sin(own_heading)
    e_x = e_y = v_x = v_y = a_x = a_y = 0.0
    weights = []
    for term in terms:
        w = term.weight / total
        weights.append(w)
        d_x, d_y = term.d
        pose = term.sample.pose
        e_x -= w * (pose.dx + c * d_x + s * d_y)
        e_y -= w * (pose.dy - s * d_x + c * d_y)
        pdot, pddot = world_motion(term.sample.motion)
        v_x += w * (pdot[0] + term.d_dot[0])
        v_y += w * (pdot[1] + term.d_dot[1])
        a_x += w * (pddot[0] + term.d_ddot[0])
        a_y += w * (pddot[1] + term.d_ddot[1])
    return Fusion((e_x, e_y), (v_x, v_y), (a_x, a_y),
                  tuple(term.sample.id for term in terms), tuple(weights))


def extrapolate(sample: NeighborSample, own: Motion) -> NeighborSample:
    """Advance a held sample of j to the time of agent i's motion, to first order in the gap.

    With gap = t_i - t_j, the world relative position grows by (pdot_j - pdot_i) gap and is
    re-expressed in i's body frame, which turned by omega_i gap meanwhile; j's heading
    advances by omega_j gap. j's body motion is kept (held velocity and acceleration).

    :param sample: j's last accepted sample.
    :param own: agent i's motion at the time to extrapolate to.
    :returns: the sample as it would read at ``own.t``.
    """
    motion = sample.motion
    gap = own.t - motion.t
    if gap == 0.0:
        return sample
    pose = sample.pose
    turn = -own.omega * gap
    ct, st = math.cos(turn), math.sin(turn)
    pdot_j, _ = world_motion(motion)
    c, s = math.cos(own.heading), math.sin(own.heading)
    # j's velocity in i's current body frame, minus i's own body velocity: relative velocity.
    rv_x = c * pdot_j[0] + s * pdot_j[1] - own.v_x
    rv_y = -s * pdot_j[0] + c * pdot_j[1] - own.v_y
    return NeighborSample(
        sample.id,
        RelativePose(ct * pose.dx - st * pose.dy + rv_x * gap,
                     st * pose.dx + ct * pose.dy + rv_y * gap,
                     wrap_angle(pose.dtheta + (motion.omega - own.omega) * gap)),
        Motion(own.t, motion.heading + motion.omega * gap, motion.v_x, motion.v_y, motion.omega,
               motion.dv_x, motion.dv_y, motion.domega))


class LinkUpdate(NamedTuple):
    """The outcome of one step of link bookkeeping.

    samples: the neighbors in use, each extrapolated to the step time; held: those among them
    whose sample is not fresh this step; changed: the set in use differs from the last step's;
    rejected: samples rejected this step (non-finite, stale or out of order, unknown id);
    ages: per neighbor in use, the step time minus its sample's stamp [s] (the gap the
    extrapolation bridges: a delay plus any hold). A NamedTuple: the book returns one every step.
    """

    samples: dict[int, NeighborSample]
    held: tuple[int, ...]
    changed: bool
    rejected: int
    ages: dict[int, float]


class LinkBook:
    """Per-neighbor bookkeeping of the last accepted sample: hold, extrapolate, drop, take back.

    A sample is accepted when it is finite, carries a configured id and is strictly newer than
    the last one accepted from that neighbor. A neighbor without a fresh sample is held
    (extrapolated with its velocity) while its last sample arrived at most ``link_timeout_s``
    ago, then dropped; it is taken back as soon as a new sample is accepted. Silence is timed
    from the arrival, not the stamp, so a link with a constant delay keeps delivering (its
    samples are extrapolated over the delay) instead of being dropped as a break.
    """

    def __init__(self, neighbor_ids: Iterable[int], link_timeout_s: float) -> None:
        """:param neighbor_ids: the configured neighbors N_i.
        :param link_timeout_s: longest hold of a silent neighbor [s], >= 0.
        """
        self._ids = tuple(sorted(set(int(j) for j in neighbor_ids)))
        if not (math.isfinite(link_timeout_s) and link_timeout_s >= 0.0):
            raise LinkTimeoutError(f"link_timeout_s must be finite and >= 0, got {link_timeout_s!r}")
        self._timeout_s = float(link_timeout_s)
        self._last: dict[int, NeighborSample] = {}
        self._arrived: dict[int, float] = {}
        self._in_use: tuple[int, ...] | None = None
        self._rejected_total: dict[int, int] = {}

    @property
    def rejected_total(self) -> dict[int, int]:
        """Samples rejected so far, by neighbor id (unknown ids included)."""
        return dict(self._rejected_total)

    def reset(self) -> None:
        """Forget every sample (the counters are kept)."""
        self._last.clear()
        self._arrived.clear()
        self._in_use = None

    def update(self, own: Motion, samples: Mapping[int, NeighborSample]) -> LinkUpdate:
        """Take this step's samples and decide which neighbors are in use at ``own.t``.

        :param own: agent i's motion at the step time.
        :param samples: the samples that arrived since the last step, keyed by neighbor id.
        :returns: the neighbors in use (extrapolated to own.t) and what changed.
        """
        rejected = 0
        fresh = set()
        for key, sample in samples.items():
            last = self._last.get(sample.id)
            if (key != sample.id or sample.id not in self._ids or not sample.is_finite()
                    or (last is not None and sample.t <= last.t)):
                self._rejected_total[key] = self._rejected_total.get(key, 0) + 1
                rejected += 1
                continue
            self._last[sample.id] = sample
            self._arrived[sample.id] = own.t
            fresh.add(sample.id)
        in_use: dict[int, NeighborSample] = {}
        ages: dict[int, float] = {}
        for j in self._ids:
            last = self._last.get(j)
            if last is not None and own.t - self._arrived[j] <= self._timeout_s + _STAMP_TOLERANCE_S:
                in_use[j] = extrapolate(last, own)
                ages[j] = own.t - last.t
        ids = tuple(in_use)
        changed = ids != self._in_use
        self._in_use = ids
        return LinkUpdate(in_use, tuple(j for j in ids if j not in fresh), changed, rejected, ages)
