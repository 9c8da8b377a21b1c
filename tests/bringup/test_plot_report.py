"""Report numbers and plots from a synthetic recording whose ground truth is known in closed form
(synthetic_run.py): every number is checked against an independent numpy computation."""
from __future__ import annotations

import argparse
import dataclasses
import json
import math

import numpy as np
import pytest
from rclpy.serialization import serialize_message

from hetform_bringup.bag import BagWriter
from hetform_bringup.plot import AGENT_PNG, RMS_PNG, TRAJECTORIES_PNG, add_plot_arguments, plot_run
from hetform_bringup.recorder import ATTACHMENT_KEY, SCENARIO_ATTACHMENT, WALL_END_KEY, WALL_START_KEY
from hetform_bringup.report import (LinkEvent, ReportError, add_report_arguments, link_events, load_run, make_report,
                                    settling_time)

import synthetic_run as run

STEPS = 161                      # 0 .. 8 s at 50 ms
RTF = 2.5                        # the wall span written into custom_data
DROPPED = {("/agent_1/motion", 10), ("/agent_1/motion", 11), ("/agent_2/cmd", 30)}
SCENARIO = "name: synthetic_pair\ndescription: two followers\n"


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    """The synthetic run written as the recorder would, minus the DROPPED messages."""
    path = tmp_path_factory.mktemp("report") / "synthetic"
    with BagWriter(path) as writer:
        channels = {t: writer.add_channel(t, ty) for t, ty in run.TOPICS}
        sequence = dict.fromkeys(channels, 0)
        writer.attach(SCENARIO_ATTACHMENT, SCENARIO)
        for k in range(STEPS):
            for topic, msg in run.step_messages(k):
                sequence[topic] += 1  # the publisher counts a message lost in transit too
                if (topic, k) not in DROPPED:
                    writer.write(channels[topic], serialize_message(msg), run.stamp_ns(k), sequence=sequence[topic])
        writer.custom_data[ATTACHMENT_KEY + SCENARIO_ATTACHMENT] = SCENARIO
        writer.custom_data[WALL_START_KEY] = str(10**18)
        writer.custom_data[WALL_END_KEY] = str(10**18 + round(run.t_of(STEPS - 1) / RTF * 1e9))
    return path


def _truth() -> tuple[np.ndarray, np.ndarray]:
    """Independently: t and the followers' error (K, F, 3) straight from the closed form."""
    t = np.array([run.t_of(k) for k in range(STEPS)])
    e = np.array([[run.error(i, tk) for i in run.FOLLOWERS] for tk in t])
    return t, e


def test_load_run_reads_the_ground_truth(bag):
    data = load_run(bag)
    t, e = _truth()
    assert np.allclose(data.t, t) and data.dt == pytest.approx(run.DT_S)
    assert data.ids == (0, 1, 2) and data.kinds == ("virtual", "diff_drive", "vessel_diagonal")
    assert np.allclose(data.error[:, 1:, :], e) and np.all(data.error[:, 0, :] == 0)
    assert np.allclose(data.x[:, 0], t) and np.allclose(data.y[:, 0], 0)
    # desired position p_i - e_i is the offset from the leader exactly
    assert np.allclose(data.desired[:, 1, 0], t - 2.0) and np.allclose(data.desired[:, 2, 1], -2.0)
    assert data.edges == ((0, 1), (0, 2), (1, 2))
    assert np.array_equal(data.link_up[(1, 2)], t < run.BREAK_S - 1e-9)
    assert data.link_up[(0, 2)].all()
    assert data.scenario_text == SCENARIO and data.name == "synthetic_pair"


