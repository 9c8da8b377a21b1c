"""The launcher's pure parts: overrides, the run plan, the ground-truth watch and its summary, argv.

No node is spun: the watch is fed GroundTruth messages built here, the plan is checked on disk.
"""
from __future__ import annotations

import math
import sys
import types

import numpy as np
import pytest
import yaml

from builtin_interfaces.msg import Time
from hetform_bringup import launcher
from hetform_bringup.launcher import (GroundTruthWatch, LaunchError, Summary, _node_argv, apply_overrides,
                                      checkpoint_times, plan_run)
from hetform_bringup.params import SIMULATOR_NODE, agent_node_name
from hetform_bringup.scenario import loads
from hetform_msgs.msg import GroundTruth, VehicleState
from scenario_texts import MINIMAL

VEHICLE_LEADER = """
vehicles:
  vessel: {kind: vessel_diagonal, parameters: eq29}
leader:
  type: vehicle
  vehicle: vessel
  initial_pose: [0.0, 0.0, 0.0]
  path: {type: line, speed_mps: 1.0, heading_rad: 0.0, start: [0.0, 0.0]}
controller: {preset: precise}
agents:
  - {id: 1, vehicle: vessel, initial_pose: [-2.0, 1.0, 0.0], neighbors: [{id: 0, offset: [-2.0, 1.0]}]}
  - id: 2
    vehicle: vessel
    initial_pose: [-2.0, -1.0, 0.0]
    neighbors: [{id: 1, offset: [0.0, -2.0]}]
    controller: {implicit_periods: 2}
timing: {duration_s: 5.0}
"""


def _scenario_file(tmp_path, text=MINIMAL, name="tiny"):
    path = tmp_path / f"{name}.yaml"
    path.write_text(text, encoding="utf-8")
    return path


# -- apply_overrides --------------------------------------------------------------------------


def test_overrides_change_duration_mode_and_recording_only():
    scenario = loads(MINIMAL)
    out = apply_overrides(scenario, duration_s=2.5, realtime=True, record=False)
    assert (out.timing.duration_s, out.timing.mode, out.record.enabled) == (2.5, "realtime", False)
    assert out.timing.control_rate_hz == scenario.timing.control_rate_hz
    assert out.record.topics == scenario.record.topics
    assert out.agents == scenario.agents


def test_no_overrides_leave_the_scenario_as_it_is():
    scenario = loads(MINIMAL)
    assert apply_overrides(scenario) == scenario
    assert apply_overrides(scenario, record=None).record.enabled is scenario.record.enabled


def test_controller_preset_replaces_every_preset_and_keeps_explicit_options():
    scenario = loads(VEHICLE_LEADER)
    assert [a.controller.preset for a in scenario.agents] == ["precise", "precise"]
    out = apply_overrides(scenario, controller_preset="paper")
    assert [a.controller.preset for a in out.agents] == ["paper", "paper"]
    assert out.leader.controller is not None and out.leader.controller.preset == "paper"
    assert out.agents[0].controller.options()["implicit_periods"] == 1.0
    assert out.agents[1].controller.options()["implicit_periods"] == 2
    assert out.agents[1].controller.options()["switching"] == "tanh"


def test_controller_preset_with_a_virtual_leader_touches_the_agents_only():
    scenario = loads(MINIMAL)
    out = apply_overrides(scenario, controller_preset="precise")
    assert out.leader == scenario.leader
    assert [a.controller.preset for a in out.agents] == ["precise", "precise"]


def test_bad_overrides_are_one_line_errors():
    scenario = loads(MINIMAL)
    with pytest.raises(LaunchError) as err:
        apply_overrides(scenario, controller_preset="fast")
    assert str(err.value) == "--controller-preset must be one of paper, precise, robust, got 'fast'"
    with pytest.raises(LaunchError) as err:
        apply_overrides(scenario, duration_s=0.0)
    assert str(err.value) == "--duration must be positive, got 0"


