"""The run plan (launch_plan): overrides, the run folder and its parameter files; and the
children's command lines built from a plan (launch_processes.node_argv). Checked on disk, no node spun.
"""
from __future__ import annotations

import sys

import pytest
import yaml

from hetform_bringup.launch_processes import node_argv
from hetform_bringup import launch_plan
from hetform_bringup.launch_plan import LaunchError, apply_overrides, new_run_dir, plan_run
from hetform_bringup.params import SIMULATOR_NODE, agent_node_name
from hetform_bringup.scenario import loads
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


def test_runs_started_in_the_same_second_get_folders_of_their_own(tmp_path, monkeypatch):
    monkeypatch.setattr(launch_plan.time, "strftime", lambda _format: "20261225-120000")
    folders = [new_run_dir("quickstart", tmp_path / "runs") for _ in range(3)]
    assert [f.name for f in folders] == ["quickstart-20261225-120000", "quickstart-20261225-120000-2",
                                         "quickstart-20261225-120000-3"]
    assert all(f.is_dir() and not any(f.iterdir()) for f in folders)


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


# -- node_argv --------------------------------------------------------------------------------


def test_node_argv_per_kind(tmp_path):
    plan = plan_run(str(_scenario_file(tmp_path)), run_dir=tmp_path / "run", domain_id=0,
                    topics=["/sim/ground_truth"])
    assert node_argv("agent", plan, 2) == [sys.executable, "-m", "hetform_agent.node", "--ros-args", "-p", "id:=2",
                                           "--params-file", str(plan.param_files[agent_node_name(2)])]
    assert node_argv("sim", plan) == [sys.executable, "-m", "hetform_sim.node", "--ros-args",
                                      "--params-file", str(plan.param_files[SIMULATOR_NODE])]
    params = [item for path in sorted(plan.param_files.values()) for item in ("--params", str(path))]
    assert len(params) == 2 * len(plan.param_files) > 0
    assert node_argv("recorder", plan) == [sys.executable, "-m", "hetform_bringup.recorder", str(plan.bag),
                                           "--scenario", str(plan.scenario_path), *params,
                                           "--topic", "/sim/ground_truth:hetform_msgs/msg/GroundTruth"]
    with pytest.raises(ValueError, match="no node kind 'launcher'"):
        node_argv("launcher", plan)

