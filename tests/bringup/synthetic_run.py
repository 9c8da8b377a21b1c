"""A small synthetic run with a known ground truth, for the bag, recorder and report tests.

Graph: virtual leader 0, followers 1 (diff_drive) <- 0, 2 (vessel_diagonal) <- {0: 0.5, 1: 0.5}.
The formation error of follower i is e_i(t) = A_i exp(-t/TAU) (cos t, sin t) in position and
B_i exp(-t/TAU) in heading, so the RMS over followers is sqrt(mean A_i^2) exp(-t/TAU).
Edge 1 -> 2 breaks at BREAK_S (its relative pose and motion are no longer delivered) and
agent 2 then reports DEGRADED. Also the fixtures of the in-process ROS tests.
"""
from __future__ import annotations

import math
import os

import pytest
import rclpy
from rclpy.context import Context
from rosgraph_msgs.msg import Clock
from visualization_msgs.msg import Marker, MarkerArray

from hetform_agent.topics import (CLOCK_TOPIC, GROUND_TRUTH_TOPIC, MARKERS_TOPIC, clock_qos, cmd_topic,
                                  command_qos, markers_qos, motion_topic, neighbor_motion_topic, record_qos,
                                  relative_pose_topic, sensor_qos, status_topic)
from hetform_bringup.testing import BackgroundExecutor, unique_domain_id
from hetform_msgs.msg import BodyMotion, ControlInput, FormationStatus, GroundTruth, RelativePose, VehicleState

DT_S = 0.05
TAU_S = 2.0
BREAK_S = 2.0
AMPLITUDE = {1: 1.2, 2: 0.8}
HEADING_AMPLITUDE = {1: 0.3, 2: -0.2}
KINDS = {0: "virtual", 1: "diff_drive", 2: "vessel_diagonal"}
EDGES = ((0, 1), (0, 2), (1, 2))
FOLLOWERS = (1, 2)

TOPICS = [
    (CLOCK_TOPIC, "rosgraph_msgs/msg/Clock"),
    (GROUND_TRUTH_TOPIC, "hetform_msgs/msg/GroundTruth"),
    (MARKERS_TOPIC, "visualization_msgs/msg/MarkerArray"),
] + [t for i in FOLLOWERS for t in (
    (motion_topic(i), "hetform_msgs/msg/BodyMotion"),
    (cmd_topic(i), "hetform_msgs/msg/ControlInput"),
    (status_topic(i), "hetform_msgs/msg/FormationStatus"))
] + [t for j, i in EDGES for t in (
    (relative_pose_topic(i, j), "hetform_msgs/msg/RelativePose"),
    (neighbor_motion_topic(i, j), "hetform_msgs/msg/BodyMotion"))]

MESSAGE_TYPES = {
    "rosgraph_msgs/msg/Clock": Clock, "hetform_msgs/msg/GroundTruth": GroundTruth,
    "visualization_msgs/msg/MarkerArray": MarkerArray, "hetform_msgs/msg/BodyMotion": BodyMotion,
    "hetform_msgs/msg/ControlInput": ControlInput, "hetform_msgs/msg/FormationStatus": FormationStatus,
    "hetform_msgs/msg/RelativePose": RelativePose,
}
TYPE_OF = dict(TOPICS)


def qos_of(topic: str):
    """The QoS the real publisher of ``topic`` offers in lockstep mode (hetform_agent.topics)."""
    if topic == CLOCK_TOPIC:
        return clock_qos()
    if topic == MARKERS_TOPIC:
        return markers_qos()
    if topic == GROUND_TRUTH_TOPIC or topic.endswith("/status"):
        return record_qos()
    if topic.endswith("/cmd"):
        return command_qos("lockstep")
    return sensor_qos("lockstep")


def t_of(k: int) -> float:
    """Time of step k [s]."""
    return round(k * DT_S, 9)


def stamp_ns(k: int) -> int:
    """Stamp of step k [ns]."""
    return round(k * DT_S * 1e9)


def _stamp(msg, k: int) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns(k), 1_000_000_000)


def error(i: int, t: float) -> tuple[float, float, float]:
    """The true formation error (x, y, theta) of follower i at t; zeros for the leader."""
    if i not in AMPLITUDE:
        return 0.0, 0.0, 0.0
    decay = math.exp(-t / TAU_S)
    return AMPLITUDE[i] * decay * math.cos(t), AMPLITUDE[i] * decay * math.sin(t), HEADING_AMPLITUDE[i] * decay


