"""The simulator's ROS parameters -> WorldConfig and RunSettings, and one-line errors for bad ones."""
from __future__ import annotations

import pytest
from rclpy.node import Node
from standin import overrides, vehicle_parameters

from hetform_sim.parameters import SimulatorParameterError, read_settings, read_world


def _minimal(**extra: object) -> dict[str, object]:
    params: dict[str, object] = {"agent_ids": [0, 1], "duration_s": 2}
    params.update(vehicle_parameters(0, "eq29"))
    params.update(vehicle_parameters(1, "eq31"))
    params.update({"edges.source": [0], "edges.target": [1], "edges.weight": [1], "edges.offset_x": ["-1"],
                   "edges.offset_y": ["t/12 - 10"]})
    params.update(extra)
    return params


def _read(context, params):
    node = Node("simulator", namespace="/sim", context=context, parameter_overrides=overrides(params))
    try:
        settings = read_settings(node)
        return settings, read_world(node, settings)
    finally:
        node.destroy_node()


def test_defaults_and_integer_values_are_accepted(ros_context):
    settings, world = _read(ros_context, _minimal(**{"agent_1.initial_pose": [1, -2, 0]}))
    assert (settings.mode, settings.duration_s, settings.control_rate_hz) == ("lockstep", 2.0, 100.0)
    assert settings.steps == 200
    assert (settings.agent_timeout_s, settings.resend_s, settings.startup_timeout_s) == (5.0, 0.5, 60.0)
    assert settings.lockstep_delivery == "best_effort"
    assert (settings.participant_window, settings.markers_every, settings.participants) == (20, 20, ())
    assert world.control_period_s == 0.01 and world.max_substep_s == 0.01 and world.seed == 0
    assert [a.id for a in world.agents] == [0, 1]
    assert world.agents[1].initial_pose == (1.0, -2.0, 0.0) and world.agents[1].vehicle.kind == "diff_drive"
    assert world.agents[0].disturbance == ("0", "0", "0") and world.agents[0].actuator_max is None
    edge = world.edges[0]
    assert (edge.source, edge.target, edge.weight) == (0, 1, 1.0)
    assert edge.offset.evaluate(24.0)[0] == ((-1.0, -8.0))
    assert world.faults == () and world.leader.type == "vehicle"
    assert not world.agents[0].noise.active
    assert (world.command_timeout_s, world.on_command_timeout) == (pytest.approx(0.05), "zero")  # 5 periods


def test_sensor_noise_per_agent(ros_context):
    params = _minimal(**{"agent_1.noise.heading_rad": 0.002, "agent_1.noise.relative_position_m": 0.005})
    _, world = _read(ros_context, params)
    noise = world.agents[1].noise
    assert (noise.heading_rad, noise.relative_position_m, noise.velocity_mps) == (0.002, 0.005, 0.0)


def test_a_virtual_leader_has_a_path_and_no_plant(ros_context):
    params = _minimal(**{"leader.type": "virtual", "agent_0.vehicle.kind": "virtual", "path.type": "waypoints",
                         "path.waypoints": [0, 0, 10, 0], "path.speed": 1})
    _, world = _read(ros_context, params)
    assert [a.id for a in world.agents] == [1]
    assert world.leader.type == "virtual" and world.leader.path.position(5.0) == pytest.approx((5.0, 0.0))


def test_faults_are_read_as_a_table(ros_context):
    params = _minimal(**{"faults.kind": ["break", "loss"], "faults.source": [0, 0], "faults.target": [1, 1],
                         "faults.start_s": [5, 0], "faults.end_s": [-1.0, 2.5], "faults.value": [0.0, 0.25], "seed": 4})
    _, world = _read(ros_context, params)
    assert [(f.kind, f.start_s, f.end_s, f.value) for f in world.faults] == [("break", 5.0, -1.0, 0.0),
                                                                            ("loss", 0.0, 2.5, 0.25)]
    assert world.seed == 4


@pytest.mark.parametrize("change, message", [
    ({"agent_ids": None}, "parameter agent_ids is required"),
    ({"agent_ids": [1, 2]}, "parameter agent_ids must list distinct non-negative ids including the leader 0"),
    ({"duration_s": "long"}, "parameter duration_s must be a finite number, got 'long'"),
    ({"duration_s": -1.0}, "parameter duration_s must be positive, got -1"),
    ({"mode": "fast"}, "parameter mode must be one of lockstep, realtime, got 'fast'"),
    ({"lockstep_delivery": "fast"}, "parameter lockstep_delivery must be one of best_effort, reliable, got 'fast'"),
    ({"agent_1.vehicle.kind": "hovercraft"}, "parameter agent_1.vehicle.kind: unknown kind 'hovercraft'"),
    ({"agent_1.vehicle.m": -3.0}, "parameters agent_1.vehicle.*: diff_drive: m must be positive, got -3.0"),
    ({"agent_1.initial_pose": [0.0, 1.0]}, "parameter agent_1.initial_pose must be [x, y, theta]"),
    ({"agent_1.limits.actuator_max": [1.0]}, "parameter agent_1.limits.actuator_max must have 2 values"),
    ({"edges.weight": [1.0, 2.0]}, "parameters edges.* must have equal lengths"),
    ({"edges.offset_y": ["t +"]}, "parameters edges.offset_*: edge 0->1:"),
    ({"leader.type": "virtual"}, "parameter agent_0.vehicle.kind must be 'virtual' for a virtual leader"),
    ({"participants": ["re corder"]}, "parameter participants: 're corder' is not a valid name"),
    ({"command_timeout_s": -0.5}, "parameter command_timeout_s must be >= 0, got -0.5"),
    ({"on_command_timeout": "coast"}, "parameter on_command_timeout must be one of zero, hold, got 'coast'"),
])
def test_bad_parameters_raise_one_readable_error(ros_context, change, message):
    params = {k: v for k, v in _minimal(**change).items() if v is not None}
    with pytest.raises(SimulatorParameterError) as info:
        _read(ros_context, params)
    assert str(info.value).startswith(message)
    assert "\n" not in str(info.value)
