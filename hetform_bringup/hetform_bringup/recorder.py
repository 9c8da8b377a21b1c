"""The recorder: a node of its own that writes every topic of a run into a bag (``bag.py``).

It subscribes raw (CDR bytes, no deserialisation) to a list of topics, each with a QoS that
matches the publishers it finds (``get_publishers_info_by_topic``): KEEP_LAST(1000), reliable
unless a publisher is best effort (a reliable reader would not match it), transient local if
every publisher is (to get what they sent before the match); it stores the publishers' offered
QoS in the bag as rosbag2 does.

Times. ``log_time`` is the node's ROS time at receipt with ``use_sim_time`` (like
``ros2 bag record --use-sim-time``), so a replay follows simulated time and the bag's
duration is the simulated duration; ``publish_time`` is the DDS source timestamp (wall);
the MCAP ``sequence`` is the publisher's DDS sequence number. ``--wall-time`` logs the wall
receive time instead.

Lockstep. The simulator counts the recorder as a participant (its ``participants``
parameter): once every requested topic has a matched publisher, the recorder publishes
``/hetform/recorder/progress`` (``rosgraph_msgs/Clock``) = the header stamp of the newest
``/sim/ground_truth`` it has written (0 before the first), after every ground-truth message
and as a heartbeat every 0.2 s wall time. The simulator waits for that topic before step 0
and never runs more than its window ahead of it, so nothing is dropped.

The scenario text and the generated parameter files go into the bag as MCAP attachments and
into ``metadata.yaml`` custom_data (``hetform.attachment.<name>``), together with the wall
receive times of the first and last ground-truth message (``hetform.wall_start_ns``,
``hetform.wall_end_ns``) from which the report computes the real-time factor. SIGINT,
SIGTERM and shutdown finalise the bag after taking what is still queued.

Taking. The recorder process (:func:`recorder_main`) takes the recorded topics itself
(:meth:`RecorderNode.take_pending`): one wait for all of them, then every ready topic drained.
An executor dispatches each message on its own (a wait set rebuilt from every subscription and
a Task per callback), which kept the recorder process at 100 % of a core, 90 us per message,
and made it the bottleneck of a recorded run (docs/realtime.md#recording). The executor still
runs the node's timers and anything else; in-process users spin the node on any executor as
usual, and the same callbacks record either way.
"""
from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.exceptions import InvalidHandle
from rclpy.executors import SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rclpy.subscription import Subscription
from rclpy.topic_endpoint_info import TopicEndpointInfo
from rosgraph_msgs.msg import Clock as ClockMsg

from hetform_agent.common import ns_to_stamp
from hetform_agent.topics import (AGENT_EVENTS_TOPIC, CLOCK_TOPIC, GNSS_TOPIC, GROUND_TRUTH_TOPIC, MARKERS_TOPIC,
                                  NO_SUBSCRIPTION_EVENTS, cmd_topic,
                                  motion_topic, neighbor_motion_topic, progress_topic, record_qos,
                                  RUN_STATS_TOPIC, mode_topic, relative_pose_topic, status_topic)
from hetform_bringup.bag import DEFAULT_CHUNK_SIZE, BagError, BagWriter, QosSpec, header_stamp_ns
from hetform_bringup.interfaces import InterfaceError, message_class, normalise_type
from hetform_bringup.processes import lower_priority

NODE_NAME = "recorder"
NODE_NAMESPACE = "/hetform"
RECORDER_NODE = f"{NODE_NAMESPACE}/{NODE_NAME}"
"""The recorder's fully qualified node name."""
SUBSCRIPTION_DEPTH = 1000
HEARTBEAT_PERIOD_S = 0.2
DISCOVERY_PERIOD_S = 0.1
DEFAULT_DISCOVERY_TIMEOUT_S = 15.0
DRAIN_QUIET_S = 0.1
DRAIN_MAX_S = 2.0
TAKE_WAIT_S = 0.01
"""Longest the recorder process waits for a recorded message before it runs its timers [s]."""
SCENARIO_ATTACHMENT = "scenario.yaml"
PARAMS_PREFIX = "params/"
ATTACHMENT_KEY = "hetform.attachment."
WALL_START_KEY = "hetform.wall_start_ns"
WALL_END_KEY = "hetform.wall_end_ns"
LOG_TIME_KEY = "hetform.log_time"
_GONE = (InvalidHandle, _rclpy.RCLError)  # a destroyed publisher, a context shut down
# Topics every ROS node has, never worth recording when discovering everything.
_IGNORED = ("/rosout", "/parameter_events")

