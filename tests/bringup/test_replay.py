"""Replay: recorded bytes go out at the recorded spacing / rate with one /clock source; --topics;
the CLI stops cleanly on Ctrl-C."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock

from hetform_bringup.bag import BagError, BagReader, BagWriter, QosSpec
from hetform_bringup.replay import Player, ReplayError, replay_qos
from hetform_bringup.testing import wait_for
from hetform_msgs.msg import FormationStatus, GroundTruth

from synthetic_run import private_context, private_executor  # noqa: F401 (fixtures)

STEP_NS = 100_000_000
STEPS = 11  # 0 .. 1 s of log time


def _stamped(msg, ns: int):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    return msg


def _write(path, with_clock: bool):
    with BagWriter(path) as writer:
        gt = writer.add_channel("/sim/ground_truth", "hetform_msgs/msg/GroundTruth")
        status = writer.add_channel("/agent_1/status", "hetform_msgs/msg/FormationStatus")
        clock = writer.add_channel("/clock", "rosgraph_msgs/msg/Clock") if with_clock else None
        for k in range(STEPS):
            ns = k * STEP_NS
            if clock is not None:
                tick = Clock()
                tick.clock.sec, tick.clock.nanosec = divmod(ns, 1_000_000_000)
                writer.write(clock, serialize_message(tick), ns)
            writer.write(gt, serialize_message(_stamped(GroundTruth(), ns)), ns)
            writer.write(status, serialize_message(_stamped(FormationStatus(id=1, s=float(k)), ns)), ns)
    return path


class Listener:
    """Collects /clock values and raw ground-truth bytes; its sim-time clock follows the replay."""

    def __init__(self, context) -> None:
        self.node = Node("listener", context=context,
                         parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        self.clock: list[int] = []
        self.truth: list[bytes] = []
        self.status: list[bytes] = []
        self.node.create_subscription(Clock, "/clock", lambda m: self.clock.append(
            m.clock.sec * 1_000_000_000 + m.clock.nanosec), 100)
        # the bags here are written with the default offered QoS (reliable, volatile)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
        self.node.create_subscription(GroundTruth, "/sim/ground_truth", self.truth.append, qos, raw=True)
        self.node.create_subscription(FormationStatus, "/agent_1/status", self.status.append, qos, raw=True)


def test_player_keeps_the_timing_and_synthesises_the_clock(private_context, private_executor, tmp_path):
    listener = Listener(private_context)
    private_executor.add_node(listener.node)
    player_node = Node("player", context=private_context)
    with BagReader(_write(tmp_path / "noclock", with_clock=False)) as bag:
        player = Player(player_node, bag, rate=4.0)
        assert player.wait_for_subscribers(10, every=True)
        start = time.monotonic()
        assert player.play() == 2 * STEPS
        elapsed = time.monotonic() - start
        recorded = [m.data for m in bag.messages(["/sim/ground_truth"])]
    assert 0.25 <= elapsed < 1.0  # 1 s of log time at rate 4
    assert wait_for(lambda: len(listener.truth) == STEPS and listener.clock[-1:] == [STEP_NS * (STEPS - 1)])
    assert listener.truth == recorded
    # one clock: every log time, ticks in between, never backwards, and a sim-time node follows it
    assert set(range(0, STEPS * STEP_NS, STEP_NS)) <= set(listener.clock)
    assert listener.clock == sorted(listener.clock)
    assert wait_for(lambda: listener.node.get_clock().now().nanoseconds == STEP_NS * (STEPS - 1))
    player_node.destroy_node()


def test_a_recorded_clock_is_replayed_instead_and_topics_can_be_chosen(private_context, private_executor, tmp_path):
    listener = Listener(private_context)
    private_executor.add_node(listener.node)
    player_node = Node("player", context=private_context)
    with BagReader(_write(tmp_path / "clock", with_clock=True)) as bag:
        player = Player(player_node, bag, topics=["/clock", "/sim/ground_truth"], rate=10.0)
        assert player.topics == ["/clock", "/sim/ground_truth"]
        assert player.wait_for_subscribers(10, every=True)
        assert player.play() == 2 * STEPS
        with pytest.raises(BagError, match="/nope"):
            Player(player_node, bag, topics=["/nope"])
        with pytest.raises(ReplayError, match="positive"):
            Player(player_node, bag, rate=0.0)
    assert wait_for(lambda: len(listener.truth) == STEPS and len(listener.clock) == STEPS)
    assert listener.clock == [k * STEP_NS for k in range(STEPS)]  # exactly the recorded ones, no extra ticks
    assert listener.status == []  # not selected
    player_node.destroy_node()


def test_replay_qos_follows_the_recorded_publishers():
    reliable, best = QosSpec(), QosSpec(reliability="best_effort", depth=0, history="unknown")
    assert replay_qos([best]).reliability.name == "BEST_EFFORT"
    assert replay_qos([best, reliable]).reliability.name == "RELIABLE"  # serves both kinds of reader
    assert replay_qos([best]).depth == 100
    latched = QosSpec(durability="transient_local")
    assert replay_qos([latched]).durability.name == "TRANSIENT_LOCAL"
    assert replay_qos([latched, reliable]).durability.name == "TRANSIENT_LOCAL"  # serves latched readers too
    assert replay_qos([reliable]).durability.name == "VOLATILE"


def test_the_cli_stops_cleanly_on_ctrl_c(ros_context, executor, domain_id, tmp_path):
    listener = Listener(ros_context)
    executor.add_node(listener.node)
    bag = _write(tmp_path / "loop", with_clock=False)
    proc = subprocess.Popen([sys.executable, "-m", "hetform_bringup.cli", "replay", str(bag), "--loop", "--rate", "5"],
                            env=dict(os.environ, ROS_DOMAIN_ID=str(domain_id)), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert wait_for(lambda: len(listener.truth) > STEPS, 30), "no looped replay arrived"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
        proc.wait(10)
    assert proc.returncode == 0, err
    assert "Traceback" not in err
    assert out.splitlines()[-1].startswith("stopped: ")
