"""``hetform replay``: republish a recording's bytes with the original timing, like ``ros2 bag play --clock``.

Messages go out in log-time order, as the recorded CDR bytes (``Publisher.publish(bytes)``,
never deserialised), spaced as their log times were, divided by ``--rate``. Since the
recorder logs ROS time (``use_sim_time``), that is the simulated timing.

Time source. If the bag holds ``/clock`` (and it is selected), the recorded clock is
republished like any topic; otherwise the player publishes ``/clock`` itself from the log
times: before each message whose log time is newer, and every 25 ms across longer gaps (what
``ros2 bag play --clock`` does at its default 40 Hz). Either way there is one clock source,
so nodes with ``use_sim_time`` follow the replay. ``--no-clock`` turns the synthesised
clock off. With ``--loop`` the clock jumps back at each restart, as ``ros2 bag play --loop``.

Publishers offer the strongest QoS the recorded publishers offered (reliability, durability),
with a queue of at least 100, so whoever could subscribe to the original can subscribe to the
replay.
"""
from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from typing import Sequence

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as ClockMsg

from hetform_agent.common import EXIT_FAILED, EXIT_OK, ns_to_stamp
from hetform_agent.topics import CLOCK_TOPIC, clock_qos
from hetform_bringup.bag import BAG_ARGUMENT_HELP, BagError, BagReader, QosSpec
from hetform_bringup.interfaces import InterfaceError, message_class

CLOCK_PERIOD_S = 0.025
MIN_DEPTH = 100
DEFAULT_WAIT_S = 5.0


class ReplayError(Exception):
    """Bad replay options (rate, a topic whose type is not installed)."""


