"""Offered QoS profiles as a bag stores them: :class:`QosSpec` and its rosbag2 v9 YAML text.

The mapping is rosbags' (``dump_qos_v9``, ``parse_qos``), so ``offered_qos_profiles`` is exactly
what rosbags and ``ros2 bag`` read; this module has no ROS dependency.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import yaml
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos

from hetform_agent.common import ns_to_stamp, stamp_to_ns

# rclpy's Infinite duration, as rosbag2 writes it for the default deadline/lifespan/lease.
INFINITE_NS = 2**63 - 1


@dataclass(frozen=True)
class QosSpec:
    """One offered QoS profile as rosbag2 stores it (lower-case policy names, times in ns)."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    liveliness: str = "automatic"
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def as_dict(self) -> dict:
        """The rosbag2 v9 mapping (``offered_qos_profiles`` list item)."""
        return dict(dump_qos_v9([self.to_rosbags()])[0])

    def to_rosbags(self) -> Qos:
        """The same profile as a rosbags ``Qos`` (a policy name rosbags does not know is UNKNOWN)."""
        def policy(kind, name: str):
            return kind.__members__.get(name.upper(), kind.UNKNOWN)
        return Qos(policy(QosHistory, self.history), self.depth, policy(QosReliability, self.reliability),
                   policy(QosDurability, self.durability), _qos_time(self.deadline_ns), _qos_time(self.lifespan_ns),
                   policy(QosLiveliness, self.liveliness), _qos_time(self.liveliness_lease_duration_ns),
                   self.avoid_ros_namespace_conventions)

    @classmethod
    def from_rosbags(cls, qos: Qos) -> "QosSpec":
        """Inverse of :meth:`to_rosbags`."""
        return cls(history=qos.history.name.lower(), depth=int(qos.depth), reliability=qos.reliability.name.lower(),
                   durability=qos.durability.name.lower(), liveliness=qos.liveliness.name.lower(),
                   deadline_ns=_time_ns(qos.deadline), lifespan_ns=_time_ns(qos.lifespan),
                   liveliness_lease_duration_ns=_time_ns(qos.liveliness_lease_duration),
                   avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions))

    @classmethod
    def from_dict(cls, item: Mapping) -> "QosSpec":
        """Inverse of :meth:`as_dict`; numeric policies (rosbag2 v8) become their names, missing keys
        their defaults."""
        return cls.from_rosbags(parse_qos([{**_DEFAULT_ITEM, **item}])[0])


def _qos_time(ns: int) -> QosTime:
    return QosTime(*ns_to_stamp(ns))


def _time_ns(time: QosTime) -> int:
    return stamp_to_ns(int(time.sec), int(time.nsec))


def qos_yaml(profiles: Sequence[QosSpec]) -> str:
    """``offered_qos_profiles`` text of a channel, in rosbag2 v9 form (one list item per publisher).

    The mapping is rosbags' (``dump_qos_v9``); block style with flow-style times, as rosbag2 writes it.
    """
    if not profiles:
        return ""
    return yaml.safe_dump(dump_qos_v9([q.to_rosbags() for q in profiles]), sort_keys=False, default_flow_style=None)


def parse_qos_yaml(text: str) -> list[QosSpec]:
    """Inverse of :func:`qos_yaml` (also accepts rosbag2 v8 numeric policies)."""
    items = yaml.safe_load(text) if text else None
    return [QosSpec.from_dict(item) for item in items or []]


DEFAULT_QOS = QosSpec()
_DEFAULT_ITEM = DEFAULT_QOS.as_dict()
