"""The recorder node: lockstep progress, counts equal what was published, record -> replay -> record,
signals finalise the bag, a SIGKILLed recording is recoverable up to its last chunk."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections import Counter
from pathlib import Path
from types import SimpleNamespace

import pytest
from rclpy.node import Node
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosgraph_msgs.msg import Clock

from hetform_agent.topics import progress_topic, record_qos, sensor_qos
from hetform_bringup.bag import BagError, BagReader, header_stamp_ns, recover, stamp_first
from hetform_bringup.recorder import (ATTACHMENT_KEY, LOG_TIME_KEY, WALL_END_KEY, WALL_START_KEY, RecorderError,
                                      RecorderNode, graph_topics, parse_topic, scenario_topics, select_topics)
from hetform_bringup.replay import Player
from hetform_bringup.testing import isolated_context, wait_for
from hetform_msgs.msg import BodyMotion

import synthetic_run as run
from synthetic_run import private_context, private_executor  # noqa: F401 (fixtures)

STEPS = 60
WINDOW_STEPS = 3


class Standin:
    """Publishes the synthetic run the way the lockstep simulator does: it waits for the recorder's
    progress before step 0 and never runs more than WINDOW_STEPS ahead of it."""

    def __init__(self, context) -> None:
        self.node = Node("standin", context=context)
        self.publishers = {t: self.node.create_publisher(run.MESSAGE_TYPES[ty], t, run.qos_of(t))
                           for t, ty in run.TOPICS}
        self.progress: list[int] = []
        self.node.create_subscription(Clock, progress_topic("recorder"), self._on_progress, record_qos())

    def _on_progress(self, msg: Clock) -> None:
        self.progress.append(msg.clock.sec * 1_000_000_000 + msg.clock.nanosec)

    def run(self, steps: int) -> dict[str, list[bytes]]:
        """Publish every step; returns the bytes published per topic, in order."""
        assert wait_for(lambda: self.progress, 20), "the recorder never reported progress"
        assert all(p.get_subscription_count() for p in self.publishers.values())
        published: dict[str, list[bytes]] = {}
        for k in range(steps):
            assert wait_for(lambda: self.progress[-1] >= run.stamp_ns(k - WINDOW_STEPS), 10), f"stalled at step {k}"
            for topic, msg in run.step_messages(k):
                data = serialize_message(msg)
                self.publishers[topic].publish(data)
                published.setdefault(topic, []).append(data)
        return published

    def wait_recorded(self, steps: int) -> bool:
        """The recorder has written the ground truth of the last step."""
        return wait_for(lambda: self.progress and self.progress[-1] == run.stamp_ns(steps - 1), 20)


def padded(data: bytes) -> bytes:
    """What a subscriber in another process receives: Fast DDS pads the CDR payload to 4 bytes."""
    return data + b"\0" * (-len(data) % 4)


def _record(context, executor, bag: Path) -> tuple[RecorderNode, Standin, dict[str, list[bytes]]]:
    recorder = RecorderNode(bag, run.TOPICS, attachments={"scenario.yaml": "name: synthetic\n"}, context=context)
    standin = Standin(context)
    executor.add_node(recorder)
    executor.add_node(standin.node)
    published = standin.run(STEPS)
    expected = {t: len(v) for t, v in published.items()}
    assert wait_for(lambda: recorder.summary() == expected, 10), recorder.summary()
    recorder.finish()
    return recorder, standin, published


def test_counts_equal_what_was_published(private_context, private_executor, tmp_path):
    recorder, _, published = _record(private_context, private_executor, tmp_path / "run")
    with BagReader(tmp_path / "run") as bag:
        assert bag.counts == {t: len(v) for t, v in published.items()}
        # per topic, the recorded bytes are the published ones, in order
        recorded = {}
        for m in bag.messages():
            recorded.setdefault(m.topic, []).append(m)
        assert {t: [m.data for m in ms] for t, ms in recorded.items()} == published
        # log_time is ROS time (/clock) at receipt: within the lockstep window of the stamp (the
        # /clock of a later step may be taken first, or that of this step after its ground truth)
        for k, m in enumerate(recorded["/sim/ground_truth"]):
            assert run.stamp_ns(k - 1) <= m.log_time_ns <= run.stamp_ns(k + WINDOW_STEPS + 1)
        # publish_time is the DDS source time (wall clock) and the sequence the publisher's counter
        assert all(m.publish_time_ns > 1e18 for m in recorded["/sim/ground_truth"])
        assert [m.sequence for m in recorded["/agent_1/status"]] == list(range(1, STEPS + 1))
        assert bag.attachments["scenario.yaml"] == b"name: synthetic\n"
        assert bag.custom_data[ATTACHMENT_KEY + "scenario.yaml"] == "name: synthetic\n"
        assert bag.custom_data[LOG_TIME_KEY] == "ros_time_use_sim_time"
        assert int(bag.custom_data[WALL_START_KEY]) < int(bag.custom_data[WALL_END_KEY])
        # the recorded QoS is what the publishers offered, as far as DDS announces it (history and
        # depth are not announced: 'unknown', 0, exactly as rosbag2 records them)
        offered = run.qos_of("/agent_1/motion")
        qos = bag.topics["/agent_1/motion"].qos
        assert len(qos) == 1
        assert (qos[0].reliability, qos[0].durability) == (offered.reliability.name.lower(),
                                                           offered.durability.name.lower())
        assert (qos[0].history, qos[0].depth) == ("unknown", 0)
    assert recorder.summary()["/sim/ground_truth"] == STEPS


def test_record_replay_record_gives_the_same_messages(private_context, private_executor, tmp_path):
    first, standin, _ = _record(private_context, private_executor, tmp_path / "first")
    for node in (first, standin.node):
        private_executor.executor.remove_node(node)
        node.destroy_node()
    player_node = Node("player", context=private_context)
    with BagReader(tmp_path / "first") as original:
        player = Player(player_node, original, rate=20.0)
        again = RecorderNode(tmp_path / "again", run.TOPICS, context=private_context)
        private_executor.add_node(again)
        assert wait_for(lambda: again.ready, 10)
        assert player.wait_for_subscribers(10, every=True)
        assert player.play() == original.message_count
        assert wait_for(lambda: again.received == original.message_count, 10)
        again.finish()

        def key_set(reader: BagReader) -> Counter:
            stamped = {t: stamp_first(i.definition) for t, i in reader.topics.items()}
            return Counter((m.topic, header_stamp_ns(m.data) if stamped[m.topic] else None, m.data)
                           for m in reader.messages())

        with BagReader(tmp_path / "again") as replayed:
            assert key_set(replayed) == key_set(original)
            # the second recording logged the replayed (simulated) time, not wall time
            assert replayed.end_ns <= run.stamp_ns(STEPS + WINDOW_STEPS)
    player_node.destroy_node()


def test_best_effort_publishers_get_a_best_effort_subscription(private_context, private_executor, tmp_path):
    talker = Node("realtime_talker", context=private_context)
    pub = talker.create_publisher(BodyMotion, "/agent_1/motion", sensor_qos("realtime"))
    recorder = RecorderNode(tmp_path / "rt", [("/agent_1/motion", None)], context=private_context, use_sim_time=False)
    private_executor.add_node(talker)
    private_executor.add_node(recorder)
    assert wait_for(lambda: recorder.ready and pub.get_subscription_count() == 1, 10)
    for k in range(20):
        pub.publish(BodyMotion(id=k))
    assert wait_for(lambda: recorder.received == 20, 10)
    recorder.finish()
    with BagReader(tmp_path / "rt") as bag:
        info = bag.topics["/agent_1/motion"]
        assert info.type_name == "hetform_msgs/msg/BodyMotion"
        assert info.qos[0].reliability == "best_effort"
        assert bag.custom_data[LOG_TIME_KEY] == "wall_receive_time"
        assert bag.start_ns > 1e18  # wall receive time


@pytest.mark.slow
def test_shutting_the_context_down_finalises_the_bag(tmp_path):
    with isolated_context() as context:
        recorder = RecorderNode(tmp_path / "bag", [("/sim/ground_truth", None)], context=context)
        assert not (tmp_path / "bag" / "metadata.yaml").exists()
    assert (tmp_path / "bag" / "metadata.yaml").exists()
    with BagReader(tmp_path / "bag") as bag:
        assert bag.counts == {}
    recorder.destroy_node()  # after shutdown: finish is idempotent


def test_graph_topics_follow_the_documented_graph():
    topics = graph_topics([1, 2], [(0, 1), (1, 2)], vehicle_leader=False)
    names = [t for t, _ in topics]
    assert names == [
        "/clock", "/sim/ground_truth", "/sim/run_stats", "/sim/agent_events", "/sim/markers",
        "/agent_1/motion", "/agent_1/cmd", "/agent_1/status", "/agent_1/mode",
        "/agent_2/motion", "/agent_2/cmd", "/agent_2/status", "/agent_2/mode",
        "/agent_1/neighbors/agent_0/relative_pose", "/agent_1/neighbors/agent_0/motion",
        "/agent_2/neighbors/agent_1/relative_pose", "/agent_2/neighbors/agent_1/motion"]
    assert dict(topics)["/agent_2/neighbors/agent_1/relative_pose"] == "hetform_msgs/msg/RelativePose"
    with_gnss = dict(graph_topics([0], [], vehicle_leader=True, markers=False))
    assert with_gnss["/agent_0/gnss"] == "geometry_msgs/msg/PointStamped" and "/sim/markers" not in with_gnss


def test_scenario_topics_honour_the_record_selection():
    scenario = SimpleNamespace(node_ids=(1,), edges=lambda: ((0, 1, None),), leader=SimpleNamespace(type="virtual"),
                               simulation=SimpleNamespace(markers_rate_hz=5.0),
                               record=SimpleNamespace(topics=("/sim/ground_truth", "/agent_1/status")))
    assert scenario_topics(scenario) == [("/sim/ground_truth", "hetform_msgs/msg/GroundTruth"),
                                         ("/agent_1/status", "hetform_msgs/msg/FormationStatus")]
    with pytest.raises(RecorderError, match="not a topic of this run: /agent_7/cmd"):
        select_topics(graph_topics([1], [], False), ["/agent_7/cmd"])


def test_parse_topic():
    assert parse_topic("/sim/ground_truth") == ("/sim/ground_truth", None)
    assert parse_topic("/a:hetform_msgs/GroundTruth") == ("/a", "hetform_msgs/msg/GroundTruth")
    with pytest.raises(RecorderError, match="absolute"):
        parse_topic("sim/ground_truth")


# --- the recorder as a process of its own ------------------------------------------------------

def _start_recorder(bag: Path, domain_id: int, *extra: str) -> subprocess.Popen:
    argv = [sys.executable, "-m", "hetform_bringup.recorder", str(bag), *extra]
    argv += [a for t, ty in run.TOPICS for a in ("--topic", f"{t}:{ty}")]
    return subprocess.Popen(argv, env=dict(os.environ, ROS_DOMAIN_ID=str(domain_id)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_leaves_a_finalised_bag_with_matching_counts(signum, ros_context, executor, domain_id, tmp_path):
    scenario = tmp_path / "quick.yaml"
    scenario.write_text("name: quick\n")
    proc = _start_recorder(tmp_path / "bag", domain_id, "--scenario", str(scenario))
    try:
        standin = Standin(ros_context)
        executor.add_node(standin.node)
        published = standin.run(STEPS)
        assert standin.wait_recorded(STEPS)
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
        proc.wait(10)
    assert proc.returncode == 0, err
    expected = {t: len(v) for t, v in published.items()}
    with BagReader(tmp_path / "bag") as bag:
        assert bag.counts == expected
        assert bag.attachments["scenario.yaml"] == b"name: quick\n"
    printed = {line.split()[0]: int(line.split()[1]) for line in out.splitlines() if line.startswith("  /")}
    assert printed == expected


def test_after_sigkill_the_file_is_readable_up_to_the_last_chunk(ros_context, executor, domain_id, tmp_path):
    chunk = 8192
    notes = tmp_path / "notes.txt"
    notes.write_text("written before the first chunk\n")
    proc = _start_recorder(tmp_path / "bag", domain_id, "--chunk-size", str(chunk), "--attach", f"notes.txt={notes}")
    try:
        standin = Standin(ros_context)
        executor.add_node(standin.node)
        published = standin.run(STEPS)
        assert standin.wait_recorded(STEPS)
        proc.kill()
        proc.wait(10)
    finally:
        proc.kill()
        proc.wait(10)
    with pytest.raises(BagError, match="not finalised"):
        BagReader(tmp_path / "bag")
    rescued = recover(tmp_path / "bag", tmp_path / "rescued")
    assert not rescued.complete
    assert rescued.attachments == {"notes.txt": b"written before the first chunk\n"}
    # every recovered message is one that was published, per topic a prefix in order
    got: dict[str, list[bytes]] = {}
    for m in rescued.messages:
        got.setdefault(m.topic, []).append(m.data)
    for topic, datas in got.items():
        assert datas == [padded(d) for d in published[topic][:len(datas)]]
    # only the open chunk is lost: at most chunk_size bytes of messages (+ one step in flight)
    published_bytes = sum(len(d) for v in published.values() for d in v)
    recovered_bytes = sum(len(m.data) for m in rescued.messages)
    step_bytes = sum(len(serialize_message(msg)) for _, msg in run.step_messages(STEPS - 1))
    assert published_bytes - recovered_bytes <= chunk + step_bytes
    assert recovered_bytes > 0
    # the rescued bag is a normal, finalised bag
    with BagReader(tmp_path / "rescued") as bag:
        assert bag.counts == rescued.counts
    with AnyReader([tmp_path / "rescued"]) as reader:
        assert sum(1 for _ in reader.messages()) == len(rescued.messages)


@pytest.mark.slow
def test_bad_input_is_one_line_and_exit_1(tmp_path, domain_id):
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "file").write_text("x")
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
    for extra, message in (([str(tmp_path / "new"), "--topic", "no_slash"], "not an absolute topic name"),
                           ([str(tmp_path / "taken"), "--topic", "/a"], "already exists"),
                           ([str(tmp_path / "new"), "--params", str(tmp_path / "missing.yaml")], "cannot read"),
                           ([str(tmp_path / "new"), "--niceness", "-5"], "--niceness must be 0..19")):
        proc = subprocess.run([sys.executable, "-m", "hetform_bringup.recorder", *extra], env=env,
                              capture_output=True, text=True, timeout=30)
        assert proc.returncode == 1
        assert len(proc.stderr.strip().splitlines()) == 1 and message in proc.stderr, proc.stderr
