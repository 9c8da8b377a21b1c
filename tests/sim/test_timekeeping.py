"""Realtime deadlines, the command ledger and the run's timing figures (hetform_sim.timekeeping)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hetform_msgs.msg import RunStats
from hetform_sim.messages import run_stats_message, run_timing_of
from hetform_sim.timekeeping import (AgentTiming, CommandLedger, Deadlines, LatencyHistogram, RunTiming, _bucket,
                                     latency_percentiles, run_timing)

MS = 1_000_000


def test_deadlines_count_overruns_beyond_the_tolerance_and_keep_the_max_lag():
    d = Deadlines(10 * MS, start_ns=1000 * MS, tolerance_ns=5 * MS)
    assert [d.due(n * MS) for n in (999, 1000, 1009, 1010, 1035)] == [0, 0, 0, 1, 3]
    assert d.record(1, 1012 * MS) == 2 * MS       # 2 ms late: within tolerance
    assert d.record(2, 1025 * MS + 1) == 5 * MS + 1  # just beyond: an overrun
    assert d.record(3, 1029 * MS) == -1 * MS       # early
    assert (d.overruns, d.max_lag_ns) == (1, 5 * MS + 1)


def test_ledger_on_time_late_missing_and_latency():
    ledger = CommandLedger([2, 1])
    ledger.published(0, 100 * MS)
    assert ledger.received(1, 0, 103 * MS)
    assert not ledger.received(1, 0, 104 * MS), "a repeat is not counted again"
    ledger.close()  # step 0: agent 1 on time, agent 2 nothing yet
    ledger.published(1, 110 * MS)
    assert ledger.received(2, 0, 112 * MS), "late, but its newest: the actuator takes it"
    ledger.close()  # step 1: nobody answered it
    ledger.published(2, 120 * MS)
    assert ledger.received(2, 2, 121 * MS)
    assert not ledger.received(2, 1, 122 * MS), "older than its newest: out of order, ignored"
    ledger.close()
    assert ledger.on_time == {1: 1, 2: 1} and ledger.late == {1: 0, 2: 1}
    assert [ledger.missing(1), ledger.missing(2)] == [2, 1]
    assert ledger.latencies[1].percentiles() == pytest.approx((3e-3, 3e-3, 3e-3))
    # 1 and 12 ms: p50 halfway, p99 at 0.99 of the way (as latency_percentiles interpolates)
    assert ledger.latencies[2].percentiles() == pytest.approx((6.5e-3, 11.89e-3, 12e-3))


def test_ledger_a_step_whose_sample_went_to_nobody_is_unsent_not_missing():
    ledger = CommandLedger([1])
    ledger.published(0, 0)
    assert ledger.open_step_sent
    ledger.close()  # step 0: sent, not answered: missing
    assert not ledger.open_step_sent
    ledger.close()  # step 1: integrated while catching up, no sample
    ledger.close()  # step 2: the same
    ledger.published(3, 30 * MS)
    ledger.received(1, 3, 31 * MS)
    ledger.close()
    assert (ledger.closed, ledger.unsent, ledger.on_time[1], ledger.late[1], ledger.missing(1)) == (4, 2, 1, 0, 1)


def test_latency_histogram_is_exact_below_1024_ns_and_within_0_2_percent_above():
    exact = LatencyHistogram()
    for value in range(1024):
        exact.add(value)
    assert len(exact.buckets) == 1024
    assert exact.percentiles() == pytest.approx(latency_percentiles(range(1024)), rel=1e-12)
    values = [1_000_000 + 997 * k for k in range(100_000)]
    assert all(a <= b for a, b in zip(map(_bucket, values), map(_bucket, values[1:]))), "monotonic"
    assert all(_bucket(v) != _bucket(v + v // 512 + 1) for v in values), "no bucket is 0.2 % of its values wide"


def test_latency_histogram_stays_small_however_long_the_run():
    """Latencies over seven doublings (1 to 128 ms) fill at most the 512 buckets of each of the
    eight octaves they touch, however many there are."""
    histogram = LatencyHistogram()
    latencies = np.exp(np.random.default_rng(0).uniform(np.log(1e6), np.log(128e6), 200_000)).astype(np.int64)
    for value in latencies.tolist():
        histogram.add(value)
    assert histogram.count == 200_000 and len(histogram.buckets) <= 8 * 512
    p50, p99, top = histogram.percentiles()
    e50, e99, etop = latency_percentiles(latencies)
    assert p50 == pytest.approx(e50, rel=2e-3) and p99 == pytest.approx(e99, rel=2e-3) and top == etop


def test_latency_histogram_without_samples_and_with_a_negative_one():
    assert LatencyHistogram().percentiles() == pytest.approx((math.nan,) * 3, nan_ok=True)
    histogram = LatencyHistogram()
    histogram.add(-5)  # a clock step between two readings counts as no latency
    assert histogram.percentiles() == (0.0, 0.0, 0.0)


def test_latency_percentiles():
    assert latency_percentiles([]) == pytest.approx((math.nan,) * 3, nan_ok=True)
    p50, p99, top = latency_percentiles([k * MS for k in range(1, 101)])
    assert (p50, p99, top) == pytest.approx((50.5e-3, 99.01e-3, 100e-3))


def _timing(mode: str, rtf_wall_s: float, overruns: int, unsent: int = 0) -> RunTiming:
    """1000 steps, every sample answered in 2 ms except the last ``unsent`` ones: never sent."""
    ledger = CommandLedger([1])
    for k in range(1000):
        if k < 1000 - unsent:
            ledger.published(k, k * 10 * MS)
            ledger.received(1, k, k * 10 * MS + 2 * MS)
        ledger.close()
    deadlines = Deadlines(10 * MS, 0, 5 * MS) if mode == "realtime" else None
    if deadlines is not None:
        deadlines.overruns, deadlines.max_lag_ns = overruns, 7 * MS
    return run_timing(mode, 0.01, round(rtf_wall_s * 1e9), ledger, deadlines)


def test_kept_up_needs_the_rtf_and_few_overruns():
    assert _timing("realtime", 10.0, 4).kept_up
    assert not _timing("realtime", 10.0, 5).kept_up, "5 of 1000 steps = 0.5 %: not below it"
    assert not _timing("realtime", 10.2, 0).kept_up, "RTF 0.98"
    assert _timing("lockstep", 40.0, 0).kept_up, "lockstep never has to keep up"


def test_figures_and_lines():
    timing = _timing("realtime", 10.2, 6)
    assert timing.real_time_factor == pytest.approx(10.0 / 10.2)
    assert timing.agents == (AgentTiming(1, 1000, 0, 0, 2e-3, 2e-3, 2e-3),)
    lines = timing.lines()
    assert lines[0] == "realtime: 1000 steps of 10 ms in 10.20 s wall, achieved real-time factor 0.980x"
    assert lines[1] == "overruns (> 5 ms behind start + k h): 6 (0.60 % of steps), max lag 7.0 ms"
    assert lines[2] == "realtime NOT kept: needs RTF >= 0.99 and overruns < 0.5 % of steps"
    assert lines[-1].split() == ["1", "1000", "0", "0", "2.00", "2.00", "2.00"]
    behind = _timing("realtime", 10.2, 6, unsent=4)
    assert behind.unsent == 4 and behind.agents[0].missing == 0
    assert behind.lines()[2] == ("4 of them integrated while catching up, their samples sent to no agent"
                                 " (so no command could answer them: not counted below)")


def test_round_trips_through_the_message_and_json():
    timing = _timing("realtime", 10.0, 3, unsent=2)
    msg = run_stats_message(timing, (10, 0))
    assert isinstance(msg, RunStats) and msg.kept_up and (msg.header.stamp.sec, msg.header.stamp.nanosec) == (10, 0)
    assert run_timing_of(msg) == timing
    assert RunTiming.from_dict(timing.as_dict()) == timing
    silent = RunTiming("lockstep", 1, 0.01, 1.0, 0.01, 0, 0.0, 0.0, (AgentTiming(3, 0, 0, 1, *(math.nan,) * 3),))
    assert silent.as_dict()["agents"]["3"]["latency_p99_s"] is None
    assert math.isnan(RunTiming.from_dict(silent.as_dict()).agents[0].latency_max_s)
