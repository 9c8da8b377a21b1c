"""Scripted stand-in agents (and a stand-in recorder) for simulator tests and the step-rate benchmark.

A stand-in is the agent side of the lockstep protocol and nothing else: it subscribes to
exactly the topics a real agent subscribes to (own motion, relative pose + motion of each
neighbor, and GNSS for agent 0, a vehicle leader), and answers every own-motion stamp with a
command stamped the same, re-sending its cached answer when a stamp repeats. Messages are taken raw (CDR) and only the stamp is decoded,
so a stand-in costs the simulator's executor as little as possible; ``record=True`` also keeps
every received message, deserialised, for assertions.
"""
from __future__ import annotations

import math
import struct
from typing import Callable, Sequence

from geometry_msgs.msg import PointStamped
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock as ClockMsg

from hetform_agent import topics
from hetform_agent.vehicles import PARAMETER_SETS
from hetform_msgs.msg import BodyMotion, ControlInput, GroundTruth, RelativePose

CommandFn = Callable[[float], Sequence[float]]
"""t -> the two physical inputs to answer step t with."""

_STAMP = struct.Struct("<iI")
"""builtin_interfaces/Time at the start of a Header, right after the 4-byte CDR encapsulation."""


def raw_stamp(data: bytes) -> tuple[int, int]:
    """(sec, nanosec) of the header stamp of a raw CDR message that starts with a std_msgs/Header."""
    return _STAMP.unpack_from(data, 4)


class StandinAgent(Node):
    """A lockstep stand-in for agent ``agent_id``: answers each own-motion stamp with a command.

    :param context: the rclpy context.
    :param agent_id: the agent it stands in for.
    :param neighbors: ids j of its in-edges j -> agent_id.
    :param command: the fixed physical inputs, or a function of the step time returning them.
    :param actuator_names: names sent with each command.
    :param mode: ``lockstep`` or ``realtime`` (picks the topics' QoS).
    :param record: keep every received message (``motions``, ``links[(kind, j)]``, ``gnss``).
    :param answer: False makes a dead agent that hears everything and never answers.
    :param stop_at: from the first step at t >= stop_at [s] on, the agent destroys its command
        publisher and falls silent (a crashed agent node leaving the graph).
    :param silent: (t0, t1): steps with t0 <= t < t1 [s] go unanswered (a node that hangs for a
        while, then recovers).
    :param drop_first: the first this many own-motion messages are ignored, as if lost.
    """

    def __init__(self, context: Context, agent_id: int, neighbors: Sequence[int] = (),
                 command: Sequence[float] | CommandFn = (0.0, 0.0),
                 actuator_names: Sequence[str] = ("F", "T"), mode: str = "lockstep",
                 record: bool = False, answer: bool = True, stop_at: float | None = None,
                 silent: tuple[float, float] | None = None, drop_first: int = 0) -> None:
        super().__init__("controller", namespace=topics.agent_namespace(agent_id), context=context,
                         start_parameter_services=False)
        self.agent_id = agent_id
        self.answer = answer
        self.record = record
        self.stop_at = stop_at
        self.silent = silent
        self.drop_first = drop_first
        self._command_fn: CommandFn = command if callable(command) else (lambda _t, c=tuple(command): c)
        self._names = list(actuator_names)
        sensor_qos = topics.sensor_qos(mode)
        # Default QoS-event handlers are waitables rebuilt into every wait set: skip them for speed.
        sub_events = SubscriptionEventCallbacks(use_default_callbacks=False)
        self._pub = self.create_publisher(ControlInput, topics.cmd_topic(agent_id), topics.command_qos(mode),
                                          event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))
        self.create_subscription(BodyMotion, topics.motion_topic(agent_id), self._on_motion, sensor_qos,
                                 raw=True, event_callbacks=sub_events)
        self.gnss: list[PointStamped] = []
        if agent_id == 0:  # a vehicle leader hears its GNSS (docs/design.md#graph)
            self.create_subscription(PointStamped, topics.GNSS_TOPIC, self._link_recorder(self.gnss, PointStamped),
                                     sensor_qos, raw=True, event_callbacks=sub_events)
        self.motions: list[BodyMotion] = []
        self.links: dict[tuple[str, int], list] = {}
        for j in neighbors:
            for kind, msg_type, topic in (("relative_pose", RelativePose, topics.relative_pose_topic(agent_id, j)),
                                          ("motion", BodyMotion, topics.neighbor_motion_topic(agent_id, j))):
                received = self.links.setdefault((kind, j), [])
                self.create_subscription(
                    msg_type, topic, self._link_recorder(received, msg_type), sensor_qos,
                    raw=True, event_callbacks=sub_events)
        self.answered = 0
        self.repeats = 0
        self._last_stamp: tuple[int, int] | None = None
        self._cmd = ControlInput(id=agent_id, actuator_names=self._names)

    def _link_recorder(self, received: list, msg_type: type) -> Callable[[bytes], None]:
        """A raw callback that deserialises into ``received`` when recording."""
        def on_link(data: bytes) -> None:
            if self.record:
                received.append(deserialize_message(data, msg_type))
        return on_link

    def _on_motion(self, data: bytes) -> None:
        if self.drop_first > 0:
            self.drop_first -= 1
            return
        if self.record:
            self.motions.append(deserialize_message(data, BodyMotion))
        if not self.answer:
            return
        stamp = raw_stamp(data)
        t = stamp[0] + stamp[1] * 1e-9
        if self.stop_at is not None and t >= self.stop_at - 1e-9:
            self.answer = False
            self.destroy_publisher(self._pub)
            return
        if self.silent is not None and self.silent[0] - 1e-9 <= t < self.silent[1] - 1e-9:
            return
        if stamp == self._last_stamp:
            self.repeats += 1
        else:
            self._cmd.header.stamp.sec, self._cmd.header.stamp.nanosec = stamp
            self._cmd.actuators = [float(u) for u in self._command_fn(t)]
            self._last_stamp = stamp
            self.answered += 1
        self._pub.publish(self._cmd)


