"""Bag round trips: what BagWriter writes, two independent readers (rosbags, mcap_ros2) decode exactly;
schemas, hashes, QoS, counts, attachments and custom data are as rosbag2 lays them out; a truncated
file is recovered up to its last complete chunk. One file for the bag_* modules (layout, qos, writer,
reader, recover): a round trip needs them all."""
from __future__ import annotations

import array

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.rosbag2.metadata import parse_qos

from hetform_bringup.bag_layout import RUN_BAG_FOLDER, RUN_SCENARIO_FILE, BagError, header_stamp_ns, stamp_first
from hetform_bringup.bag_qos import QosSpec, parse_qos_yaml, qos_yaml
from hetform_bringup.bag_reader import BagReader
from hetform_bringup.bag_recover import recover
from hetform_bringup.bag_writer import BagWriter
from hetform_bringup.interfaces import msg_definition, type_hash
from hetform_msgs.msg import BodyMotion, ControlInput, FormationStatus, GroundTruth, RelativePose, VehicleState


def _stamped(msg, k: int):
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1 + k, 250_000_000 * k
    msg.header.frame_id = f"agent_{k}/base_link"
    return msg


def _samples(k: int) -> dict[str, object]:
    """One message of every hetform_msgs type (VehicleState inside GroundTruth and on its own)."""
    v_x, v_y, omega = 1.5 + k, -0.25, 0.125
    state = VehicleState(id=k, vehicle_type="vessel_diagonal", x=-3.5, y=2.0 * k, theta=0.75, v_x=v_x, v_y=v_y,
                         omega=omega, actuators=[1.0, -2.0], formation_error=[0.1, -0.2, 0.3])
    return {
        "/agent_1/motion": _stamped(BodyMotion(id=1, heading=-0.5, v_x=v_x, v_y=v_y, omega=omega,
                                               dv_x=0.01, links_up=[0, 4] * k), k),
        "/agent_1/neighbors/agent_0/relative_pose": _stamped(RelativePose(observer_id=1, target_id=0, dx=3.0,
                                                                          dy=-4.0, dtheta=3.14159), k),
        "/agent_1/cmd": _stamped(ControlInput(id=1, tau1=0.5, tau2=-1e-9, actuator_names=["tau_L", "tau_R"],
                                              actuators=[0.25, -0.25], saturated=bool(k % 2)), k),
        "/agent_1/status": _stamped(FormationStatus(id=1, formation_error=[1.0, 2.0, -3.0], z=[0.1, 0.2, 0.3],
                                                    s=-0.5, mode=FormationStatus.DEGRADED, neighbors_used=[0],
                                                    weights_used=[1.0], rejected_messages=7 * k), k),
        "/sim/ground_truth": _stamped(GroundTruth(vehicles=[state, VehicleState(id=0, vehicle_type="virtual")]), k),
        "/debug/vehicle_state": state,
    }


TYPES = {topic: f"hetform_msgs/msg/{type(msg).__name__}" for topic, msg in _samples(0).items()}
COUNT = 3


def _same(ref, other) -> bool:
    """Field-by-field equality of an rclpy message and a message decoded by another library."""
    if hasattr(ref, "get_fields_and_field_types"):
        return all(_same(getattr(ref, f), getattr(other, f)) for f in ref.get_fields_and_field_types())
    if isinstance(ref, (list, tuple, array.array, np.ndarray)):
        ref, other = list(ref), list(other)
        return len(ref) == len(other) and all(_same(a, b) for a, b in zip(ref, other))
    return ref == other


