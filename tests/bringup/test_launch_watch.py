"""The launcher's watch (launch_watch): checkpoints, the summary and the ground-truth watch.

No node is spun: the watch is fed GroundTruth messages built here.
"""
from __future__ import annotations

import math
import types

import numpy as np
import pytest

from builtin_interfaces.msg import Time
from hetform_bringup import launch_watch
from hetform_bringup.launch_watch import GroundTruthWatch, Summary, checkpoint_times
from hetform_msgs.msg import GroundTruth, VehicleState


# -- checkpoints, Summary ---------------------------------------------------------------------


@pytest.mark.parametrize("duration, expected", [
    (45.0, [5.0, 10.0, 25.0, 30.0, 45.0]),
    (60.0, [5.0, 10.0, 25.0, 30.0, 45.0, 60.0]),
    (90.0, [5.0, 10.0, 25.0, 30.0, 45.0, 60.0, 90.0]),
    (8.0, [5.0, 8.0]),
    (5.0, [5.0]),
    (2.0, [2.0]),
])
def test_checkpoint_times(duration, expected):
    assert checkpoint_times(duration) == expected


def test_summary_numbers_and_lines():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    rms = np.array([2.0, 0.5, 0.05, 0.2, 0.01])
    summary = Summary(t, rms, wall_s=2.0, checkpoints=[(2.0, 0.05), (4.0, 0.01)])
    assert summary.settling_time_s == 4.0  # 0.2 at 3 s: below 0.1 m for good only from 4 s
    assert summary.max_error_m == 2.0
    assert summary.real_time_factor == 2.0
    assert summary.lines() == [
        "RMS formation error: 0.0500 m at 2 s, 0.0100 m at 4 s",
        "settling time (RMS < 0.1 m for good): 4.00 s",
        "max RMS error: 2.0000 m; final: 0.0100 m at 4.00 s",
        "real-time factor: 2.00x (4.0 s simulated in 2.0 s)",
    ]


def test_summary_of_a_run_that_never_settles():
    summary = Summary(np.array([0.0, 1.0]), np.array([1.0, 0.5]), wall_s=0.0)
    assert summary.settling_time_s is None
    assert math.isnan(summary.real_time_factor)
    assert summary.lines()[1] == "settling time (RMS < 0.1 m for good): not settled"


def test_empty_summary():
    summary = Summary(np.array([]), np.array([]), wall_s=0.0)
    assert summary.settling_time_s is None
    assert math.isnan(summary.max_error_m) and math.isnan(summary.real_time_factor)
    assert summary.lines() == ["no ground truth received"]


# -- GroundTruthWatch -------------------------------------------------------------------------


def _truth(t: float, *errors: tuple[float, float]) -> GroundTruth:
    """Ground truth at t: a leader (error 0) and one follower per (e_x, e_y)."""
    msg = GroundTruth()
    msg.header.stamp = Time(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))
    msg.vehicles = [VehicleState(id=0, vehicle_type="virtual")] + [
        VehicleState(id=i, vehicle_type="vessel_diagonal", formation_error=[e_x, e_y, 0.3])
        for i, (e_x, e_y) in enumerate(errors, start=1)]
    return msg


@pytest.fixture
def clock(monkeypatch):
    """The launcher's wall clock, advanced by hand."""
    now = [100.0]
    monkeypatch.setattr(launch_watch, "time", types.SimpleNamespace(monotonic=lambda: now[0]))
    return now


def test_watch_rms_over_followers_and_progress(clock):
    watch = GroundTruthWatch()
    reported = []
    watch.report_progress = reported.append
    assert watch.latest is None
    watch.on_ground_truth(_truth(0.0, (3.0, 4.0), (0.0, 0.0)))
    clock[0] = 101.0
    watch.on_ground_truth(_truth(0.5, (0.6, 0.8), (0.0, 0.0)))
    assert watch.latest == (0.5, math.sqrt(0.5))  # sqrt(mean(|e_1|^2, |e_2|^2)), the leader left out
    assert (watch.first_wall, watch.last_wall) == (100.0, 101.0)
    assert [(s.sec, s.nanosec) for s in reported] == [(0, 0), (0, 500_000_000)]