TopicSpec = tuple[str, "str | None"]


class RecorderError(Exception):
    """Bad recorder input: a malformed topic, a topic not in the run, an unreadable attachment."""


_T = {
    "clock": "rosgraph_msgs/msg/Clock", "gt": "hetform_msgs/msg/GroundTruth",
    "markers": "visualization_msgs/msg/MarkerArray", "motion": "hetform_msgs/msg/BodyMotion",
    "pose": "hetform_msgs/msg/RelativePose", "cmd": "hetform_msgs/msg/ControlInput",
    "status": "hetform_msgs/msg/FormationStatus", "run_stats": "hetform_msgs/msg/RunStats",
    "gnss": "geometry_msgs/msg/PointStamped", "events": "hetform_msgs/msg/AgentEvent",
}


def graph_topics(node_ids: Iterable[int], edges: Iterable[tuple[int, int]], vehicle_leader: bool,
                 markers: bool = True) -> list[tuple[str, str]]:
    """Every topic of a run (docs/design.md#graph) with its type, in a stable order.

    :param node_ids: agents that run a controller node (own motion, cmd, status, mode).
    :param edges: (source j, target i) pairs: i's relative pose of j and j's motion as i hears it.
    :param vehicle_leader: the leader is a vehicle, so ``/agent_0/gnss`` exists.
    :param markers: the simulator publishes ``/sim/markers``.
    :returns: (topic, 'pkg/msg/Type') pairs.
    """
    topics = [(CLOCK_TOPIC, _T["clock"]), (GROUND_TRUTH_TOPIC, _T["gt"]), (RUN_STATS_TOPIC, _T["run_stats"]),
              (AGENT_EVENTS_TOPIC, _T["events"])]
    if markers:
        topics.append((MARKERS_TOPIC, _T["markers"]))
    if vehicle_leader:
        topics.append((GNSS_TOPIC, _T["gnss"]))
    for i in node_ids:
        topics += [(motion_topic(i), _T["motion"]), (cmd_topic(i), _T["cmd"]), (status_topic(i), _T["status"]),
                   (mode_topic(i), _T["status"])]
    for j, i in edges:
        topics += [(relative_pose_topic(i, j), _T["pose"]), (neighbor_motion_topic(i, j), _T["motion"])]
    return topics


def scenario_topics(scenario) -> list[tuple[str, str]]:
    """The topics of a :class:`hetform_bringup.scenario.Scenario` run, narrowed to its ``record.topics``.

    :raises RecorderError: ``record.topics`` names a topic the run does not have.
    """
    topics = graph_topics(scenario.node_ids, [(j, i) for j, i, _ in scenario.edges()],
                          scenario.leader.type == "vehicle", scenario.simulation.markers_rate_hz > 0)
    return select_topics(topics, scenario.record.topics)


def select_topics(topics: Sequence[tuple[str, str]], selection: Iterable[str]) -> list[tuple[str, str]]:
    """``topics`` narrowed to ``selection`` (all of them if it is empty), keeping their order.

    :raises RecorderError: for a selected topic that is not in ``topics``.
    """
    wanted = list(selection)
    if not wanted:
        return list(topics)
    known = {t for t, _ in topics}
    unknown = [t for t in wanted if t not in known]
    if unknown:
        raise RecorderError(f"not a topic of this run: {', '.join(unknown)}")
    return [(t, ty) for t, ty in topics if t in wanted]


