"""hetform_bringup.params: scenario -> per-node ros__parameters, ROS-typed, read back by rcl and by
the simulator's own parameter reader."""
from __future__ import annotations

import contextlib
import math
from typing import Iterator

import pytest
import yaml

from hetform_agent.controller import DEFAULT_PRESET
from hetform_agent.expression import Expression
from hetform_bringup import params as P
from hetform_bringup import scenario as S
from hetform_bringup.testing import unique_domain_id

import rclpy  # noqa: E402 - after hetform_bringup.testing set the discovery range
from rclpy.context import Context  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

INTEGER_NAMES = {"id", "neighbors", "agent_ids", "edges.source", "edges.target", "faults.source",
                 "faults.target", "seed"}

TRICKY = """
name: tricky
vehicles:
  vessel: {kind: vessel_diagonal, parameters: eq29}
  robot:
    kind: diff_drive
    parameters: eq31
    limits: {actuator_min: [-1, -2], actuator_max: [1, 2]}
leader:
  type: vehicle
  vehicle: vessel
  initial_pose: [0, 0, 0]
  path: {type: waypoints, points: [[0, 0], [10, 0], [10, 5]], speed_mps: 1}
agents:
  - {id: 1, vehicle: vessel, initial_pose: [-2, 1, 0], neighbors: [{id: 0, offset: [0.00001, "1e3*t"]}]}
  - {id: 2, vehicle: robot, initial_pose: [-2, -1, 0], neighbors: [{id: 1, offset: [0, -2]}]}
faults:
  - {type: link_break, edge: "0->1", at_s: 1, until_s: 2}
  - {type: packet_loss, edge: [1, 2], probability: 0.25}
  - {type: delay, edge: "1->2", seconds: 0.02, at_s: 3}
  - {type: stop_agent, id: 2, at_s: 4}
timing: {duration_s: 5, control_rate_hz: 50, mode: realtime}
simulation: {seed: 7}
record: {enabled: false}
"""


def tricky() -> S.Scenario:
    return S.loads(TRICKY, source="tricky.yaml")


def flatten(tree: dict, prefix: str = "") -> dict:
    """Nested parameter mappings -> dotted names."""
    flat = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat


@contextlib.contextmanager
def node_reading(path, node_name: str, **kwargs) -> Iterator[Node]:
    """A node of that fully qualified name started with ``--params-file path`` on its own domain."""
    namespace, name = node_name.rsplit("/", 1)
    context = Context()
    rclpy.init(args=["--ros-args", "--params-file", str(path)], context=context, domain_id=unique_domain_id())
    try:
        node = Node(name, namespace=namespace, context=context, **kwargs)
        try:
            yield node
        finally:
            node.destroy_node()
    finally:
        context.try_shutdown()


def expected_type(name: str, value) -> Parameter.Type:
    if isinstance(value, bool):
        return Parameter.Type.BOOL
    if isinstance(value, str):
        return Parameter.Type.STRING
    if isinstance(value, list):
        return {int: Parameter.Type.INTEGER_ARRAY, float: Parameter.Type.DOUBLE_ARRAY,
                str: Parameter.Type.STRING_ARRAY}[type(value[0])]
    return Parameter.Type.INTEGER if isinstance(value, int) else Parameter.Type.DOUBLE


# ---------------------------------------------------------------------------------------------
# Agents