@pytest.fixture
def written_bag(tmp_path):
    """A bag with COUNT messages of every type, an attachment and custom data, and the bytes written
    per topic (rclpy leaves CDR padding bytes undefined: a message serialised twice may differ)."""
    path = tmp_path / "roundtrip"
    written: dict[str, list[bytes]] = {}
    with BagWriter(path) as writer:
        channels = {t: writer.add_channel(t, ty) for t, ty in TYPES.items()}
        writer.attach("scenario.yaml", "name: roundtrip\nagents: []\n", "text/yaml")
        writer.custom_data["hetform.attachment.scenario.yaml"] = "name: roundtrip\nagents: []\n"
        for k in range(COUNT):
            for topic, msg in _samples(k).items():
                data = serialize_message(msg)
                written.setdefault(topic, []).append(data)
                writer.write(channels[topic], data, log_time_ns=1_000 + 10 * k, publish_time_ns=k)
    return path, written


@pytest.fixture
def bag(written_bag):
    """The bag folder of :func:`written_bag`."""
    return written_bag[0]


def test_rosbags_anyreader_decodes_every_type(bag):
    with AnyReader([bag]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == TYPES
        assert {c.topic: c.digest for c in reader.connections} == {t: type_hash(ty) for t, ty in TYPES.items()}
        got: dict[str, list] = {}
        for connection, timestamp, raw in reader.messages():
            got.setdefault(connection.topic, []).append((timestamp, reader.deserialize(raw, connection.msgtype)))
    for topic in TYPES:
        assert [ts for ts, _ in got[topic]] == [1_000 + 10 * k for k in range(COUNT)]
        assert all(_same(_samples(k)[topic], m) for k, (_, m) in enumerate(got[topic]))


def test_mcap_ros2_decodes_every_type_and_schemas_match_the_interfaces(bag):
    with open(bag / "roundtrip_0.mcap", "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            assert (channel.message_encoding, schema.encoding) == ("cdr", "ros2msg")
            assert schema.name == TYPES[channel.topic]
            assert schema.data.decode() == msg_definition(schema.name)
            assert channel.metadata["topic_type_hash"] == type_hash(schema.name)
        assert all(c.compression == "zstd" for c in summary.chunk_indexes)
        got: dict[str, list] = {}
        for _, channel, message, decoded in reader.iter_decoded_messages():
            got.setdefault(channel.topic, []).append(decoded)
    for topic in TYPES:
        assert len(got[topic]) == COUNT
        assert all(_same(_samples(k)[topic], m) for k, m in enumerate(got[topic]))


def test_metadata_yaml_is_rosbag2_version_9(bag):
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert (info["version"], info["storage_identifier"], info["ros_distro"]) == (9, "mcap", "jazzy")
    assert info["relative_file_paths"] == ["roundtrip_0.mcap"]
    assert info["message_count"] == COUNT * len(TYPES)
    assert info["starting_time"]["nanoseconds_since_epoch"] == 1_000
    assert info["duration"]["nanoseconds"] == 10 * (COUNT - 1)
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert {t: v["message_count"] for t, v in topics.items()} == dict.fromkeys(TYPES, COUNT)
    with open(bag / "roundtrip_0.mcap", "rb") as handle:
        channels = {c.topic: c for c in make_reader(handle).get_summary().channels.values()}
    for topic, entry in topics.items():
        meta = entry["topic_metadata"]
        assert meta["type_description_hash"] == channels[topic].metadata["topic_type_hash"]
        # rosbags pairs the metadata.yaml topic with the MCAP channel by equal QoS
        assert parse_qos(meta["offered_qos_profiles"]) == parse_qos(channels[topic].metadata["offered_qos_profiles"])
    assert info["custom_data"] == {"hetform.attachment.scenario.yaml": "name: roundtrip\nagents: []\n"}


def test_bag_reader_round_trip(written_bag):
    bag, written = written_bag
    with BagReader(bag) as reader:
        assert reader.counts == dict.fromkeys(TYPES, COUNT)
        assert reader.attachments == {"scenario.yaml": b"name: roundtrip\nagents: []\n"}
        assert reader.custom_data["hetform.attachment.scenario.yaml"].startswith("name: roundtrip")
        assert (reader.start_ns, reader.end_ns, reader.message_count) == (1_000, 1_020, COUNT * len(TYPES))
        status = [m for m in reader.messages(["/agent_1/status"])]
        assert [m.data for m in status] == written["/agent_1/status"]
        assert [(m.log_time_ns, m.publish_time_ns) for m in status] == [(1_000 + 10 * k, k) for k in range(COUNT)]
        assert [header_stamp_ns(m.data) for m in status] == [(1 + k) * 10**9 + 250_000_000 * k for k in range(COUNT)]
        with pytest.raises(BagError, match="/no/such"):
            list(reader.messages(["/no/such"]))
    # a bare .mcap file reads too, custom data coming from its 'hetform' metadata record
    with BagReader(bag / "roundtrip_0.mcap") as bare:
        assert bare.counts == dict.fromkeys(TYPES, COUNT)
        assert bare.custom_data["hetform.attachment.scenario.yaml"].startswith("name: roundtrip")


def test_a_run_folder_reads_as_the_bag_it_holds(tmp_path, bag):
    """`hetform run` prints its run folder; report, plot and replay take it for its bag."""
    run = tmp_path / "run"
    run.mkdir()
    (run / RUN_SCENARIO_FILE).write_text("name: roundtrip\n")
    with pytest.raises(BagError, match="a run folder without a bag"):
        BagReader(run)
    bag.rename(run / RUN_BAG_FOLDER)
    with BagReader(run) as reader:
        assert reader.path == run / RUN_BAG_FOLDER
        assert reader.counts == dict.fromkeys(TYPES, COUNT)


def test_stamp_detection_follows_the_first_field():
    assert stamp_first(msg_definition("hetform_msgs/msg/FormationStatus"))  # constants come first
    assert stamp_first(msg_definition("rosgraph_msgs/msg/Clock"))
    assert not stamp_first(msg_definition("hetform_msgs/msg/VehicleState"))
    assert not stamp_first(msg_definition("visualization_msgs/msg/MarkerArray"))


def test_qos_text_round_trips_and_matches_rosbags():
    offered = [QosSpec(), QosSpec(history="unknown", depth=0, reliability="best_effort", deadline_ns=1_500_000_000)]
    text = qos_yaml(offered)
    assert parse_qos_yaml(text) == offered
    ours = parse_qos([q.as_dict() for q in offered])
    assert parse_qos(text) == ours
    assert ours[1].reliability.name == "BEST_EFFORT"
    assert (ours[1].deadline.sec, ours[1].deadline.nsec) == (1, 500_000_000)


def test_qos_text_is_rosbag2s_layout_and_rosbags_profiles_convert_both_ways():
    assert qos_yaml([QosSpec(durability="transient_local", depth=100)]) == (
        "- history: keep_last\n  depth: 100\n  reliability: reliable\n  durability: transient_local\n"
        "  deadline: {sec: 9223372036, nsec: 854775807}\n  lifespan: {sec: 9223372036, nsec: 854775807}\n"
        "  liveliness: automatic\n  liveliness_lease_duration: {sec: 9223372036, nsec: 854775807}\n"
        "  avoid_ros_namespace_conventions: false\n")
    assert qos_yaml([]) == "" and parse_qos_yaml("") == []
    spec = QosSpec(history="keep_all", reliability="best_available", lifespan_ns=2_000_000_001,
                   avoid_ros_namespace_conventions=True)
    assert QosSpec.from_rosbags(spec.to_rosbags()) == spec
    # rosbag2 v8 numeric policies, and keys a writer left out take the defaults
    assert QosSpec.from_dict({"history": 2, "depth": 0, "reliability": 2}) == QosSpec(
        history="keep_all", depth=0, reliability="best_effort")


def test_bad_bags_are_clear_errors(tmp_path, bag):
    with pytest.raises(BagError, match="no such bag"):
        BagReader(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagError, match="not a bag"):
        BagReader(tmp_path / "empty")
    (tmp_path / "junk.mcap").write_bytes(b"definitely not mcap")
    with pytest.raises(BagError, match="not a finalised MCAP"):
        BagReader(tmp_path / "junk.mcap")
    with pytest.raises(BagError, match="already exists"):
        BagWriter(bag)
    with BagWriter(tmp_path / "dup") as writer:
        writer.add_channel("/a", "hetform_msgs/msg/BodyMotion")
        with pytest.raises(BagError, match="already in the bag"):
            writer.add_channel("/a", "hetform_msgs/msg/BodyMotion")
        with pytest.raises(BagError, match="not installed"):
            writer.add_channel("/b", "no_such_msgs/msg/Thing")


def test_recover_reads_a_truncated_file_up_to_its_last_complete_chunk(tmp_path):
    path = tmp_path / "long"
    written = []
    with BagWriter(path, chunk_size=2048) as writer:
        channel = writer.add_channel("/agent_1/status", "hetform_msgs/msg/FormationStatus")
        writer.attach("scenario.yaml", "name: long\n")
        for k in range(300):
            data = serialize_message(_stamped(FormationStatus(id=1, s=float(k)), k))
            writer.write(channel, data, k)
            written.append(data)
    mcap = path / "long_0.mcap"
    with open(mcap, "rb") as handle:
        chunks = make_reader(handle).get_summary().chunk_indexes
    assert len(chunks) > 10
    whole = recover(path)
    assert whole.complete and [m.data for m in whole.messages] == written
    size = mcap.stat().st_size
    cuts = [chunks[4].chunk_start_offset + chunks[4].chunk_length,  # right after a chunk
            chunks[7].chunk_start_offset + 10,                      # inside a chunk header
            chunks[9].chunk_start_offset + chunks[9].chunk_length // 2,  # inside a chunk's data
            size - 30]                                              # inside the footer
    previous = 0
    for cut in cuts:
        damaged = tmp_path / f"cut_{cut}"
        damaged.mkdir()
        (damaged / "cut_0.mcap").write_bytes(mcap.read_bytes()[:cut])
        got = recover(damaged, tmp_path / f"rescued_{cut}")
        assert not got.complete and got.stopped_by
        n = len(got.messages)
        assert [m.data for m in got.messages] == written[:n]
        complete_chunks = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= cut]
        before_cut = sum(1 for m in whole.messages if m.log_time_ns <= complete_chunks[-1].message_end_time)
        assert n >= before_cut and n >= previous
        previous = n
        assert got.attachments == {"scenario.yaml": b"name: long\n"}
        with BagReader(got.output) as rescued:
            assert rescued.counts == {"/agent_1/status": n}
            assert rescued.custom_data["hetform.recovered_from"].endswith("cut_0.mcap")
    assert previous == len(written)  # a cut in the footer loses nothing
    (tmp_path / "x.mcap").write_bytes(b"\x89MCAX")
    with pytest.raises(BagError, match="not an MCAP file"):
        recover(tmp_path / "x.mcap")


def test_an_open_chunk_reaches_the_disk_after_the_flush_interval(tmp_path):
    data = serialize_message(_stamped(FormationStatus(id=1), 0))
    lazy = BagWriter(tmp_path / "lazy", flush_interval_s=3600.0)
    eager = BagWriter(tmp_path / "eager", flush_interval_s=0.0)
    for writer in (lazy, eager):
        channel = writer.add_channel("/agent_1/status", "hetform_msgs/msg/FormationStatus")
        for k in range(3):
            writer.write(channel, data, k)
    # while both are still open (as if the recorder were killed now)
    assert len(recover(tmp_path / "lazy").messages) == 0       # all in the open chunk
    assert len(recover(tmp_path / "eager").messages) == 3      # each flushed as it came
    lazy.finish()
    eager.finish()
    assert len(recover(tmp_path / "lazy").messages) == 3
