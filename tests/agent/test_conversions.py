"""Message <-> core value conversions at the agent node's edge."""
from __future__ import annotations

import math

from geometry_msgs.msg import PointStamped
from hetform_msgs.msg import BodyMotion, FormationStatus, RelativePose

from hetform_agent.controller import ControlOutput, Mode
from hetform_agent.conversions import (
    body_motion, control_input_message, fill_control_input, fill_formation_status, formation_status_message, gnss_xy,
    relative_pose, seconds, stamp_ns, time_msg,
)
from hetform_agent.motion import Motion, NeighborSample


def motion_msg(**fields) -> BodyMotion:
    msg = BodyMotion(id=5, heading=fields.get("heading", 0.5))
    msg.header.stamp = time_msg(1_230_000_000)
    msg.v_x, msg.v_y, msg.omega = 1.0, 2.0, 3.0
    msg.dv_x, msg.dv_y = 4.0, 5.0
    msg.domega = fields.get("domega", 6.0)
    return msg


def output(**changes) -> ControlOutput:
    values = dict(tau1=1.5, tau2=-0.5, actuators=(2.0, -0.25), formation_error=(0.1, -0.2, 0.03),
                  z=(1.0, 2.0, 3.0), s=0.7, mode=Mode.DEGRADED, neighbors_used=(1,), weights_used=(1.0,),
                  saturated=True, rejected=0, thetabar=0.0, omegabar=0.0)
    values.update(changes)
    return ControlOutput(**values)


def test_stamps_round_trip_exactly():
    assert (time_msg(3_070_000_001).sec, time_msg(3_070_000_001).nanosec) == (3, 70_000_001)
    assert stamp_ns(time_msg(3_070_000_001)) == 3_070_000_001
    assert seconds(70_000_000) == 0.07 and seconds(0) == 0.0


def test_body_motion_maps_every_field_and_rejects_non_finite():
    assert body_motion(motion_msg()) == Motion(1.23, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    assert body_motion(motion_msg(domega=math.inf)) is None
    assert body_motion(motion_msg(heading=math.nan)) is None


def test_relative_pose_and_gnss_reject_non_finite():
    assert relative_pose(RelativePose(dx=1.0, dy=-2.0, dtheta=0.5)) == (1.0, -2.0, 0.5)
    assert relative_pose(RelativePose(dx=1.0, dy=math.nan)) is None
    point = PointStamped()
    point.point.x, point.point.y, point.point.z = 3.0, 4.0, math.nan  # z is not used
    assert gnss_xy(point) == (3.0, 4.0)
    point.point.y = -math.inf
    assert gnss_xy(point) is None


def test_neighbor_sample_joins_pose_and_broadcast_motion():
    sample = NeighborSample(5, relative_pose(RelativePose(dx=1.0, dy=-2.0, dtheta=0.5)), body_motion(motion_msg()))
    pose, motion = sample.pose, sample.motion
    assert (sample.id, sample.t, pose.dx, pose.dy, pose.dtheta) == (5, 1.23, 1.0, -2.0, 0.5)
    assert (motion.heading, motion.v_x, motion.v_y, motion.omega, motion.dv_x, motion.dv_y, motion.domega) == \
        (0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0)


def test_control_input_carries_both_input_forms_and_the_sensor_stamp():
    msg = control_input_message(6, ("F", "T"))
    assert (msg.id, list(msg.actuator_names), msg.header.frame_id) == (6, ["F", "T"], "agent_6/base_link")
    fill_control_input(msg, 1_230_000_000, output())
    assert (msg.id, msg.tau1, msg.tau2, list(msg.actuator_names), list(msg.actuators), msg.saturated) == \
        (6, 1.5, -0.5, ["F", "T"], [2.0, -0.25], True)
    assert stamp_ns(msg.header.stamp) == 1_230_000_000
    fill_control_input(msg, 1_240_000_000, output(tau1=0.5, saturated=False))  # the next step, same message
    assert (msg.tau1, msg.saturated, stamp_ns(msg.header.stamp)) == (0.5, False, 1_240_000_000)


def test_formation_status_fields_and_hold_nans():
    msg = formation_status_message(6)
    assert (msg.id, msg.header.frame_id) == (6, "world")
    fill_formation_status(msg, 10_000_000, output(), 4)
    assert (list(msg.formation_error), list(msg.z), msg.s) == ([0.1, -0.2, 0.03], [1.0, 2.0, 3.0], 0.7)
    assert (msg.mode, list(msg.neighbors_used), list(msg.weights_used), msg.rejected_messages) == \
        (FormationStatus.DEGRADED, [1], [1.0], 4)
    assert stamp_ns(msg.header.stamp) == 10_000_000
    nan3 = (math.nan,) * 3
    fill_formation_status(msg, 0, output(formation_error=nan3, z=nan3, s=math.nan, mode=Mode.HOLD,
                                         neighbors_used=(), weights_used=()), 0)  # filled again: nothing is left
    assert msg.mode == FormationStatus.HOLD and all(math.isnan(v) for v in (*msg.formation_error, msg.s))
    assert (list(msg.neighbors_used), list(msg.weights_used)) == ([], [])