def nan_at(t_bad: float, command: CommandFn) -> CommandFn:
    """``command``, except a NaN first input at the step t_bad [s]."""
    def fn(t: float) -> Sequence[float]:
        values = command(t)
        return (math.nan, values[1]) if abs(t - t_bad) < 1e-6 else values
    return fn


def vehicle_parameters(agent_id: int, set_name: str) -> dict[str, object]:
    """``agent_<id>.vehicle.*`` simulator parameters of a named parameter set (e.g. ``eq29``)."""
    kind, values = PARAMETER_SETS[set_name]
    params: dict[str, object] = {f"agent_{agent_id}.vehicle.kind": kind}
    params.update({f"agent_{agent_id}.vehicle.{name}": float(v) for name, v in values.items()})
    return params


def overrides(params: dict[str, object]) -> list[Parameter]:
    """ROS parameter overrides for a SimulatorNode from a flat name -> value mapping."""
    return [Parameter(name, value=value) for name, value in params.items()]


class StandinRecorder(Node):
    """A lockstep participant like the recorder: keeps every ground truth, reports its progress.

    It announces itself (progress stamp 0) once its ground-truth subscription is matched, then
    reports the stamp of each ground truth it has stored, up to ``stall_after`` [s] if given
    (a recorder that hangs).

    :param context: the rclpy context.
    :param name: its participant name (``/hetform/<name>/progress``).
    :param stall_after: stop reporting after the ground truth of this time [s]; None: never.
    """

    def __init__(self, context: Context, name: str = "recorder", stall_after: float | None = None) -> None:
        super().__init__(name, namespace="/hetform", context=context, start_parameter_services=False)
        self.truths: list[GroundTruth] = []
        self.stall_after = stall_after
        self._progress = ClockMsg()
        self._pub = self.create_publisher(ClockMsg, topics.progress_topic(name), topics.record_qos())
        self._sub = self.create_subscription(GroundTruth, topics.GROUND_TRUTH_TOPIC, self._on_truth,
                                             topics.record_qos())
        self._hello = self.create_timer(0.01, self._announce, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _announce(self) -> None:
        if self._sub.get_publisher_count() and self._pub.get_subscription_count():
            self._hello.cancel()
            self._pub.publish(self._progress)

    def _on_truth(self, msg: GroundTruth) -> None:
        self.truths.append(msg)
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if self.stall_after is None or t <= self.stall_after + 1e-9:
            self._progress.clock = msg.header.stamp
            self._pub.publish(self._progress)


def truth_key(msg: GroundTruth) -> tuple:
    """Every field of a ground truth as plain Python values, for exact comparison."""
    return (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id, tuple(
        (v.id, v.vehicle_type, v.x, v.y, v.theta, v.v_x, v.v_y, v.omega,
         tuple(v.actuators), tuple(float(e) for e in v.formation_error)) for v in msg.vehicles))


def stamp_seconds(stamp) -> float:
    """A message stamp in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9