def test_report_numbers_equal_an_independent_computation(bag):
    t, e = _truth()
    rms = np.sqrt(np.mean(e[..., 0] ** 2 + e[..., 1] ** 2, axis=1))
    report = make_report(load_run(bag), checkpoints=[0.0, 2.0, 4.0, 8.0])
    assert [r["t_s"] for r in report["rms_at"]] == pytest.approx([0.0, 2.0, 4.0, 8.0])
    for row in report["rms_at"]:
        k = int(round(row["t_s"] / run.DT_S))
        assert row["rms_m"] == pytest.approx(rms[k], rel=1e-12)
        assert row["x_m"] == pytest.approx(math.sqrt(np.mean(e[k, :, 0] ** 2)), rel=1e-12)
        assert row["theta_rad"] == pytest.approx(math.sqrt(np.mean(e[k, :, 2] ** 2)), rel=1e-12)
    # closed form: RMS = sqrt(mean A_i^2) exp(-t/TAU) drops below 0.1 m at TAU ln(RMS_0/0.1)
    rms0 = math.sqrt(np.mean([a * a for a in run.AMPLITUDE.values()]))
    crossing = run.TAU_S * math.log(rms0 / 0.1)
    expected_settling = math.ceil(crossing / run.DT_S) * run.DT_S
    assert report["settling"]["time_s"] == pytest.approx(expected_settling)
    assert rms[t >= expected_settling].max() < 0.1 <= rms[t < expected_settling].min()
    norms = np.hypot(e[..., 0], e[..., 1])
    assert report["max_error"]["from_start"] == {"m": pytest.approx(norms.max()), "agent": 1, "t_s": 0.0}
    after = t >= expected_settling
    assert report["max_error"]["after_settling"]["m"] == pytest.approx(norms[after].max())
    assert report["max_error"]["after_settling"]["t_s"] == pytest.approx(expected_settling)
    assert report["max_rms_m"] == {"from_start": pytest.approx(rms.max()),
                                   "after_settling": pytest.approx(rms[after].max())}
    assert report["heading_error"]["final_rms_rad"] == pytest.approx(math.sqrt(np.mean(e[-1, :, 2] ** 2)))
    assert report["heading_error"]["max_after_settling_rad"] == pytest.approx(np.abs(e[after, :, 2]).max())
    assert report["final_rms_m"] == pytest.approx(rms[-1])
    assert report["link_events"] == [{"t_s": pytest.approx(run.BREAK_S), "source": 1, "target": 2, "up": False}]
    assert report["real_time_factor"] == pytest.approx(RTF, rel=1e-6)


def test_report_modes_and_lost_messages(bag):
    report = make_report(load_run(bag))
    broken = sum(1 for k in range(STEPS) if run.t_of(k) >= run.BREAK_S - 1e-9)
    assert report["modes_s"]["agents"] == {
        "1": {"NOMINAL": pytest.approx(STEPS * run.DT_S)},
        "2": {"NOMINAL": pytest.approx((STEPS - broken) * run.DT_S), "DEGRADED": pytest.approx(broken * run.DT_S)}}
    assert "status" in report["modes_s"]["source"]
    topics = report["messages"]["per_topic"]
    assert topics["/agent_1/motion"]["missing_steps"] == 2 and topics["/agent_1/motion"]["sequence_gaps"] == 2
    assert topics["/agent_2/cmd"]["missing_steps"] == 1 and topics["/agent_2/cmd"]["sequence_gaps"] == 1
    assert topics["/sim/ground_truth"]["missing_steps"] == 0 and topics["/agent_2/status"]["missing_steps"] == 0
    # the last ground truth is the final state, after the last step: nothing else is due for it
    assert topics["/agent_2/neighbors/agent_1/relative_pose"]["missing_steps"] == broken - 1
    assert "missing_steps" not in topics["/sim/markers"]
    assert report["messages"]["lost"] == 3 and report["messages"]["sequence_gaps"] == 3
    assert report["messages"]["links_not_delivered"] == 2 * (broken - 1)
    # default checkpoints for a run under 10 s: start, middle, end
    assert [r["t_s"] for r in report["rms_at"]] == pytest.approx([0.0, 4.0, 8.0])


def test_settling_and_link_events_edge_cases():
    t = np.arange(6.0)
    assert settling_time(t, np.array([0.5, 0.05, 0.2, 0.05, 0.01, 0.01])) == 3.0
    assert settling_time(t, np.full(6, 0.01)) == 0.0
    assert settling_time(t, np.array([0.5, 0.05, 0.05, 0.05, 0.05, 0.2])) is None
    up = np.array([1, 1, 0, 1, 1, 0, 0, 0, 0, 1, 1, 1], dtype=bool)  # a single lost packet at 2 is no event
    events = link_events(np.arange(12.0), {(3, 4): up})
    assert events == [LinkEvent(5.0, 3, 4, False), LinkEvent(9.0, 3, 4, True)]


def test_plot_writes_the_figures(bag, tmp_path):
    paths = plot_run(load_run(bag), tmp_path / "plots", at=[0.0, 2.0, 8.0])
    assert [p.name for p in paths] == [TRAJECTORIES_PNG, RMS_PNG, AGENT_PNG]
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    with pytest.raises(ReportError, match="outside the run"):
        plot_run(load_run(bag), tmp_path / "more", at=[9.0])