def replay_qos(offered: Sequence[QosSpec]) -> QoSProfile:
    """The QoS a replay publisher offers for a topic recorded with these publisher profiles.

    The strongest any recorded publisher offered, so every reader that matched one of them
    matches the replay: reliable unless all were best effort (a reliable writer serves both
    kinds of reader), transient local if any was; depth at least :data:`MIN_DEPTH`.
    """
    best_effort = bool(offered) and all(q.reliability == "best_effort" for q in offered)
    latched = any(q.durability == "transient_local" for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=max([q.depth for q in offered] + [MIN_DEPTH]),
        reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class Player:
    """Republishes a bag through ``node``'s publishers (one per selected topic, plus ``/clock``).

    :param node: any rclpy node; it need not be spun (publishing needs no executor).
    :param reader: the open bag.
    :param topics: topics to replay (default: all).
    :param rate: speed factor (2 = twice as fast).
    :param loop: start again at the end until stopped.
    :param clock: publish ``/clock`` from the log times when the bag has no selected ``/clock``.
    :raises BagError: a topic is not in the bag.
    :raises ReplayError: rate not positive, or a type that is not installed.
    """

    def __init__(self, node: Node, reader: BagReader, *, topics: Sequence[str] | None = None, rate: float = 1.0,
                 loop: bool = False, clock: bool = True) -> None:
        if not rate > 0:
            raise ReplayError(f"--rate must be positive, got {rate}")
        self._reader = reader
        self._rate = rate
        self._loop = loop
        self.topics = reader.check_topics(topics) if topics else list(reader.topics)
        self._publishers = {}
        for topic in self.topics:
            info = reader.topics[topic]
            try:
                msg_type = message_class(info.type_name)
            except InterfaceError as exc:
                raise ReplayError(f"{topic}: {exc}") from None
            self._publishers[topic] = node.create_publisher(msg_type, topic, replay_qos(info.qos))
        self._clock = (node.create_publisher(ClockMsg, CLOCK_TOPIC, clock_qos())
                       if clock and CLOCK_TOPIC not in self.topics else None)
        self._last_clock_ns = -1

    def subscriber_counts(self) -> dict[str, int]:
        """Matched subscriptions per replayed topic."""
        return {t: p.get_subscription_count() for t, p in self._publishers.items()}

    def wait_for_subscribers(self, timeout_s: float, every: bool = False, stop: threading.Event | None = None) -> bool:
        """Wait until some (``every``: each) replayed topic has a subscriber; False on timeout."""
        stop = stop or threading.Event()
        end = time.monotonic() + timeout_s
        while not stop.is_set():
            counts = list(self.subscriber_counts().values())
            if counts and (all(counts) if every else any(counts)):
                return True
            if time.monotonic() > end:
                return False
            stop.wait(0.01)
        return False

    def play(self, stop: threading.Event | None = None) -> int:
        """Replay (all loops) until the end or until ``stop`` is set; returns messages published."""
        stop = stop or threading.Event()
        published = 0
        while not stop.is_set():
            once = self._play_once(stop)
            published += once
            if not self._loop or once == 0:  # an empty selection must not spin
                break
            self._last_clock_ns = -1
        return published

    def _play_once(self, stop: threading.Event) -> int:
        published = 0
        first_ns, start = None, 0.0
        for message in self._reader.messages(self.topics):
            if first_ns is None:
                first_ns, start = message.log_time_ns, time.monotonic()
            target = start + (message.log_time_ns - first_ns) * 1e-9 / self._rate
            if not self._sleep_until(target, first_ns, start, stop):
                break
            self._publish_clock(message.log_time_ns)
            self._publishers[message.topic].publish(message.data)
            published += 1
        return published

    def _sleep_until(self, target: float, first_ns: int, start: float, stop: threading.Event) -> bool:
        """Sleep to ``target`` (monotonic), ticking ``/clock`` across long gaps; False if stopped.

        A tick is only published while still before ``target``, so the clock never passes the
        log time of the message about to go out.
        """
        while (remaining := target - time.monotonic()) > 0:
            if stop.wait(min(remaining, CLOCK_PERIOD_S) if self._clock else remaining):
                return False
            now = time.monotonic()
            if now < target:
                self._publish_clock(first_ns + int((now - start) * self._rate * 1e9))
        return not stop.is_set()

    def _publish_clock(self, now_ns: int) -> None:
        if self._clock is None or now_ns <= self._last_clock_ns:
            return
        self._last_clock_ns = now_ns
        msg = ClockMsg()
        msg.clock.sec, msg.clock.nanosec = ns_to_stamp(now_ns)
        self._clock.publish(msg)


def add_replay_arguments(subparsers) -> argparse.ArgumentParser:
    """Add ``hetform replay`` to the CLI's subparsers; returns its parser."""
    parser = subparsers.add_parser(
        "replay", help="republish a recording with its original timing and /clock",
        description="Republish a recorded bag's messages (the recorded bytes) with their original "
                    "spacing and a /clock, like 'ros2 bag play --clock'.")
    parser.add_argument("bag", help=BAG_ARGUMENT_HELP)
    parser.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC", help="replay only these topics")
    parser.add_argument("--loop", action="store_true", help="start again at the end until Ctrl-C")
    parser.add_argument("--no-clock", action="store_true", help="do not publish a synthesised /clock")
    parser.add_argument("--wait", type=float, default=DEFAULT_WAIT_S, metavar="S",
                        help=f"wait this long for a subscriber before starting (default {DEFAULT_WAIT_S:g})")
    parser.set_defaults(handler=run_replay)
    return parser


def run_replay(args: argparse.Namespace) -> int:
    """``hetform replay``: 0 when done or stopped with Ctrl-C/SIGTERM, 1 (one line) for bad input."""
    try:
        reader = BagReader(args.bag)
    except BagError as exc:
        print(f"hetform replay: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    stop = threading.Event()
    previous = {s: signal.signal(s, lambda *_: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node("replay", namespace="/hetform")
        try:
            player = Player(node, reader, topics=args.topics, rate=args.rate, loop=args.loop,
                            clock=not args.no_clock)
        except (BagError, ReplayError) as exc:
            print(f"hetform replay: error: {exc}", file=sys.stderr)
            return EXIT_FAILED
        if not player.wait_for_subscribers(args.wait, stop=stop) and not stop.is_set():
            print(f"no subscriber after {args.wait:g} s, replaying anyway", file=sys.stderr)
        span = (reader.end_ns - reader.start_ns) * 1e-9
        print(f"replaying {len(player.topics)} topics of {reader.path} ({span:.2f} s at rate {args.rate:g})",
              flush=True)
        published = player.play(stop)
        print(f"{'stopped' if stop.is_set() else 'done'}: {published} messages published")
        node.destroy_node()
        return EXIT_OK
    finally:
        reader.close()
        rclpy.try_shutdown()
        for signum, handler in previous.items():
            signal.signal(signum, handler)
