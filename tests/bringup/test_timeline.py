"""The fault timeline (timeline.py): periods from status streams, lines in time order."""
from __future__ import annotations

import numpy as np

from hetform_bringup.timeline import AgentEventRecord, ModePeriod, change_periods, mode_periods, timeline_lines

NAMES = {0: "NOMINAL", 1: "HYBRID", 2: "DEGRADED", 3: "HOLD"}


def test_periods_are_runs_of_a_mode_and_a_silent_gap_ends_one():
    t = np.round(np.arange(10) * 0.01, 9)
    modes = {3: (t, np.array([0, 2, 2, 2, 0, 0, 3, 3, 3, 3])),
             5: (np.delete(t, [3, 4]), np.array([2, 2, 2, 2, 2, 2, 2, 2]))}  # 5 silent at 0.03, 0.04
    periods = mode_periods(modes, 0.01, NAMES)
    assert [(p.agent, p.mode, round(p.start_s, 9), round(p.end_s, 9)) for p in periods] == [
        (5, "DEGRADED", 0.0, 0.03), (3, "DEGRADED", 0.01, 0.04), (5, "DEGRADED", 0.05, 0.1), (3, "HOLD", 0.06, 0.1)]
    assert [p.mode for p in mode_periods(modes, 0.01, NAMES, wanted=("HOLD",))] == ["HOLD"]


def test_change_periods_end_at_the_next_change_a_death_or_the_run_end():
    changes = {3: ([0.0, 0.01, 0.04, 0.06], [0, 2, 0, 3]),   # the stream above, as changes only
               5: ([0.0, 0.05], [2, 2]),                      # died at 0.03, restarted at 0.05
               6: ([0.0, 0.02], [1, 0])}                      # HYBRID is not a timeline mode
    periods = change_periods(changes, {5: [0.03]}, end_s=0.1, names=NAMES)
    assert [(p.agent, p.mode, p.start_s, p.end_s) for p in periods] == [
        (5, "DEGRADED", 0.0, 0.03), (3, "DEGRADED", 0.01, 0.04), (5, "DEGRADED", 0.05, 0.1), (3, "HOLD", 0.06, 0.1)]
    assert change_periods(changes, {}, 0.1, NAMES, wanted=("HOLD",)) == [ModePeriod(3, "HOLD", 0.06, 0.1)]


def test_lines_merge_events_and_periods_by_time():
    events = [AgentEventRecord(7.5, 4, 0, "its process ended: killed by SIGKILL"),
              AgentEventRecord(7.56, 4, 2, "no valid command for more than 0.05 s: zero")]
    periods = [ModePeriod(5, "HOLD", 7.55, 40.0), ModePeriod(3, "DEGRADED", 7.55, 12.0)]
    assert timeline_lines(events, periods, end_s=40.0, dt=0.01) == [
        "agent 4 died at t = 7.50 s (its process ended: killed by SIGKILL)",
        "agent 3 DEGRADED from 7.55 s to 12.00 s",
        "agent 5 HOLD from 7.55 s to the end",
        "agent 4 actuator watchdog at t = 7.56 s (no valid command for more than 0.05 s: zero)"]