def pose(i: int, t: float) -> tuple[float, float, float]:
    """True pose of vehicle i at t: the leader on (t, 0), followers at offsets plus their error."""
    offsets = {0: (0.0, 0.0), 1: (-2.0, 2.0), 2: (-2.0, -2.0)}
    ex, ey, eth = error(i, t)
    return t + offsets[i][0] + ex, offsets[i][1] + ey, eth


def link_up(j: int, i: int, t: float) -> bool:
    """Edge j -> i delivers at t."""
    return not ((j, i) == (1, 2) and t >= BREAK_S - 1e-9)


def mode(i: int, t: float) -> int:
    """The mode agent i reports at t."""
    return FormationStatus.DEGRADED if i == 2 and t >= BREAK_S - 1e-9 else FormationStatus.NOMINAL


def ground_truth(k: int) -> GroundTruth:
    """/sim/ground_truth at step k."""
    t = t_of(k)
    msg = GroundTruth()
    _stamp(msg, k)
    for i in (0, 1, 2):
        x, y, theta = pose(i, t)
        msg.vehicles.append(VehicleState(id=i, vehicle_type=KINDS[i], x=x, y=y, theta=theta,
                                         actuators=[0.1 * i, -0.1 * i] if i else [],
                                         formation_error=list(error(i, t))))
    return msg


def step_messages(k: int) -> list[tuple[str, object]]:
    """Every message of step k in the simulator's publication order, then the agents' answers."""
    t = t_of(k)
    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = divmod(stamp_ns(k), 1_000_000_000)
    out: list[tuple[str, object]] = [(CLOCK_TOPIC, clock), (GROUND_TRUTH_TOPIC, ground_truth(k))]
    for j, i in EDGES:
        if link_up(j, i, t):
            rel = RelativePose(observer_id=i, target_id=j, dx=1.0 + t, dy=-0.5, dtheta=0.1)
            _stamp(rel, k)
            motion = BodyMotion(id=j, heading=0.2 * t)
            _stamp(motion, k)
            out += [(relative_pose_topic(i, j), rel), (neighbor_motion_topic(i, j), motion)]
    for i in FOLLOWERS:
        own = BodyMotion(id=i, heading=pose(i, t)[2], links_up=[j for j, n in EDGES if n == i and link_up(j, i, t)])
        own.header.frame_id = f"agent_{i}/base_link"
        _stamp(own, k)
        out.append((motion_topic(i), own))
    if k % 5 == 0:
        marker = Marker(ns="vehicles", id=0, type=Marker.ARROW)
        marker.header.frame_id = "world"
        _stamp(marker, k)
        out.append((MARKERS_TOPIC, MarkerArray(markers=[marker])))
    for i in FOLLOWERS:
        cmd = ControlInput(id=i, tau1=0.5, tau2=-0.25 * i, actuator_names=["F", "T"], actuators=[1.0, 2.0])
        _stamp(cmd, k)
        status = FormationStatus(id=i, formation_error=list(error(i, t)), z=[0.0, 0.1, 0.2], s=0.01 * k,
                                 mode=mode(i, t), neighbors_used=[j for j, n in EDGES if n == i and link_up(j, i, t)],
                                 weights_used=[1.0])
        _stamp(status, k)
        out += [(cmd_topic(i), cmd), (status_topic(i), status)]
    return out


# --- fixtures for in-process ROS tests ------------------------------------------------------

@pytest.fixture
def private_context():
    """A Context whose nodes discover only each other (ROS_AUTOMATIC_DISCOVERY_RANGE=OFF).

    Counting tests need this: a concurrent test run on the machine that happens to pick the same
    DDS domain would otherwise add its /agent_1/cmd messages to ours.
    """
    previous = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "OFF"  # read by rclpy.init
    context = Context()
    try:
        rclpy.init(context=context, domain_id=unique_domain_id())
    finally:
        if previous is None:
            del os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]
        else:
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = previous
    yield context
    context.try_shutdown()


@pytest.fixture
def private_executor(private_context):
    """A background executor on :func:`private_context`."""
    background = BackgroundExecutor(private_context)
    yield background
    background.shutdown()
