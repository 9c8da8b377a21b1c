"""The agent node's inboxes: which inputs a step computes from (docs/design.md#lockstep).

Lockstep (:class:`LockstepInbox`): inputs are buffered by stamp, step k is released as soon as
the own motion for t_k and, for every neighbor in its ``links_up``, both link messages stamped
t_k are held (and the leader's GNSS for t_k). Realtime (:class:`LatestInbox`): each new own
motion releases a step on the newest samples at once (docs/realtime.md). In both, a duplicate
is ignored and a stale, out-of-order or non-finite input is rejected, counted and never used.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Hashable, Iterable, Sequence

from .conversions import seconds
from .motion import Motion, NeighborSample, RelativePose

_MAX_PENDING = 64
"""Lockstep: stamps kept per buffer while waiting for a step to complete; older ones are forgotten."""
_HALVES_KEPT = 8
"""Realtime: stamps per neighbor kept waiting for the other half of their pair."""
_MISSING = object()
"""Realtime: the half of a pair that has not arrived (None is one that arrived non-finite)."""


@dataclass(frozen=True)
class StepInputs:
    """Everything one step computes from.

    stamp: t_k [ns], the stamp the answer carries; own: the own motion, None if it was not
    finite; samples: neighbor samples received for this step, by id; gnss: the leader's
    (sample time [s], world (x, y) [m]), None when there is no new one.
    """

    stamp: int
    own: Motion | None
    samples: dict[int, NeighborSample]
    gnss: tuple[float, tuple[float, float]] | None


class _Streams:
    """Per input stream, the newest stamp seen: a repeat is ignored, an older stamp is rejected."""

    def __init__(self, neighbor_ids: Iterable[int]) -> None:
        self._ids = frozenset(int(j) for j in neighbor_ids)
        self._newest: dict[Hashable, int] = {}
        self.rejected = 0
        """Inputs rejected so far: out of order, stale or not finite."""

    def _admit(self, stream: Hashable, stamp: int, value: Any) -> bool:
        """True for a message newer than any before on ``stream``; counts rejected ones.

        A non-finite value (None) is counted and still admitted, so that lockstep knows it arrived.
        """
        newest = self._newest.get(stream)
        if newest is not None and stamp <= newest:
            if stamp < newest:
                self.rejected += 1
            return False
        self._newest[stream] = stamp
        if value is None:
            self.rejected += 1
        return True


def _put(buffer: dict[int, Any], stamp: int, value: Any) -> None:
    """Buffer ``value`` by stamp, forgetting the oldest entries beyond _MAX_PENDING (a step that never completes)."""
    buffer[stamp] = value
    while len(buffer) > _MAX_PENDING:
        del buffer[min(buffer)]


class LockstepInbox(_Streams):
    """Inputs buffered by stamp; a step is released once complete (docs/design.md#lockstep).

    Step t_k is complete when the own motion stamped t_k is held, the leader's GNSS stamped t_k
    too, and for every neighbor j in its ``links_up`` both of j's link messages with the stamp
    announced for j (t_k, or the older one of a delayed sample in ``links_stamps``), finite or
    not (a non-finite one completes the step but is not used). An own motion or GNSS stamped at
    or before the last step released is stale: rejected (a re-send of it is ignored); a link
    message is judged against its own stream only, since a delayed one is older than the step
    that uses it. A link message still buffered when its step is released and not used then
    (j was not listed in links_up) is rejected.
    """

    def __init__(self, neighbor_ids: Iterable[int], needs_gnss: bool) -> None:
        """:param neighbor_ids: N_i. :param needs_gnss: the leader waits for its GNSS too."""
        super().__init__(neighbor_ids)
        self._needs_gnss = needs_gnss
        self._own: dict[int, tuple[Motion | None, dict[int, int]]] = {}
        self._poses: dict[int, dict[int, RelativePose | None]] = {j: {} for j in self._ids}
        self._motions: dict[int, dict[int, Motion | None]] = {j: {} for j in self._ids}
        self._gnss: dict[int, tuple[float, float] | None] = {}
        self.last_step: int | None = None
        """Stamp of the last step released [ns]."""

    def _admit(self, stream: Hashable, stamp: int, value: Any) -> bool:
        if self.last_step is not None and stamp <= self.last_step and stream in ("own", "gnss"):
            if stamp != self._newest.get(stream):  # else a re-send of an input already used
                self.rejected += 1
            return False
        return super()._admit(stream, stamp, value)

    def add_own(self, stamp: int, motion: Motion | None, links_up: Iterable[int],
                links_stamps: Sequence[int] = ()) -> None:
        """The own motion stamped ``stamp`` [ns] (None: not finite) with its links_up.

        :param links_stamps: the stamp [ns] of each links_up entry's messages; empty: all ``stamp``.
        """
        if self._admit("own", stamp, motion):
            up = [int(j) for j in links_up]
            stamps = [int(s) for s in links_stamps] if len(links_stamps) == len(up) else [stamp] * len(up)
            _put(self._own, stamp, (motion, {j: s for j, s in sorted(zip(up, stamps)) if j in self._ids}))

    def add_pose(self, j: int, stamp: int, pose: RelativePose | None) -> None:
        """Neighbor j's relative pose stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit(("pose", j), stamp, pose):
            _put(self._poses[j], stamp, pose)

    def add_motion(self, j: int, stamp: int, motion: Motion | None) -> None:
        """Neighbor j's broadcast motion stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit(("motion", j), stamp, motion):
            _put(self._motions[j], stamp, motion)

    def add_gnss(self, stamp: int, xy: tuple[float, float] | None) -> None:
        """The leader's GNSS position stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit("gnss", stamp, xy):
            _put(self._gnss, stamp, xy)

    def _complete(self, stamp: int) -> bool:
        if self._needs_gnss and stamp not in self._gnss:
            return False
        return all(s in self._poses[j] and s in self._motions[j] for j, s in self._own[stamp][1].items())

    def take(self) -> StepInputs | None:
        """The oldest complete step (abandoning older incomplete ones), or None."""
        for stamp in sorted(self._own):
            if self._complete(stamp):
                return self._release(stamp)
        return None

    def _release(self, stamp: int) -> StepInputs:
        own, links_up = self._own[stamp]
        samples: dict[int, NeighborSample] = {}
        for j, used in links_up.items():
            pose, motion = self._poses[j].pop(used), self._motions[j].pop(used)
            if pose is not None and motion is not None:
                samples[j] = NeighborSample(j, pose, motion)
        xy = self._gnss.get(stamp) if self._needs_gnss else None
        for j in self._ids:
            for buffer in (self._poses[j], self._motions[j]):
                for s in [s for s in buffer if s <= stamp]:
                    if buffer.pop(s) is not None:  # valid but not announced for this step: never used
                        self.rejected += 1
        for released in (self._own, self._gnss):
            for s in [s for s in released if s <= stamp]:
                del released[s]
        self.last_step = stamp
        return StepInputs(stamp, own, samples, None if xy is None else (seconds(stamp), xy))


class LatestInbox(_Streams):
    """Realtime: the newest own motion, each neighbor's newest complete pair, the newest GNSS."""

    def __init__(self, neighbor_ids: Iterable[int]) -> None:
        """:param neighbor_ids: N_i."""
        super().__init__(neighbor_ids)
        self._own: tuple[int, Motion] | None = None
        self._halves: dict[int, dict[int, list[Any]]] = {j: {} for j in self._ids}
        self._fresh: dict[int, NeighborSample] = {}
        self._gnss: tuple[int, tuple[float, float]] | None = None
        self._gnss_used: int | None = None
        self._last_step: int | None = None

    def add_own(self, stamp: int, motion: Motion | None, links_up: Iterable[int] = (),
                links_stamps: Sequence[int] = ()) -> None:
        """The own motion stamped ``stamp`` [ns] (None: not finite); links_up and links_stamps are lockstep fields."""
        if self._admit("own", stamp, motion) and motion is not None:
            self._own = (stamp, motion)

    def add_pose(self, j: int, stamp: int, pose: RelativePose | None) -> None:
        """Neighbor j's relative pose stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit(("pose", j), stamp, pose):
            self._half(j, stamp, 0, pose)

    def add_motion(self, j: int, stamp: int, motion: Motion | None) -> None:
        """Neighbor j's broadcast motion stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit(("motion", j), stamp, motion):
            self._half(j, stamp, 1, motion)

    def _half(self, j: int, stamp: int, index: int, value: Any) -> None:
        """File one half of j's pair at ``stamp``; a completed pair supersedes every older half."""
        halves = self._halves[j]
        pair = halves.setdefault(stamp, [_MISSING, _MISSING])
        pair[index] = value
        if pair[0] is _MISSING or pair[1] is _MISSING:
            while len(halves) > _HALVES_KEPT:
                del halves[min(halves)]
            return
        for s in [s for s in halves if s <= stamp]:
            del halves[s]
        if pair[0] is not None and pair[1] is not None:
            self._fresh[j] = NeighborSample(j, pair[0], pair[1])

    def add_gnss(self, stamp: int, xy: tuple[float, float] | None) -> None:
        """The leader's GNSS position stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit("gnss", stamp, xy) and xy is not None:
            self._gnss = (stamp, xy)

    def take(self) -> StepInputs | None:
        """The newest inputs if the own motion is newer than the last step's, else None."""
        if self._own is None or (self._last_step is not None and self._own[0] <= self._last_step):
            return None
        stamp, own = self._own
        samples, self._fresh = self._fresh, {}
        gnss = None
        if self._gnss is not None and self._gnss[0] != self._gnss_used:
            self._gnss_used = self._gnss[0]
            gnss = (seconds(self._gnss[0]), self._gnss[1])
        self._last_step = stamp
        return StepInputs(stamp, own, samples, gnss)