def test_watch_ignores_re_sent_steps_but_reports_their_progress(clock):
    watch = GroundTruthWatch()
    reported = []
    watch.report_progress = reported.append
    watch.on_ground_truth(_truth(1.0, (1.0, 0.0)))
    clock[0] = 105.0
    watch.on_ground_truth(_truth(1.0, (9.0, 0.0)))  # the same step again
    watch.on_ground_truth(_truth(0.5, (9.0, 0.0)))  # an older one
    assert watch.latest == (1.0, 1.0)
    assert watch.last_wall == 100.0
    assert len(reported) == 3
    assert watch.summary(1.0).t.tolist() == [1.0]


def test_watch_with_only_a_leader_has_zero_error(clock):
    watch = GroundTruthWatch()
    watch.on_ground_truth(_truth(0.0))
    assert watch.latest == (0.0, 0.0)


def test_watch_summary_takes_the_nearest_sample_at_each_reached_checkpoint(clock):
    watch = GroundTruthWatch()
    for k in range(0, 121):  # 0 .. 12 s at 10 Hz, error 1 m falling by 0.08 m/s
        t = k / 10.0
        clock[0] = 100.0 + t / 4.0
        watch.on_ground_truth(_truth(t, (1.0 - 0.08 * t, 0.0)))
    summary = watch.summary(duration_s=30.0)
    assert summary.t.size == 121
    assert summary.wall_s == pytest.approx(3.0)
    assert summary.real_time_factor == pytest.approx(4.0)
    assert summary.checkpoints == [(5.0, pytest.approx(0.6)), (10.0, pytest.approx(0.2))]
    assert summary.settling_time_s == pytest.approx(11.3)  # the first sample below 0.1 m
    assert summary.max_error_m == 1.0


def test_empty_watch_summary(clock):
    summary = GroundTruthWatch().summary(10.0)
    assert summary.t.size == 0 and summary.wall_s == 0.0 and summary.checkpoints == []


def test_agents_are_unanswered_only_while_the_run_has_stood_at_step_0_for_the_delay():
    unanswered = launch_watch.unanswered_at_start
    assert unanswered(100.0, None, None, set(), [1, 2]) == []  # step 0 not out yet
    assert unanswered(101.9, 0.0, 100.0, {1}, [1, 2], after_s=2.0) == []
    assert unanswered(102.0, 0.0, 100.0, {1}, [2, 1, 3], after_s=2.0) == [2, 3]
    # The run has moved on: every live agent answered step 0, whatever the launcher has heard of them.
    assert unanswered(102.0, 0.01, 100.0, {1}, [2, 1, 3], after_s=2.0) == []


def test_an_agent_has_answered_once_its_first_mode_arrived():
    watch = GroundTruthWatch()
    assert watch.answered() == set()
    watch.on_mode(3, types.SimpleNamespace(header=types.SimpleNamespace(stamp=Time(sec=0)), mode=0))
    assert watch.answered() == {3}


def test_a_run_that_shared_its_domain_gets_no_formation_summary(clock):
    """Another run's ground truth came in on the same topic: the summary would mix two runs."""
    watch = GroundTruthWatch()
    watch.report_progress = lambda stamp: None
    watch.on_ground_truth(_truth(0.0, (3.0, 4.0), (0.0, 0.0)))
    plan = types.SimpleNamespace(bag=None, run_dir="runs/x", scenario=types.SimpleNamespace(
        timing=types.SimpleNamespace(duration_s=1.0, period_s=0.01)))
    lines = []
    launch_watch.print_summary(plan, watch, lines.append, mixed=True)
    assert lines == ["no formation summary: the ground truth on this domain came from two runs", "run folder: runs/x"]
    lines.clear()
    launch_watch.print_summary(plan, watch, lines.append)
    assert lines[0].startswith("RMS formation error:") and "timing: no /sim/run_stats received" in lines