# -- plan_run ---------------------------------------------------------------------------------


def test_plan_writes_the_run_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    source = _scenario_file(tmp_path)
    plan = plan_run(str(source), run_dir=tmp_path / "run")
    assert plan.run_dir == tmp_path / "run"
    assert (plan.run_dir / "logs").is_dir()
    assert (plan.run_dir / "scenario.yaml").read_text(encoding="utf-8") == MINIMAL
    assert plan.scenario_path == source
    assert sorted(plan.param_files) == sorted([SIMULATOR_NODE, agent_node_name(1), agent_node_name(2)])
    assert all(path.parent == plan.run_dir / "params" and path.is_file() for path in plan.param_files.values())
    assert plan.domain_id == 42
    assert plan.bag == plan.run_dir / "bag"  # recording is on by default
    sim = yaml.safe_load(plan.param_files[SIMULATOR_NODE].read_text())[SIMULATOR_NODE]["ros__parameters"]
    assert sim["participants"] == ["launcher", "recorder"]
    assert ("/sim/ground_truth", "hetform_msgs/msg/GroundTruth") in plan.topics


def test_plan_without_recording_has_no_bag_and_no_recorder_participant(tmp_path):
    plan = plan_run(str(_scenario_file(tmp_path)), run_dir=tmp_path / "run", record=False, domain_id=7,
                    duration_s=1.0)
    assert plan.bag is None and plan.domain_id == 7
    assert plan.scenario.timing.duration_s == 1.0
    sim = yaml.safe_load(plan.param_files[SIMULATOR_NODE].read_text())[SIMULATOR_NODE]["ros__parameters"]
    assert sim["participants"] == ["launcher"]
    assert sim["duration_s"] == 1.0


def test_plan_with_a_bag_path_records_there_and_selects_topics(tmp_path):
    plan = plan_run(str(_scenario_file(tmp_path)), run_dir=tmp_path / "run", bag=tmp_path / "elsewhere",
                    topics=["/sim/ground_truth", "/agent_1/status"], domain_id=0)
    assert plan.bag == tmp_path / "elsewhere"
    assert plan.topics == [("/sim/ground_truth", "hetform_msgs/msg/GroundTruth"),
                           ("/agent_1/status", "hetform_msgs/msg/FormationStatus")]


def test_plan_refuses_a_used_run_folder_and_a_bad_domain(tmp_path):
    source = str(_scenario_file(tmp_path))
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "old.txt").write_text("x")
    with pytest.raises(LaunchError) as err:
        plan_run(source, run_dir=tmp_path / "used")
    assert str(err.value) == f"run folder {tmp_path / 'used'} exists and is not empty"
    with pytest.raises(LaunchError) as err:
        plan_run(source, run_dir=tmp_path / "run", domain_id=233)
    assert str(err.value) == "--domain must be 0..232, got 233"


# -- _node_argv -------------------------------------------------------------------------------


def test_node_argv_per_kind(tmp_path):
    plan = plan_run(str(_scenario_file(tmp_path)), run_dir=tmp_path / "run", domain_id=0,
                    topics=["/sim/ground_truth"])
    base = [sys.executable, "-m", "hetform_bringup.cli", "node"]
    scenario = ["--scenario", str(plan.scenario_path)]
    assert _node_argv("agent", plan, 2) == base + ["agent"] + scenario + [
        "--id", "2", "--params-file", str(plan.param_files[agent_node_name(2)])]
    assert _node_argv("sim", plan) == base + ["sim"] + scenario + [
        "--params-file", str(plan.param_files[SIMULATOR_NODE])]
    assert _node_argv("recorder", plan) == base + ["recorder"] + scenario + [
        "--bag", str(plan.bag), "--run-dir", str(plan.run_dir),
        "--topic", "/sim/ground_truth:hetform_msgs/msg/GroundTruth"]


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
    monkeypatch.setattr(launcher, "time", types.SimpleNamespace(monotonic=lambda: now[0]))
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