def _cli(args: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="hetform")
    sub = parser.add_subparsers()
    add_report_arguments(sub)
    add_plot_arguments(sub)
    return parser.parse_args(args)


def test_cli_handlers(bag, tmp_path, capsys):
    args = _cli(["report", str(bag), "--json", "--at", "0,8"])
    assert args.handler(args) == 0
    printed = json.loads(capsys.readouterr().out)
    assert [r["t_s"] for r in printed["rms_at"]] == [0.0, 8.0]
    args = _cli(["report", str(bag)])
    assert args.handler(args) == 0
    text = capsys.readouterr().out
    assert "settling time" in text and "real-time factor: 2.50 x" in text
    args = _cli(["plot", str(bag), "--out", str(tmp_path / "figs")])
    assert args.handler(args) == 0
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == sorted([TRAJECTORIES_PNG, RMS_PNG, AGENT_PNG])
    capsys.readouterr()
    for argv, message in ((["report", str(tmp_path / "nope")], "no such bag"),
                          (["plot", str(bag), "--at", "0,x"], "comma-separated"),
                          (["report", str(bag), "--at", "99"], "outside the run"),
                          (["report", str(bag), "--threshold", "-1"], "--threshold must be a positive number"),
                          (["report", str(bag), "--threshold", "nan"], "--threshold must be a positive number")):
        args = _cli(argv)
        assert args.handler(args) == 1
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and message in err, err


def test_a_bag_without_ground_truth_is_a_clear_error(tmp_path):
    with BagWriter(tmp_path / "status_only") as writer:
        writer.add_channel("/agent_1/status", "hetform_msgs/msg/FormationStatus")
    with pytest.raises(ReportError, match="no /sim/ground_truth"):
        load_run(tmp_path / "status_only")


def test_run_stats_of_an_earlier_layout_are_read_by_their_recorded_definition():
    """A bag recorded before RunStats had ``unsent``: its bytes, read as today's type, put every
    later field at the wrong offset; read by the definition recorded with them they are what they
    were, and count no step unsent."""
    from mcap_ros2._dynamic import serialize_dynamic
    from rclpy.serialization import deserialize_message

    from hetform_bringup.bag import TopicInfo
    from hetform_bringup.interfaces import msg_definition, type_hash
    from hetform_bringup.report import topic_decoder
    from hetform_msgs.msg import RunStats
    from hetform_sim.messages import run_timing_of

    definition = msg_definition("hetform_msgs/msg/RunStats")
    earlier = "\n".join(line for line in definition.splitlines() if not line.startswith("uint32 unsent"))
    assert earlier != definition
    message = {"header": {"stamp": {"sec": 3, "nanosec": 0}, "frame_id": ""}, "mode": "lockstep", "steps": 300,
               "control_period_s": 0.01, "wall_s": 1.27, "real_time_factor": 2.36, "overruns": 0,
               "overrun_tolerance_s": 0.0, "max_lag_s": 0.0, "kept_up": True, "ids": [1, 2], "on_time": [300, 300],
               "late": [0, 0], "missing": [0, 0], "latency_p50_s": [3e-3, 3e-3], "latency_p99_s": [6e-3, 6e-3],
               "latency_max_s": [0.12, 8e-3]}
    data = serialize_dynamic("hetform_msgs/msg/RunStats", earlier)["hetform_msgs/msg/RunStats"](message)
    recorded = TopicInfo("/sim/run_stats", "hetform_msgs/msg/RunStats", 1, (), "RIHS01_" + "0" * 64, earlier)
    timing = run_timing_of(topic_decoder(recorded, RunStats)(data))
    assert [(a.id, a.on_time, a.latency_max_s) for a in timing.agents] == [(1, 300, 0.12), (2, 300, 8e-3)]
    assert (timing.steps, timing.unsent, timing.kept_up) == (300, 0, True)
    misread = deserialize_message(data, RunStats)
    assert list(misread.ids) != [1, 2]
    today = dataclasses.replace(recorded, type_hash=type_hash("hetform_msgs/msg/RunStats"), definition=definition)
    assert isinstance(topic_decoder(today, RunStats)(serialize_message(RunStats(steps=7))), RunStats)
