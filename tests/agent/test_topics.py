"""QoS of the control loop's readers (docs/design.md#qos)."""
from __future__ import annotations

from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from hetform_agent import topics


def test_lockstep_best_effort_readers_send_no_acknowledgements_at_the_writers_depth():
    for writer in (topics.sensor_qos("lockstep"), topics.command_qos("lockstep")):
        reader = topics.loop_reader_qos(writer, "lockstep", "best_effort")
        assert writer.reliability == ReliabilityPolicy.RELIABLE
        assert (reader.reliability, reader.durability) == (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
        assert (reader.history, reader.depth) == (writer.history, writer.depth)


def test_reliable_delivery_and_realtime_readers_ask_for_what_the_writer_offers():
    writer = topics.sensor_qos("lockstep")
    assert topics.loop_reader_qos(writer, "lockstep", "reliable") == writer
    for writer in (topics.sensor_qos("realtime"), topics.command_qos("realtime")):
        for delivery in ("best_effort", "reliable"):
            assert topics.loop_reader_qos(writer, "realtime", delivery) == writer
