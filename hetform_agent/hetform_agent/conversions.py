"""Conversions between hetform_msgs messages and the controller core's plain values.

The agent node converts at its edge: a message becomes floats (or ``None`` when any of its
numbers is not finite, so a corrupt message is never used), the core computes, and its
:class:`~hetform_agent.controller.ControlOutput` becomes ControlInput and FormationStatus.
Stamps are kept as integer nanoseconds, so stamps of different topics compare exactly.
"""
from __future__ import annotations

import math
from typing import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from hetform_msgs.msg import BodyMotion, ControlInput, FormationStatus
from hetform_msgs.msg import RelativePose as RelativePoseMsg

from .common import NS_PER_S, ns_to_stamp, stamp_to_ns
from .controller import ControlOutput
from .motion import Motion, RelativePose


def stamp_ns(stamp: Time) -> int:
    """A message stamp as integer nanoseconds.

    :param stamp: ``header.stamp``.
    :returns: sec * 1e9 + nanosec.
    """
    return stamp_to_ns(stamp.sec, stamp.nanosec)


def seconds(ns: int) -> float:
    """Integer nanoseconds as seconds [s] (correctly rounded, so 70_000_000 -> 0.07)."""
    return ns / NS_PER_S


def time_msg(ns: int) -> Time:
    """Integer nanoseconds as a ``builtin_interfaces/Time``."""
    sec, nanosec = ns_to_stamp(ns)
    return Time(sec=sec, nanosec=nanosec)


def _all_finite(values: Sequence[float]) -> bool:
    return all(math.isfinite(v) for v in values)


def body_motion(msg: BodyMotion) -> Motion | None:
    """A BodyMotion (own or a neighbor's broadcast) as a core motion, None if not finite.

    :param msg: the message; its stamp becomes ``t`` [s].
    :returns: heading, body velocities and their derivatives, or None.
    """
    values = (msg.heading, msg.v_x, msg.v_y, msg.omega, msg.dv_x, msg.dv_y, msg.domega)
    if not _all_finite(values):
        return None
    return Motion(seconds(stamp_ns(msg.header.stamp)), *values)


def relative_pose(msg: RelativePoseMsg) -> RelativePose | None:
    """A RelativePose message as a core relative pose, None if not finite."""
    pose = RelativePose(msg.dx, msg.dy, msg.dtheta)
    return pose if _all_finite(pose) else None


def gnss_xy(msg: PointStamped) -> tuple[float, float] | None:
    """The leader's GNSS world position (x, y) [m], None if not finite (z is ignored)."""
    xy = (msg.point.x, msg.point.y)
    return xy if _all_finite(xy) else None


def control_input_message(agent_id: int, actuator_names: Sequence[str]) -> ControlInput:
    """The agent's one ControlInput, filled again each step (:func:`fill_control_input`).

    Its constant fields are set here once: the id, the frame and the actuator names.
    """
    msg = ControlInput(id=agent_id, actuator_names=list(actuator_names))
    msg.header.frame_id = f"agent_{agent_id}/base_link"
    return msg


def fill_control_input(msg: ControlInput, stamp: int, output: ControlOutput) -> None:
    """The command answering sensor stamp ``stamp`` [ns] with one step's output, into ``msg``."""
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_stamp(stamp)
    msg.tau1 = float(output.tau1)
    msg.tau2 = float(output.tau2)
    msg.actuators = [float(u) for u in output.actuators]
    msg.saturated = bool(output.saturated)


def formation_status_message(agent_id: int) -> FormationStatus:
    """The agent's one FormationStatus, filled again each step (:func:`fill_formation_status`)."""
    msg = FormationStatus(id=agent_id)
    msg.header.frame_id = "world"
    return msg


def fill_formation_status(msg: FormationStatus, stamp: int, output: ControlOutput, rejected_messages: int) -> None:
    """The status of one step, stamped ``stamp`` [ns], into ``msg``.

    :param rejected_messages: inputs rejected so far (stale, out of order, non-finite).
    """
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_stamp(stamp)
    msg.formation_error[:] = output.formation_error
    msg.z[:] = output.z
    msg.s = float(output.s)
    msg.mode = int(output.mode)
    msg.neighbors_used = [int(j) for j in output.neighbors_used]
    msg.weights_used = [float(w) for w in output.weights_used]
    msg.rejected_messages = int(rejected_messages)
    msg.neighbors_age_s = [float(a) for a in output.neighbors_age_s]
