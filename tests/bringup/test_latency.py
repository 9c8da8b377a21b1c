"""Sensor-to-command latency from a bag's source timestamps."""
from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from hetform_bringup.bag import BagWriter
from hetform_msgs.msg import BodyMotion, ControlInput

from hetform_bringup.latency import LatencyStats, bag_latencies, latency_lines, pair_latencies


def test_pairs_by_stamp_and_ignores_unanswered_samples():
    samples = {0: 1_000_000_000, 10_000_000: 1_010_000_000, 20_000_000: 1_020_000_000}
    commands = {0: 1_002_000_000, 20_000_000: 1_021_500_000, 30_000_000: 1_040_000_000}
    assert pair_latencies(samples, commands).tolist() == pytest.approx([0.002, 0.0015])


def test_statistics_and_the_clock_warning():
    stats = LatencyStats.of(np.array([0.001, 0.002, 0.003, -0.0005]))
    assert (stats.count, stats.max_s, stats.negative) == (4, 0.003, 1)
    # sorted -0.5, 1, 2, 3 ms: p50 halfway between 1 and 2, p99 at rank 2.97: 2 + 0.97 * 1 ms
    assert stats.p50_s == pytest.approx(0.0015) and stats.p99_s == pytest.approx(0.00297)
    assert stats.line("agent 1") == ("agent 1: p50 1.50 ms, p99 2.97 ms, max 3.00 ms (4 commands); 1 before their "
                                     "sample: the hosts' clocks are not synchronised")
    empty = LatencyStats.of(np.array([]))
    assert empty.count == 0 and np.isnan(empty.p50_s)


def test_bag_round_trip_takes_the_first_command_of_each_stamp(tmp_path):
    """Written with known source timestamps, read back: agent 2's second answer to a stamp is ignored."""
    with BagWriter(tmp_path / "bag") as writer:
        channels = {(i, kind): writer.add_channel(f"/agent_{i}/{kind}", type_name)
                    for i in (1, 2) for kind, type_name in (("motion", "hetform_msgs/msg/BodyMotion"),
                                                           ("cmd", "hetform_msgs/msg/ControlInput"))}
        for k in range(3):
            stamp_ns, wall_ns = k * 10_000_000, 5_000_000_000 + k * 10_000_000
            for i, answer_ns in ((1, 1_000_000), (2, 3_000_000)):
                motion = BodyMotion(id=i)
                motion.header.stamp.nanosec = stamp_ns
                command = ControlInput(id=i)
                command.header.stamp.nanosec = stamp_ns
                writer.write(channels[(i, "motion")], serialize_message(motion), stamp_ns, wall_ns)
                writer.write(channels[(i, "cmd")], serialize_message(command), stamp_ns, wall_ns + answer_ns * (k + 1))
                if i == 2:
                    writer.write(channels[(i, "cmd")], serialize_message(command), stamp_ns, wall_ns + 9_000_000)
    latencies = bag_latencies(tmp_path / "bag")
    assert latencies[1].tolist() == pytest.approx([0.001, 0.002, 0.003])
    assert latencies[2].tolist() == pytest.approx([0.003, 0.006, 0.009])
    # sorted 1, 2, 3, 3, 6, 9 ms: p99 at rank 0.99 * 5 = 4.95, 6 + 0.95 * 3 = 8.85 ms
    assert latency_lines(tmp_path / "bag")[-1] == "all agents: p50 3.00 ms, p99 8.85 ms, max 9.00 ms (6 commands)"


def test_command_line_prints_the_lines_and_one_line_for_a_bad_bag(tmp_path, capsys):
    from hetform_bringup.latency import main
    assert main([str(tmp_path / "none")]) == 1
    assert capsys.readouterr().err == f"error: {tmp_path / 'none'}: no such bag\n"