def test_follower_parameters_of_example1_agent_6():
    sc = S.load(S.resolve("example1_pentagram"))
    params = P.agent_parameters(sc, 6)
    eq30 = {"m11": 1.317, "m22": 3.832, "m33": 0.926, "d11": 5.252, "d22": 14.138, "d33": 2.262,
            "alpha11": 1.51, "alpha22": 1.747, "alpha33": 1.592}
    expected = {"use_sim_time": False, "id": 6, "role": "follower", "vehicle.kind": "vessel_diagonal",
                **{f"vehicle.{k}": v for k, v in eq30.items()},
                "neighbors": [1, 5], "weights": [0.4, 0.6],
                "gains.lambda": -1.0, "gains.k1": 3.0, "gains.k2": 3.0, "gains.c": 3.0, "gains.phi": 0.05,
                "gains.omega_min": 0.1, "linear_law": "remark3", "control_rate_hz": 100.0, "mode": "lockstep",
                "lockstep_delivery": "best_effort", "link_timeout_s": 0.03, "controller.preset": DEFAULT_PRESET}
    offsets = {k: params.pop(k) for k in ("offsets_x", "offsets_y")}
    assert params == expected
    # d_6j(t) = R(0.5 t)(P_6 - P_j), P_6 = 9.434 at 54 deg, P_1 = 3 at 90 deg, P_5 = 3 at 18 deg
    t = 2.0
    p6 = (9.434 * math.cos(math.radians(54)), 9.434 * math.sin(math.radians(54)))
    for k, (radius, degrees) in enumerate([(3.0, 90.0), (3.0, 18.0)]):
        rel = (p6[0] - radius * math.cos(math.radians(degrees)), p6[1] - radius * math.sin(math.radians(degrees)))
        c, s = math.cos(0.5 * t), math.sin(0.5 * t)
        got = (Expression.parse(offsets["offsets_x"][k]).value(t), Expression.parse(offsets["offsets_y"][k]).value(t))
        assert got == pytest.approx((c * rel[0] - s * rel[1], s * rel[0] + c * rel[1]))


def test_vehicle_leader_has_a_path_and_no_neighbor_topics():
    sc = S.load(S.resolve("example1_pentagram"))
    params = P.agent_parameters(sc, 0)
    assert params["role"] == "leader" and params["id"] == 0 and params["use_sim_time"] is False
    # its one neighbor, the path's reference point, is computed on board: no link topics
    assert not {"neighbors", "weights", "offsets_x", "offsets_y"} & set(params)
    assert (params["path.type"], params["path.x"], params["path.y"]) == ("expression", "t", "0")
    assert "path.waypoints" not in params and "path.speed" not in params
    assert "path.type" not in P.agent_parameters(sc, 1)


def test_waypoint_leader_limits_and_omitted_values():
    sc = tricky()
    leader = P.agent_parameters(sc, 0)
    assert leader["path.type"] == "waypoints"
    assert leader["path.waypoints"] == [0.0, 0.0, 10.0, 0.0, 10.0, 5.0] and leader["path.speed"] == 1.0
    assert "path.x" not in leader and "limits.actuator_min" not in leader
    robot = P.agent_parameters(sc, 2)
    assert (robot["limits.actuator_min"], robot["limits.actuator_max"]) == ([-1.0, -2.0], [1.0, 2.0])
    assert robot["gains.phi"] == pytest.approx(0.1) and robot["link_timeout_s"] == pytest.approx(0.06)
    assert robot["mode"] == "realtime" and robot["control_rate_hz"] == 50.0


def test_nodes_that_do_not_exist_raise():
    sc = S.load(S.resolve("example2_triangle"))
    with pytest.raises(P.ParameterError, match="virtual leader"):
        P.agent_parameters(sc, 0)
    with pytest.raises(P.ParameterError, match="no agent 9"):
        P.agent_parameters(sc, 9)
    assert list(P.node_parameters(sc)) == [f"/agent_{i}/controller" for i in range(1, 6)] + ["/sim/simulator"]


# ---------------------------------------------------------------------------------------------
# Simulator