def parse_topic(text: str) -> TopicSpec:
    """``/name`` or ``/name:pkg/msg/Type`` -> (topic, type or None).

    :raises RecorderError: not an absolute topic name, or a malformed type.
    """
    topic, _, type_name = text.partition(":")
    if not topic.startswith("/"):
        raise RecorderError(f"not an absolute topic name: '{text}'")
    if not type_name:
        return topic, None
    try:
        return topic, normalise_type(type_name)
    except InterfaceError as exc:
        raise RecorderError(str(exc)) from None


def qos_spec(profile: QoSProfile) -> QosSpec:
    """An rclpy profile (e.g. a publisher's, from the graph) as the bag stores it."""
    def ns(duration) -> int:
        return int(duration.nanoseconds)
    return QosSpec(history=profile.history.name.lower(), depth=int(profile.depth),
                   reliability=profile.reliability.name.lower(), durability=profile.durability.name.lower(),
                   liveliness=profile.liveliness.name.lower(), deadline_ns=ns(profile.deadline),
                   lifespan_ns=ns(profile.lifespan),
                   liveliness_lease_duration_ns=ns(profile.liveliness_lease_duration),
                   avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def subscription_qos(offered: Sequence[QoSProfile]) -> QoSProfile:
    """A subscription QoS that matches every given publisher and keeps a deep queue.

    Reliable unless some publisher is best effort (a reliable reader does not match it);
    transient local only if every publisher offers it (to receive their history).
    """
    best_effort = any(p.reliability == ReliabilityPolicy.BEST_EFFORT for p in offered)
    latched = bool(offered) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=SUBSCRIPTION_DEPTH,
                      reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _stamp_msg(ns: int) -> ClockMsg:
    msg = ClockMsg()
    msg.clock.sec, msg.clock.nanosec = ns_to_stamp(ns)
    return msg


class RecorderNode(Node):
    """Node ``/hetform/recorder``: records the given topics into a new bag.

    :param bag: the bag folder to create.
    :param topics: (topic, type) pairs; a None type is taken from the publisher. ``None``
        records every topic that appears (except ``/rosout``, ``/parameter_events`` and its own
        progress) and is ready once ``/sim/ground_truth`` is matched.
    :param attachments: name -> text or bytes, stored as attachments and custom_data.
    :param use_sim_time: log_time from ROS time (``/clock``); else the wall receive time.
    :param discovery_timeout_s: after this long without every topic matched, report progress
        anyway (and warn) so a run never waits for a topic that will not come.
    :param writer_options: passed to :class:`~hetform_bringup.bag.BagWriter`.
    :raises BagError: the bag cannot be created.
    """

    def __init__(self, bag: str | Path, topics: Sequence[TopicSpec] | None, *,
                 attachments: Mapping[str, str | bytes] | None = None, use_sim_time: bool = True,
                 discovery_timeout_s: float = DEFAULT_DISCOVERY_TIMEOUT_S, context: Context | None = None,
                 **writer_options) -> None:
        writer = BagWriter(bag, **writer_options)  # first: a bad bag path must not leave a node behind
        super().__init__(NODE_NAME, namespace=NODE_NAMESPACE, context=context, parameter_overrides=[
            Parameter("use_sim_time", Parameter.Type.BOOL, use_sim_time)])
        self._writer = writer
        self._lock = threading.Lock()
        self._use_sim_time = use_sim_time
        self._clock = self.get_clock()
        self._discover_all = topics is None
        self._pending: dict[str, str | None] = {} if topics is None else dict(topics)
        self._requested = [] if topics is None else [t for t, _ in topics]
        self._recorded: dict[str, Subscription] = {}
        self._wait_set = None  # take_pending's, rebuilt when a topic is added
        self._skipped: set[str] = set()  # types that are not installed: logged once
        self._progress_topic = progress_topic(NODE_NAME)
        self._progress_ns = 0
        self._wall_start_ns: int | None = None
        self._wall_end_ns = 0
        self._received = 0
        self._ready = False
        self._started = time.monotonic()
        self._discovery_timeout_s = discovery_timeout_s
        for name, data in (attachments or {}).items():
            self._writer.attach(name, data, "text/yaml" if name.endswith((".yaml", ".yml")) else "text/plain")
            self._writer.custom_data[ATTACHMENT_KEY + name] = data if isinstance(data, str) else data.decode()
        self._progress = self.create_publisher(ClockMsg, self._progress_topic, record_qos())
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._discovery_timer = self.create_timer(DISCOVERY_PERIOD_S, self._discover, clock=steady)
        self._heartbeat = self.create_timer(HEARTBEAT_PERIOD_S, self._beat, clock=steady)
        self.context.on_shutdown(self.finish)  # rclpy.shutdown() finalises the bag too
        self._discover()

    @property
    def bag_path(self) -> Path:
        """The bag folder being written."""
        return self._writer.path

    @property
    def received(self) -> int:
        """Messages written so far, all topics."""
        return self._received

    @property
    def ready(self) -> bool:
        """Every requested topic is subscribed and matched (or the discovery timeout passed)."""
        return self._ready

    def summary(self) -> dict[str, int]:
        """Messages written per topic; requested topics never seen count 0."""
        with self._lock:
            counts = dict.fromkeys(self._requested, 0)
            counts.update(self._writer.counts)
        return counts

    def _discover(self) -> None:
        if self._discover_all:
            for topic, types in self.get_topic_names_and_types():
                if (topic not in self._recorded and topic not in self._skipped and topic not in _IGNORED
                        and topic != self._progress_topic):
                    self._pending.setdefault(topic, types[0] if types else None)
        for topic in list(self._pending):
            publishers = self.get_publishers_info_by_topic(topic)
            if publishers:
                self._subscribe(topic, self._pending.pop(topic), publishers)
        if not self._ready:
            self._ready = self._all_matched()
            timed_out = time.monotonic() - self._started > self._discovery_timeout_s
            if self._ready:
                self.get_logger().info(f"recording {len(self._recorded)} topics into {self.bag_path}")
            elif timed_out:
                self._ready = True
                missing = sorted(self._pending) or sorted(t for t, s in self._recorded.items()
                                                          if not s.get_publisher_count())
                self.get_logger().warning(f"no publisher after {self._discovery_timeout_s:.0f} s: {', '.join(missing)}")
            if self._ready:
                self._beat()
        if self._ready and not self._pending and not self._discover_all:
            self._discovery_timer.cancel()

    def _all_matched(self) -> bool:
        if self._discover_all:
            sub = self._recorded.get(GROUND_TRUTH_TOPIC)
            return sub is not None and sub.get_publisher_count() > 0
        return not self._pending and all(s.get_publisher_count() > 0 for s in self._recorded.values())

    def _subscribe(self, topic: str, type_name: str | None, publishers: Sequence[TopicEndpointInfo]) -> None:
        advertised = normalise_type(publishers[0].topic_type)
        if type_name is not None and type_name != advertised:
            self.get_logger().warning(f"{topic}: expected {type_name}, the publisher offers {advertised}")
        type_name = type_name or advertised
        try:
            msg_type = message_class(type_name)
        except InterfaceError as exc:
            self.get_logger().error(f"{topic}: not recorded ({exc})")
            self._skipped.add(topic)
            return
        offered = [p.qos_profile for p in publishers]
        with self._lock:
            channel = self._writer.add_channel(topic, type_name, [qos_spec(q) for q in offered])
        self._recorded[topic] = self.create_subscription(
            msg_type, topic, self._callback(channel, topic == GROUND_TRUTH_TOPIC), subscription_qos(offered), raw=True,
            event_callbacks=NO_SUBSCRIPTION_EVENTS)

    def take_pending(self, timeout_s: float) -> int | None:
        """Record every message queued on the recorded topics, waiting up to ``timeout_s`` for one.

        :returns: the messages recorded, or None when no topic is subscribed yet (nothing to wait on).
        """
        if not self._recorded:
            return None
        if self._wait_set is None or len(self._wait_set[1]) != len(self._recorded):
            # Rebuilt only when a topic is added: the per-call work is one C call per topic.
            by_pointer = {s.handle.pointer: s for s in self._recorded.values()}
            self._wait_set = (_rclpy.WaitSet(len(by_pointer), 0, 0, 0, 0, 0, self.context.handle), by_pointer)
        wait_set, by_pointer = self._wait_set
        wait_set.clear_entities()
        for subscription in by_pointer.values():
            wait_set.add_subscription(subscription.handle)
        wait_set.wait(int(timeout_s * 1e9))
        taken = 0
        for pointer in wait_set.get_ready_entities("subscription"):
            subscription = by_pointer[pointer]
            with subscription.handle:
                while (taken_message := subscription.handle.take_message(subscription.msg_type, True)) is not None:
                    subscription.callback(*taken_message)
                    taken += 1
        return taken

    def _callback(self, channel: int, ground_truth: bool) -> Callable[[bytes, dict], None]:
        def on_message(data: bytes, info: dict) -> None:
            self._record(channel, data, info, ground_truth)
        return on_message

    def _record(self, channel: int, data: bytes, info: dict, ground_truth: bool) -> None:
        if self._use_sim_time:
            # The clock's integer nanoseconds: Clock.now() builds a Time, a fifth of the recorder's CPU.
            clock = self._clock.handle
            with clock:
                log_ns = clock.get_now().nanoseconds
        else:
            log_ns = info["received_timestamp"]
        with self._lock:
            if self._writer.finished:
                return
            self._writer.write(channel, data, log_ns, info["source_timestamp"],
                               info.get("publication_sequence_number") or 0)
            self._received += 1
            if ground_truth:
                self._progress_ns = max(self._progress_ns, header_stamp_ns(data))
                if self._wall_start_ns is None:
                    self._wall_start_ns = info["received_timestamp"]
                self._wall_end_ns = info["received_timestamp"]
        if ground_truth:
            self._publish_progress()

    def _beat(self) -> None:
        with self._lock:
            self._writer.flush_if_due()
        if self._ready:
            self._publish_progress()

    def _publish_progress(self) -> None:
        if self._writer.finished:
            return
        try:
            self._progress.publish(_stamp_msg(self._progress_ns))
        except _GONE:
            pass  # destroy_node() or shutdown raced an in-flight callback: nothing left to report

    def finish(self) -> Path:
        """Finalise the bag (idempotent); later messages are ignored. Returns the bag folder."""
        with self._lock:
            if not self._writer.finished:
                custom = self._writer.custom_data
                custom[LOG_TIME_KEY] = "ros_time_use_sim_time" if self._use_sim_time else "wall_receive_time"
                if self._wall_start_ns is not None:
                    custom[WALL_START_KEY] = str(self._wall_start_ns)
                    custom[WALL_END_KEY] = str(self._wall_end_ns)
            return self._writer.finish()

    def destroy_node(self) -> None:
        """Finalise the bag, then destroy the node."""
        self.finish()
        super().destroy_node()


def format_summary(bag: Path, counts: Mapping[str, int]) -> str:
    """The per-topic message counts of a recording, one topic a line."""
    lines = [f"recorded {sum(counts.values())} messages on {len(counts)} topics into {bag}"]
    lines += [f"  {topic:<56} {n:>8}" for topic, n in counts.items()]
    return "\n".join(lines)


def _read_attachments(args: argparse.Namespace) -> dict[str, str]:
    files: list[tuple[str, str]] = []
    if args.scenario:
        files.append((SCENARIO_ATTACHMENT, args.scenario))
    files += [(PARAMS_PREFIX + Path(p).name, p) for p in args.params]
    for item in args.attach:
        name, sep, path = item.partition("=")
        if not sep or not name:
            raise RecorderError(f"--attach wants NAME=FILE, got '{item}'")
        files.append((name, path))
    out = {}
    for name, path in files:
        try:
            out[name] = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise RecorderError(f"cannot read {path}: {getattr(exc, 'strerror', None) or exc}") from None
    return out


def _topics_from_args(args: argparse.Namespace) -> list[TopicSpec] | None:
    if args.all:
        return None
    if args.topic:
        return [parse_topic(t) for t in args.topic]
    if args.scenario:
        from hetform_bringup.scenario import ScenarioError, load
        try:
            return scenario_topics(load(args.scenario))
        except ScenarioError as exc:
            raise RecorderError(exc.lines()[0]) from None
    return None


def build_parser() -> argparse.ArgumentParser:
    """Arguments of the recorder process."""
    parser = argparse.ArgumentParser(prog="python -m hetform_bringup.recorder",
                                     description="Record hetform topics into a rosbag2/MCAP bag.")
    parser.add_argument("bag", help="bag folder to create")
    parser.add_argument("--topic", action="append", default=[], metavar="NAME[:TYPE]",
                        help="a topic to record (repeatable); default: the scenario's topics")
    parser.add_argument("--all", action="store_true", help="record every topic that appears")
    parser.add_argument("--scenario", help="scenario file: attached, and gives the topics if --topic is absent")
    parser.add_argument("--params", action="append", default=[], metavar="FILE",
                        help="a generated parameter file to attach (repeatable)")
    parser.add_argument("--attach", action="append", default=[], metavar="NAME=FILE",
                        help="any other text file to attach (repeatable)")
    parser.add_argument("--wall-time", action="store_true", help="log wall receive time, not ROS time")
    parser.add_argument("--discovery-timeout", type=float, default=DEFAULT_DISCOVERY_TIMEOUT_S, metavar="S",
                        help="report progress after this long even if some topic has no publisher")
    parser.add_argument("--chunk-size", type=int, default=DEFAULT_CHUNK_SIZE, metavar="BYTES",
                        help="uncompressed bytes per MCAP chunk: what a SIGKILL can lose at most")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing bag folder")
    parser.add_argument("--niceness", type=int, default=0, metavar="N",
                        help="once the first message is recorded, lower this process's priority by N")
    return parser


def recorder_main(argv: Sequence[str] | None = None) -> int:
    """Run the recorder as its own process until SIGINT or SIGTERM; prints the per-topic counts.

    :returns: 0, or 1 (one line on stderr) for bad input.
    """
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    args = build_parser().parse_args(argv)
    try:
        if not 0 <= args.niceness <= 19:
            raise RecorderError(f"--niceness must be 0..19 (a lower priority), got {args.niceness}")
        topics = _topics_from_args(args)
        attachments = _read_attachments(args)
    except RecorderError as exc:
        print(f"recorder: error: {exc}", file=sys.stderr)
        return 1
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    try:
        try:
            node = RecorderNode(args.bag, topics, attachments=attachments, use_sim_time=not args.wall_time,
                                discovery_timeout_s=args.discovery_timeout, overwrite=args.overwrite,
                                chunk_size=args.chunk_size)
        except BagError as exc:
            print(f"recorder: error: {exc}", file=sys.stderr)
            return 1
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        # At full priority until the run is under way: the simulator waits for the recorder before
        # its first step, and a niced recorder starved by the nodes starting beside it was the
        # last participant in (docs/realtime.md#recording).
        yield_by = args.niceness
        while not stop.is_set():
            if node.take_pending(TAKE_WAIT_S) is None:
                executor.spin_once(timeout_sec=TAKE_WAIT_S)
            else:
                executor.spin_once(timeout_sec=0.0)  # the timers; the topics were just drained
            if yield_by and node.received:
                lower_priority(yield_by)
                yield_by = 0
        drain(executor, node)
        node.finish()
        print(format_summary(node.bag_path, node.summary()), flush=True)
        executor.remove_node(node)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
    return 0


def drain(executor: SingleThreadedExecutor, node: RecorderNode) -> None:
    """Take what is still queued after a stop request, until the queues stay quiet."""
    end = time.monotonic() + DRAIN_MAX_S
    quiet_since = time.monotonic()
    while time.monotonic() < end and time.monotonic() - quiet_since < DRAIN_QUIET_S:
        before = node.received
        if node.take_pending(0.02) is None:
            executor.spin_once(timeout_sec=0.02)
        if node.received != before:
            quiet_since = time.monotonic()


if __name__ == "__main__":
    sys.exit(recorder_main())
