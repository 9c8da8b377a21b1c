"""A scripted stand-in for the simulator's side of one agent: sensors in, commands collected.

It publishes an agent's own motion, its link messages (relative pose + neighbor motion) and
the leader's GNSS for given stamps, in the order the lockstep protocol uses (links first, own
motion last) unless told otherwise, and collects the agent's ``cmd`` and ``status`` by stamp.
"""
from __future__ import annotations

import math
from collections import defaultdict
from typing import Iterable, Sequence

from geometry_msgs.msg import PointStamped
from hetform_msgs.msg import BodyMotion, ControlInput, FormationStatus, RelativePose
from rclpy.context import Context
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from hetform_agent import topics
from hetform_agent.conversions import stamp_ns, time_msg
from hetform_agent.motion import Motion, NeighborSample
from hetform_agent.motion import RelativePose as Pose
from hetform_bringup.testing import wait_for
from hetform_sim.messages import fill_motion, fill_relative_pose, motion_message, relative_pose_message, stamp_of

AT_REST = Motion(0.0, 0.0, 0.0, 0.0, 0.0)
"""A vehicle at rest heading along world x (``AT_REST._replace(v_x=0.5)`` moves it). The script
stamps what it publishes with the t it is given, so the t of a motion it publishes is not used."""


def neighbor(j: int, dx: float, dy: float, dtheta: float = 0.0, motion: Motion = AT_REST) -> NeighborSample:
    """What neighbor j's edge delivers: its pose in the agent's body frame and its motion."""
    return NeighborSample(j, Pose(dx, dy, dtheta), motion)


def ns(t: float) -> int:
    """Seconds to the integer nanoseconds the node keys stamps by."""
    return round(t * 1e9)


class SensorScript:
    """Publishes one agent's inputs and records its answers.

    :param context: the test's rclpy context.
    :param agent_id: the agent under test.
    :param neighbors: its neighbor ids.
    :param mode: 'lockstep' or 'realtime' (the QoS to publish with).
    :param gnss: also publish ``/agent_0/gnss`` (leader).
    """

    def __init__(self, context: Context, agent_id: int, neighbors: Iterable[int], mode: str = "lockstep",
                 gnss: bool = False) -> None:
        self.node = Node("sensor_script", context=context)
        self.agent_id = agent_id
        qos = topics.sensor_qos(mode)
        self._own = self.node.create_publisher(BodyMotion, topics.motion_topic(agent_id), qos)
        self._poses = {j: self.node.create_publisher(RelativePose, topics.relative_pose_topic(agent_id, j), qos)
                       for j in neighbors}
        self._motions = {j: self.node.create_publisher(BodyMotion, topics.neighbor_motion_topic(agent_id, j), qos)
                         for j in neighbors}
        self._gnss = self.node.create_publisher(PointStamped, topics.GNSS_TOPIC, qos) if gnss else None
        self._clock = self.node.create_publisher(Clock, topics.CLOCK_TOPIC, topics.clock_qos())
        self.cmds: dict[int, list[ControlInput]] = defaultdict(list)
        self.statuses: dict[int, list[FormationStatus]] = defaultdict(list)
        self.cmd_log: list[ControlInput] = []
        self.status_log: list[FormationStatus] = []
        self.mode_log: list[FormationStatus] = []
        self.node.create_subscription(ControlInput, topics.cmd_topic(agent_id), self._on_cmd,
                                      topics.command_qos(mode))
        self.node.create_subscription(FormationStatus, topics.status_topic(agent_id), self._on_status,
                                      topics.record_qos())
        self.node.create_subscription(FormationStatus, topics.mode_topic(agent_id), self.mode_log.append,
                                      topics.record_qos())

    def _on_cmd(self, msg: ControlInput) -> None:
        self.cmds[stamp_ns(msg.header.stamp)].append(msg)
        self.cmd_log.append(msg)

    def _on_status(self, msg: FormationStatus) -> None:
        self.statuses[stamp_ns(msg.header.stamp)].append(msg)
        self.status_log.append(msg)

    def publishers(self) -> list:
        """Every sensor publisher (the clock's excluded)."""
        pubs = [self._own, *self._poses.values(), *self._motions.values()]
        return pubs + ([self._gnss] if self._gnss is not None else [])

    def wait_ready(self, timeout_s: float = 10.0) -> bool:
        """Every sensor topic is matched by the agent, and its cmd and status reach us."""
        return wait_for(lambda: all(p.get_subscription_count() > 0 for p in self.publishers())
                        and self.node.count_publishers(topics.cmd_topic(self.agent_id)) > 0
                        and self.node.count_publishers(topics.status_topic(self.agent_id)) > 0, timeout_s)

    def clock(self, t: float) -> None:
        """Publish /clock = t."""
        self._clock.publish(Clock(clock=time_msg(ns(t))))

    @staticmethod
    def _motion_msg(who: int, t: float, motion: Motion) -> BodyMotion:
        msg = motion_message(who)
        fill_motion(msg, motion, stamp_of(t))
        return msg

    def own(self, t: float, motion: Motion = AT_REST, links_up: Sequence[int] = ()) -> None:
        """Publish the agent's own motion stamped t."""
        msg = self._motion_msg(self.agent_id, t, motion)
        msg.links_up = [int(j) for j in links_up]
        self._own.publish(msg)

    def link(self, t: float, sample: NeighborSample, parts: str = "pose+motion") -> None:
        """Publish neighbor ``sample.id``'s relative pose and/or motion stamped t."""
        j = sample.id
        if "pose" in parts.split("+"):
            pose = relative_pose_message(self.agent_id, j)
            fill_relative_pose(pose, sample, stamp_of(t))
            self._poses[j].publish(pose)
        if "motion" in parts.split("+"):
            self._motions[j].publish(self._motion_msg(j, t, sample.motion))

    def gnss(self, t: float, x: float, y: float) -> None:
        """Publish the leader's GNSS position stamped t."""
        msg = PointStamped()
        msg.header.stamp = time_msg(ns(t))
        msg.header.frame_id = "world"
        msg.point.x, msg.point.y = x, y
        self._gnss.publish(msg)

    def step(self, t: float, links: Sequence[NeighborSample], motion: Motion = AT_REST, own_first: bool = False,
             links_up: Sequence[int] | None = None) -> None:
        """One lockstep step: the links delivered at t, then (or first) the own motion listing them."""
        listed = sorted(sample.id for sample in links) if links_up is None else links_up
        if own_first:
            self.own(t, motion, listed)
        for sample in links:
            self.link(t, sample)
        if not own_first:
            self.own(t, motion, listed)

    def answered(self, t: float, timeout_s: float = 5.0) -> FormationStatus:
        """Wait for cmd and status stamped t; returns the status (raises on timeout)."""
        key = ns(t)
        if not wait_for(lambda: self.cmds.get(key) and self.statuses.get(key), timeout_s):
            raise AssertionError(f"no answer for t = {t} (answered: {sorted(self.cmds)})")
        return self.statuses[key][0]

    def cmd(self, t: float) -> ControlInput:
        """The first cmd stamped t."""
        return self.cmds[ns(t)][0]


def finite(values: Iterable[float]) -> bool:
    """True when every value is finite."""
    return all(math.isfinite(v) for v in values)