def test_simulator_parameters_of_example1():
    sc = S.load(S.resolve("example1_pentagram"))
    params = P.simulator_parameters(sc)
    assert params["agent_ids"] == list(range(11)) and params["leader.type"] == "vehicle"
    assert params["agent_0.vehicle.kind"] == "vessel_diagonal" and params["agent_0.initial_pose"] == [0.0, 0.0, 0.0]
    assert params["agent_9.vehicle.kind"] == "diff_drive" and params["agent_9.vehicle.d"] == 0.08
    assert params["agent_9.initial_pose"] == [-0.605, -11.444, 0.0]
    assert params["agent_4.disturbance"] == ["0.25*sin(t) + 0.5*sin(20*t)", "0", "0.4*sin(t) + 0.5*sin(10*t)"]
    assert list(zip(params["edges.source"], params["edges.target"], params["edges.weight"])) == [
        (0, 1, 1.0), (0, 2, 1.0), (0, 3, 1.0), (0, 4, 1.0), (0, 5, 1.0), (1, 6, 0.4), (5, 6, 0.6),
        (1, 7, 1.0), (2, 8, 1.0), (3, 9, 0.3), (4, 9, 0.7), (4, 10, 1.0)]
    assert params["edges.offset_x"][5] == P.agent_parameters(sc, 6)["offsets_x"][0]
    assert (params["faults.kind"], params["faults.source"], params["faults.target"]) == (["break"] * 2, [5, 4], [6, 9])
    assert (params["faults.start_s"], params["faults.end_s"], params["faults.value"]) == ([5.0] * 2, [-1.0] * 2, [0.0] * 2)
    assert params["participants"] == ["recorder"] and params["duration_s"] == 45.0
    assert (params["seed"], params["max_substep_s"], params["agent_timeout_s"], params["startup_timeout_s"]) == (
        0, 0.01, 5.0, 60.0)
    assert params["lockstep_delivery"] == "best_effort" and params["resend_s"] == 0.5
    assert not any(name.startswith(("agent_0.limits", "use_sim_time")) for name in params)


def test_virtual_leader_and_no_faults_in_the_simulator():
    params = P.simulator_parameters(S.load(S.resolve("example2_triangle")))
    assert [n for n in params if n.startswith("agent_0.")] == ["agent_0.vehicle.kind"]
    assert params["agent_0.vehicle.kind"] == "virtual" and params["leader.type"] == "virtual"
    assert (params["path.x"], params["path.y"]) == ("t", "sin(t)")
    assert not [n for n in params if n.startswith("faults.")]


def test_link_faults_and_participants():
    sc = tricky()
    params = P.simulator_parameters(sc)
    assert params["faults.kind"] == ["break", "loss", "delay"]  # stop_agent is the launcher's
    assert params["faults.start_s"] == [1.0, 0.0, 3.0] and params["faults.end_s"] == [2.0, -1.0, -1.0]
    assert params["faults.value"] == [0.0, 0.25, 0.02] and params["seed"] == 7
    assert "participants" not in params
    assert P.simulator_parameters(sc, participants=["recorder", "plotter"])["participants"] == ["recorder", "plotter"]


@pytest.mark.parametrize("name", sorted(S.shipped_scenarios()) + ["tricky"])
def test_every_value_is_ros_typed(name):
    sc = tricky() if name == "tricky" else S.load(S.resolve(name))
    for node, params in P.node_parameters(sc).items():
        for key, value in params.items():
            assert value is not None, (node, key)
            if isinstance(value, list):
                assert value and len({type(v) for v in value}) == 1, (node, key, value)
                element = value[0]
            else:
                element = value
            wanted = bool if key == "use_sim_time" else int if key in INTEGER_NAMES else (float, str)
            assert isinstance(element, wanted) and not (wanted is int and isinstance(element, bool)), (node, key)
            if isinstance(element, float):
                assert all(math.isfinite(v) for v in (value if isinstance(value, list) else [value])), (node, key)


# ---------------------------------------------------------------------------------------------
# Files


def test_parameter_files_round_trip(tmp_path):
    sc = tricky()
    written = P.write_parameter_files(sc, tmp_path)
    assert {n: p.name for n, p in written.items()} == {
        "/agent_0/controller": "agent_0_controller.yaml", "/agent_1/controller": "agent_1_controller.yaml",
        "/agent_2/controller": "agent_2_controller.yaml", "/sim/simulator": "sim_simulator.yaml"}
    for node, path in written.items():
        assert path.parent == tmp_path / "params"
        document = yaml.safe_load(path.read_text())
        assert list(document) == [node] and list(document[node]) == ["ros__parameters"]
        assert flatten(document[node]["ros__parameters"]) == P.node_parameters(sc)[node]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["tricky", "quickstart"])
