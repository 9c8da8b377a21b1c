"""World samples -> hetform_msgs: stamps, frames, body motion, relative pose and ground truth."""
from __future__ import annotations

import math

from hetform_agent.offsets import Offset
from hetform_agent.vehicles import make_vehicle
from hetform_sim.messages import (commanded_actuators, fill_ground_truth, fill_motion, fill_relative_pose,
                                  ground_truth_message, marker_poses, motion_message, relative_pose_message,
                                  stamp_of)
from hetform_sim.world import World
from hetform_sim.world_config import AgentConfig, EdgeConfig, WorldConfig
from hetform_msgs.msg import ControlInput


def _world() -> World:
    vessel = make_vehicle("vessel_diagonal", "eq29")
    agents = (AgentConfig(0, vessel, (1.0, 5.0, -3.0), ("0.3", "0", "-0.2")),
              AgentConfig(1, vessel, (1.0, 2.0, math.pi / 2)))
    return World(WorldConfig(agents, (EdgeConfig(0, 1, 1.0, Offset.constant(0.0, -2.0)),)))


def test_stamps_are_whole_nanoseconds_of_the_sample_time():
    assert stamp_of(0.0) == (0, 0)
    assert stamp_of(0.29) == (0, 290_000_000)
    assert stamp_of(4499 * 0.01) == (44, 990_000_000)
    assert stamp_of(1.0000000004) == (1, 0)


def test_motion_and_relative_pose_carry_the_world_samples_in_body_frames():
    world = _world()
    world.step({0: (2.0, 0.1), 1: (0.0, 0.0)})
    measurement = world.measure()
    stamp = stamp_of(world.t)
    own = motion_message(0)
    fill_motion(own, measurement.own[0], stamp)
    sample = measurement.own[0]
    assert own.header.frame_id == "agent_0/base_link" and (own.header.stamp.sec, own.header.stamp.nanosec) == stamp
    assert (own.id, own.heading, own.v_x, own.v_y, own.omega) == (
        0, sample.heading, sample.v_x, sample.v_y, sample.omega)
    assert (own.dv_x, own.dv_y, own.domega) == (
        sample.dv_x, sample.dv_y, sample.domega)
    link = measurement.links[(0, 1)]
    pose = relative_pose_message(1, 0)
    fill_relative_pose(pose, link, stamp)
    assert (pose.observer_id, pose.target_id, pose.header.frame_id) == (1, 0, "agent_1/base_link")
    assert (pose.dx, pose.dy, pose.dtheta) == (link.pose.dx, link.pose.dy, link.pose.dtheta)


def test_ground_truth_lists_every_vehicle_leader_first_with_its_error():
    world = _world()
    truths = world.ground_truth()
    msg = ground_truth_message(truths)
    fill_ground_truth(msg, truths, (0, 0))
    assert msg.header.frame_id == "world"
    assert [(v.id, v.vehicle_type) for v in msg.vehicles] == [(0, "vessel_diagonal"), (1, "vessel_diagonal")]
    follower = msg.vehicles[1]
    # e_1 = p_1 - (p_0 + d_10) = (1, 2) - (1, 5 - 2) = (0, -1).
    assert (follower.formation_error[0], follower.formation_error[1]) == (0.0, -1.0)
    world.step({1: (0.5, -0.25)})
    truths = world.ground_truth()
    fill_ground_truth(msg, truths, stamp_of(world.t))
    assert tuple(msg.vehicles[1].actuators) == (0.5, -0.25) and tuple(msg.vehicles[0].actuators) == (0.0, 0.0)
    assert msg.vehicles[1].x == truths[1].x and msg.vehicles[1].v_x == truths[1].v_x


def test_markers_show_followers_desired_positions():
    poses = marker_poses(_world().ground_truth())
    assert poses[0].desired is None
    assert poses[1].desired == (1.0, 3.0)


def test_the_simulator_applies_the_physical_inputs():
    assert commanded_actuators(ControlInput(tau1=9.0, tau2=9.0, actuators=[1.5, -2.0])) == (1.5, -2.0)