def test_rcl_reads_every_parameter_with_its_type(tmp_path, name):
    sc = tricky() if name == "tricky" else S.load(S.resolve(name))
    for node_name, path in P.write_parameter_files(sc, tmp_path).items():
        expected = P.node_parameters(sc)[node_name]
        with node_reading(path, node_name, automatically_declare_parameters_from_overrides=True) as node:
            for key, value in expected.items():
                got = node.get_parameter(key)
                assert got.type_ == expected_type(key, value), (node_name, key)
                assert (list(got.value) if isinstance(value, list) else got.value) == value, (node_name, key)
    if name == "tricky":  # a text that rcl would read as a double unless quoted
        assert P.agent_parameters(sc, 1)["offsets_x"][0] == "1e-05"


@pytest.mark.slow
def test_the_simulator_reader_accepts_the_file(tmp_path):
    from hetform_sim.parameters import read_settings, read_world

    sc = tricky()
    path = P.write_parameter_files(sc, tmp_path)["/sim/simulator"]
    with node_reading(path, "/sim/simulator") as node:
        settings = read_settings(node)
        world = read_world(node, settings)
    assert (settings.mode, settings.duration_s, settings.control_rate_hz, settings.participants) == (
        "realtime", 5.0, 50.0, ())
    assert [(a.id, a.vehicle.kind, a.initial_pose, a.actuator_min) for a in world.agents] == [
        (0, "vessel_diagonal", (0.0, 0.0, 0.0), None), (1, "vessel_diagonal", (-2.0, 1.0, 0.0), None),
        (2, "diff_drive", (-2.0, -1.0, 0.0), (-1.0, -2.0))]
    assert [(e.source, e.target, e.weight) for e in world.edges] == [(0, 1, 1.0), (1, 2, 1.0)]
    assert world.edges[0].offset.evaluate(2.0)[0] == pytest.approx((1e-05, 2000.0))
    assert [(f.kind, f.start_s, f.end_s, f.value) for f in world.faults] == [
        ("break", 1.0, 2.0, 0.0), ("loss", 0.0, -1.0, 0.25), ("delay", 3.0, -1.0, 0.02)]
    assert world.seed == 7 and world.leader.type == "vehicle"


@pytest.mark.slow
def test_guidance_and_current_reach_the_nodes(tmp_path):
    from hetform_sim.parameters import read_settings, read_world

    text = TRICKY.replace("record: {enabled: false}", "record: {enabled: false}\ndisturbance: {current_mps2: 0.1}\n"
                          "controller: {guidance: none, los_k_i: 0.2}").replace(
        "neighbors: [{id: 1, offset: [0, -2]}]}",
        "neighbors: [{id: 1, offset: [0, -2]}], disturbance: {current_mps2: 0.3}, controller: {guidance: los}}")
    sc = S.loads(text, source="tricky.yaml")
    one, two = P.agent_parameters(sc, 1), P.agent_parameters(sc, 2)
    assert (one["controller.guidance"], one["controller.los_k_i"]) == ("none", 0.2)
    assert (two["controller.guidance"], two["controller.los_k_i"]) == ("los", 0.2)
    sim = P.simulator_parameters(sc)
    assert (sim["agent_0.current_mps2"], sim["agent_1.current_mps2"], sim["agent_2.current_mps2"]) == (0.1, 0.1, 0.3)
    path = P.write_parameter_files(sc, tmp_path)["/sim/simulator"]
    with node_reading(path, "/sim/simulator") as node:
        world = read_world(node, read_settings(node))
    assert [a.current_mps2 for a in world.agents] == [0.1, 0.1, 0.3]
    assert "agent_1.current_mps2" not in P.simulator_parameters(tricky())
