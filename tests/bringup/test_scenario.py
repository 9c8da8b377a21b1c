"""hetform_bringup.scenario: YAML -> validated frozen dataclasses, and the shipped scenarios."""
from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import pytest

from hetform_agent.expression import Expression
from hetform_agent.vehicles import PARAMETER_SETS
from hetform_bringup import scenario as S
from scenario_texts import MINIMAL

DOCS = Path(__file__).resolve().parents[2] / "docs" / "scenarios.md"



def loads(text: str) -> S.Scenario:
    return S.loads(text, source="t.yaml", name="t")


def errors_of(text: str) -> list[str]:
    with pytest.raises(S.ScenarioError) as info:
        loads(text)
    return info.value.lines()


def value(text: str, t: float) -> float:
    return Expression.parse(text).value(t)


def offset_at(n: S.Neighbor, t: float) -> tuple[float, float]:
    return value(n.offset.x, t), value(n.offset.y, t)


def rotate(p: tuple[float, float], angle: float) -> tuple[float, float]:
    c, s = math.cos(angle), math.sin(angle)
    return c * p[0] - s * p[1], s * p[0] + c * p[1]


def nominal_positions(sc: S.Scenario, leader_xy: tuple[float, float], t: float) -> dict[int, tuple[float, float]]:
    """p_i = sum_j w_ij (p_j + d_ij(t)) along the graph (Eq. (6) with everyone in formation)."""
    p = {0: leader_xy}
    pending = list(sc.agents)
    while pending:
        for a in [a for a in pending if all(n.id in p for n in a.neighbors)]:
            p[a.id] = (sum(n.weight * (p[n.id][0] + offset_at(n, t)[0]) for n in a.neighbors),
                       sum(n.weight * (p[n.id][1] + offset_at(n, t)[1]) for n in a.neighbors))
            pending.remove(a)
    return p


# ---------------------------------------------------------------------------------------------
# Shipped scenarios, exactly as docs/design.md#examples


def test_the_four_shipped_scenarios_load():
    shipped = S.shipped_scenarios()
    assert set(shipped) == {"example1_pentagram", "example2_triangle", "example2_pvtol_leader", "quickstart",
                            "line_abreast"}
    for name, path in shipped.items():
        sc = S.load(path)
        assert sc.name == name and sc.description


def test_example1_vehicles_topology_poses_faults_and_gains():
    sc = S.load(S.resolve("example1_pentagram"))
    assert sc.leader.type == "vehicle" and sc.ids == tuple(range(11))
    sets = {i: sc.vehicle_of(i).parameter_set for i in sc.ids}
    assert sets == {0: "eq29", 1: "eq29", 2: "eq29", 3: "eq29", 4: "eq30", 5: "eq30", 6: "eq30",
                    7: "eq31", 8: "eq31", 9: "eq31", 10: "eq31"}
    assert sc.vehicle_of(4).model.parameters() == PARAMETER_SETS["eq30"][1]
    inputs = {a.id: {n.id: n.weight for n in a.neighbors} for a in sc.agents}
    assert inputs == {1: {0: 1.0}, 2: {0: 1.0}, 3: {0: 1.0}, 4: {0: 1.0}, 5: {0: 1.0}, 6: {1: 0.4, 5: 0.6},
                      7: {1: 1.0}, 8: {2: 1.0}, 9: {3: 0.3, 4: 0.7}, 10: {4: 1.0}}
    poses = {a.id: a.initial_pose for a in sc.agents}
    assert poses[1] == (-0.045, 5.023, 0.0) and poses[6] == (7.314, 7.1, 0.0) and poses[10] == (9.054, -3.967, 0.0)
    assert sc.leader.initial_pose == (0.0, 0.0, 0.0)
    assert [(f.kind, f.source, f.target, f.start_s, f.end_s) for f in sc.faults] == [
        ("link_break", 5, 6, 5.0, None), ("link_break", 4, 9, 5.0, None)]
    for gains in [sc.leader.gains] + [a.gains for a in sc.agents]:
        assert (gains.lambda_, gains.k1, gains.k2, gains.c) == (-1.0, 3.0, 3.0, 3.0)
    assert (sc.bounds.delta_x, sc.bounds.delta_omega) == (0.75, 0.75)
    assert sc.timing.duration_s == 45.0 and sc.timing.control_rate_hz == 100.0
    path = sc.leader.path.build()
    assert path.position(7.0) == pytest.approx((7.0, 0.0)) and path.velocity(3.0) == pytest.approx((1.0, 0.0))
    texts = (sc.disturbance.delta_x, sc.disturbance.delta_omega)
    assert [value(x, 0.3) for x in texts] == pytest.approx(
        [0.25 * math.sin(0.3) + 0.5 * math.sin(6.0), 0.4 * math.sin(0.3) + 0.5 * math.sin(3.0)])
    assert sc.leader.disturbance == sc.disturbance and all(a.disturbance == sc.disturbance for a in sc.agents)


@pytest.mark.parametrize("t", [0.0, 1.3, math.pi, 20.0])
def test_example1_offsets_put_every_follower_on_its_rotating_pentagram_vertex(t):
    sc = S.load(S.resolve("example1_pentagram"))
    inner = {k: (3.0, 90.0 + 72.0 * (k - 1)) for k in range(1, 6)}
    outer_after = {7: 1, 8: 2, 9: 3, 10: 4, 6: 5}
    vertex = {**inner, **{o: (9.434, inner[k][1] + 36.0) for o, k in outer_after.items()}}
    leader = (t, 0.0)
    positions = nominal_positions(sc, leader, t)
    for i, (radius, degrees) in vertex.items():
        rel = rotate((radius * math.cos(math.radians(degrees)), radius * math.sin(math.radians(degrees))), 0.5 * t)
        assert positions[i] == pytest.approx((leader[0] + rel[0], leader[1] + rel[1]), abs=1e-9), i
    # agents 6 and 9 hear two neighbors: each one alone must already place them on the vertex
    for a in (sc.agent(6), sc.agent(9)):
        for n in a.neighbors:
            alone = (positions[n.id][0] + offset_at(n, t)[0], positions[n.id][1] + offset_at(n, t)[1])
            assert alone == pytest.approx(positions[a.id], abs=1e-9)


@pytest.mark.parametrize("name", ["example2_triangle", "example2_pvtol_leader"])
def test_example2_triangle_offsets_path_and_poses(name):
    sc = S.load(S.resolve(name))
    assert [(a.id, sc.vehicle_of(a.id).parameter_set) for a in sc.agents] == [
        (1, "eq31"), (2, "eq31"), (3, "eq29"), (4, "eq30"), (5, "eq30")]
    assert {a.id: {n.id: n.weight for n in a.neighbors} for a in sc.agents} == {
        1: {0: 1.0}, 2: {1: 1.0}, 3: {1: 0.5, 4: 0.5}, 4: {0: 1.0}, 5: {4: 1.0}}
    for t in (0.0, 12.0, 37.5):
        a = t / 12 - 10
        leader = (t, math.sin(t))
        assert sc.leader.path.build().position(t) == pytest.approx(leader)
        p = nominal_positions(sc, leader, t)
        expected = {1: (a, a), 2: (2 * a, 2 * a), 4: (a, -a), 5: (2 * a, -2 * a), 3: (2 * a, 0.0)}
        for i, (dx, dy) in expected.items():
            assert p[i] == pytest.approx((leader[0] + dx, leader[1] + dy), abs=1e-12), (i, t)
    assert sc.agent(2).initial_pose == (-20.607, -21.477, 0.0) and sc.agent(5).initial_pose == (-18.791, 21.838, 0.0)
    assert all((a.gains.k1, a.gains.k2, a.gains.c, a.gains.lambda_) == (5.0, 5.0, 5.0, -1.0) for a in sc.agents)
    assert sc.timing.duration_s == 60.0


def test_example2_variants_differ_only_in_the_leader():
    virtual = S.load(S.resolve("example2_triangle"))
    pvtol = S.load(S.resolve("example2_pvtol_leader"))
    assert virtual.agents == pvtol.agents and virtual.leader.path == pvtol.leader.path
    assert virtual.leader.type == "virtual" and virtual.leader.vehicle is None
    leader = pvtol.vehicle_of(0)
    assert leader.kind == "pvtol" and leader.model.parameters() == {"m": 1.0, "I": 0.1, "eps": 0.2, "g": 9.81}
    assert pvtol.leader.disturbance == pvtol.disturbance and pvtol.leader.gains.k1 == 5.0


def test_quickstart_is_small_short_and_starts_near_its_formation_but_off_its_lateral_lines():
    sc = S.load(S.resolve("quickstart"))
    assert sc.leader.type == "virtual" and sc.leader.path.form == "line"
    assert [sc.vehicle_of(a.id).parameter_set for a in sc.agents] == ["eq29", "eq31"]
    assert all(n.offset.form == "constant" for _, _, n in sc.edges())
    assert sc.timing.duration_s <= 12.0
    slots = nominal_positions(sc, (0.0, 0.0), 0.0)
    for a in sc.agents:
        assert math.dist(a.initial_pose[:2], slots[a.id]) < 1.5
    # Lateral (y) error against each neighbor's start, which only the LOS guidance closes.
    vessel, robot = sc.agents
    assert abs(vessel.initial_pose[1] - 1.5) == pytest.approx(0.5)
    assert abs(robot.initial_pose[1] - (vessel.initial_pose[1] - 3.0)) == pytest.approx(0.6)
    assert all(a.controller.options()["guidance"] == "los" for a in sc.agents)


# ---------------------------------------------------------------------------------------------
# Defaults and forms


def test_actuator_watchdog_keys():
    sc = loads(MINIMAL.replace("timing: {duration_s: 5.0}",
                               "timing: {duration_s: 5.0, command_timeout_s: 0.2, on_command_timeout: hold}"))
    assert (sc.timing.command_timeout_s, sc.timing.on_command_timeout) == (0.2, "hold")
    assert errors_of(MINIMAL.replace("timing: {duration_s: 5.0}",
                                     "timing: {duration_s: 5.0, on_command_timeout: brake}")) == [
        "t.yaml: timing.on_command_timeout: unknown value 'brake' (known: zero, hold)"]


def test_startup_timeout_key():
    sc = loads(MINIMAL.replace("timing: {duration_s: 5.0}", "timing: {duration_s: 5.0, startup_timeout_s: 12}"))
    assert sc.timing.startup_timeout_s == 12.0 and loads(MINIMAL).timing.startup_timeout_s == 60.0
    assert errors_of(MINIMAL.replace("timing: {duration_s: 5.0}", "timing: {duration_s: 5.0, startup_timeout_s: 0}")
                     ) == ["t.yaml: timing.startup_timeout_s: must be positive, got 0"]


def test_resend_key_reaches_the_simulators_settings():
    from hetform_bringup.params import simulator_parameters
    from hetform_sim.parameters import read_settings

    sc = loads(MINIMAL.replace("timing: {duration_s: 5.0}", "timing: {duration_s: 5.0, resend_s: 0.2}"))
    assert sc.timing.resend_s == 0.2 and loads(MINIMAL).timing.resend_s == 0.5
    assert read_settings(simulator_parameters(sc, participants=[])).resend_s == 0.2
    assert errors_of(MINIMAL.replace("timing: {duration_s: 5.0}", "timing: {duration_s: 5.0, resend_s: -1}")
                     ) == ["t.yaml: timing.resend_s: must be positive, got -1"]


def test_lockstep_delivery_defaults_to_best_effort_and_is_checked():
    assert loads(MINIMAL).timing.lockstep_delivery == "best_effort"
    sc = loads(MINIMAL.replace("timing: {duration_s: 5.0}", "timing: {duration_s: 5.0, lockstep_delivery: reliable}"))
    assert sc.timing.lockstep_delivery == "reliable"
    assert errors_of(MINIMAL.replace("timing: {duration_s: 5.0}", "timing: {duration_s: 5.0, lockstep_delivery: acked}")
                     ) == ["t.yaml: timing.lockstep_delivery: unknown value 'acked' (known: best_effort, reliable)"]


def test_defaults():
    sc = loads(MINIMAL)
    assert (sc.timing.control_rate_hz, sc.timing.mode, sc.linear_law) == (100.0, "lockstep", "remark3")
    assert sc.timing.link_timeout_s == pytest.approx(0.03) and sc.timing.max_substep_s == 0.01
    assert (sc.timing.command_timeout_s, sc.timing.on_command_timeout) == (pytest.approx(0.05), "zero")
    g = sc.agents[0].gains
    assert (g.lambda_, g.k1, g.k2, g.c, g.phi) == (-1.0, 3.0, 3.0, 3.0, 0.05)
    assert sc.bounds.omega_max_rad_s == S.DEFAULT_OMEGA_MAX_RAD_S
    assert sc.agents[0].disturbance == S.Disturbance("0", "0", "0")
    assert sc.record == S.Record(True, ()) and sc.faults == () and sc.pattern is None
    assert sc.name == "t" and sc.vehicle("vessel").actuator_min is None


@pytest.mark.parametrize("rate, phi", [(100.0, 0.05), (50.0, 0.10), (1000.0, 0.01), (10.0, 0.5)])
def test_phi_and_link_timeout_are_rate_aware(rate, phi):
    sc = loads(MINIMAL.replace("timing: {duration_s: 5.0}", f"timing: {{duration_s: 5.0, control_rate_hz: {rate}}}"))
    assert sc.agents[0].gains.phi == pytest.approx(phi)
    assert sc.timing.link_timeout_s == pytest.approx(3.0 / rate)


def test_explicit_phi_and_per_agent_overrides_win():
    sc = loads(MINIMAL.replace("neighbors: [{id: 1, offset: [0.0, -2.0]}]}",
                               "neighbors: [{id: 1, offset: [0.0, -2.0]}], gains: {k1: 7, phi: 0.2},"
                               " disturbance: {delta_x: sin(t)}}")
               + "gains: {phi: 0.01, k2: 4}\ndisturbance: {delta_omega: 0.5}\n")
    first, second = sc.agents
    assert (first.gains.phi, first.gains.k1, first.gains.k2) == (0.01, 3.0, 4.0)
    assert (second.gains.phi, second.gains.k1, second.gains.k2) == (0.2, 7.0, 4.0)
    assert second.gain_overrides == {"k1", "phi"} and first.gain_overrides == frozenset()
    assert first.disturbance == S.Disturbance("0", "0", "0.5")
    assert second.disturbance == S.Disturbance("sin(t)", "0", "0.5")


@pytest.mark.parametrize("offset, t, expected", [
    ("[1.5, -2]", 3.0, (1.5, -2.0)),
    ('["t/12 - 10", "10 - t/12"]', 6.0, (-9.5, 9.5)),
    ("{type: constant, value: [0.5, 0.25]}", 9.0, (0.5, 0.25)),
    ("{type: linear, initial: [-10, -10], rate: [0.5, -0.25]}", 4.0, (-8.0, -11.0)),
    ('{type: expression, x: "cos(t)", y: 2}', math.pi, (-1.0, 2.0)),
])
def test_offset_forms(offset, t, expected):
    sc = loads(MINIMAL.replace("{id: 0, offset: [-2.0, 1.0]}", f"{{id: 0, offset: {offset}}}"))
    assert offset_at(sc.agents[0].neighbors[0], t) == pytest.approx(expected)


def test_pattern_offsets_rotate_with_phase_and_explicit_offsets_win():
    text = MINIMAL.replace("neighbors: [{id: 0, offset: [-2.0, 1.0]}]", "neighbors: {0: 1.0}").replace(
        "neighbors: [{id: 1, offset: [0.0, -2.0]}]", "neighbors: [{id: 1, offset: {type: pattern}}, {id: 0, offset: [0, 0]}]")
    sc = loads(text + "pattern:\n  rate_rad_s: 0.5\n  phase_rad: 0.25\n  vertices:\n"
                      "    1: [2.0, 0.0]\n    2: {radius: 2.0, angle_deg: 90}\n")
    t = 1.7
    d10 = offset_at(sc.agents[0].neighbors[0], t)
    assert d10 == pytest.approx(rotate((2.0, 0.0), 0.5 * t + 0.25))
    d21, d20 = (offset_at(n, t) for n in sc.agents[1].neighbors)
    assert d21 == pytest.approx(rotate((-2.0, 2.0), 0.5 * t + 0.25))
    assert d20 == (0.0, 0.0) and sc.agents[1].neighbors[1].offset.form == "constant"
    assert [n.weight for n in sc.agents[1].neighbors] == [0.5, 0.5]  # equal weights by default


def test_neighbor_list_of_ids_gets_equal_weights():
    sc = loads(MINIMAL.replace("neighbors: [{id: 1, offset: [0.0, -2.0]}]", "neighbors: [0, 1]")
               + "pattern: {vertices: {1: [0, 1], 2: [0, -1]}}\n")
    assert [(n.id, n.weight) for n in sc.agents[1].neighbors] == [(0, 0.5), (1, 0.5)]
    assert offset_at(sc.agents[1].neighbors[1], 0.0) == pytest.approx((0.0, -2.0))


@pytest.mark.parametrize("path, t, expected", [
    ("{type: line, speed_mps: 2.0, heading_rad: 1.5707963267948966, start: [1, 1]}", 3.0, (1.0, 7.0)),
    ("{type: sine, amplitude_m: 2.0, frequency_rad_s: 0.5, speed_mps: 3.0}", 2.0, (6.0, 2 * math.sin(1.0))),
    ("{type: circle, radius_m: 5.0, rate_rad_s: 0.2, center: [1, -1]}", 5.0, (1 + 5 * math.cos(1.0), -1 + 5 * math.sin(1.0))),
    ('{type: expression, x: "2*t", y: "t**2"}', 3.0, (6.0, 9.0)),
    ("{type: waypoints, points: [[0, 0], [4, 0], [4, 3]], speed_mps: 1.0}", 4.0, (4.0, 0.0)),
])
def test_path_forms(path, t, expected):
    sc = loads(MINIMAL.replace("path: {type: sine}", f"path: {path}"))
    assert sc.leader.path.build().position(t) == pytest.approx(expected)
    assert sc.leader.path.type == ("waypoints" if "waypoints" in path else "expression")


def test_vehicle_leader_limits_and_faults():
    sc = loads(MINIMAL.replace("  type: virtual\n", "  type: vehicle\n  vehicle: vessel\n  initial_pose: [0, 0, 0]\n"
                               "  gains: {k1: 4}\n").replace(
        "robot: {kind: diff_drive, parameters: eq31}",
        "robot: {kind: diff_drive, parameters: eq31, limits: {actuator_min: [-1, -2], actuator_max: [1, 2]}}")
               + "faults:\n  - {type: link_break, edge: \"0->1\", at_s: 1, until_s: 2}\n"
                 "  - {type: packet_loss, edge: [1, 2], probability: 0.25}\n"
                 "  - {type: delay, edge: \"1 -> 2\", seconds: 0.02, at_s: 3}\n"
                 "  - {type: stop_agent, id: 0, at_s: 4}\n")
    assert sc.leader.gains.k1 == 4.0 and sc.leader.gain_overrides == {"k1"} and sc.node_ids == (0, 1, 2)
    assert (sc.vehicle("robot").actuator_min, sc.vehicle("robot").actuator_max) == ((-1.0, -2.0), (1.0, 2.0))
    assert [(f.kind, f.source, f.target, f.agent, f.start_s, f.end_s, f.value) for f in sc.faults] == [
        ("link_break", 0, 1, None, 1.0, 2.0, 0.0), ("packet_loss", 1, 2, None, 0.0, None, 0.25),
        ("delay", 1, 2, None, 3.0, None, 0.02), ("stop_agent", None, None, 0, 4.0, None, 0.0)]


def test_scenario_is_frozen_and_lookups_raise_for_unknown_names():
    sc = loads(MINIMAL)
    with pytest.raises(dataclasses.FrozenInstanceError):
        sc.name = "other"
    with pytest.raises(KeyError):
        sc.agent(9)
    with pytest.raises(KeyError):
        sc.vehicle("boat")
    assert sc.vehicle_of(0) is None and sc.node_ids == (1, 2)


def test_the_annotated_example_of_the_docs_loads():
    block = re.search(r"```yaml\n(.*?)```", DOCS.read_text(), re.S).group(1)
    sc = S.loads(block, source="scenarios.md")
    assert sc.name == "my_run" and len(sc.agents) == 3 and len(sc.faults) == 4
    assert sc.vehicle("slow_robot").actuator_max == (0.5, 0.5)


# ---------------------------------------------------------------------------------------------
# Problems


def test_every_problem_is_collected_and_rendered_on_one_line():
    text = MINIMAL.replace("vehicle: robot,", "vehicle: vesel,").replace("duration_s: 5.0", "duration_s: -1").replace(
        "kind: vessel_diagonal, parameters: eq29", "kind: vessel_diagonal, parameters: eq29, colour: red")
    lines = errors_of(text)
    assert lines == [
        "t.yaml: timing.duration_s: must be positive, got -1",
        "t.yaml: vehicles.vessel.colour: unknown key 'colour' (known: kind, parameters, limits)",
        "t.yaml: agents[1].vehicle: unknown vehicle 'vesel' (did you mean 'vessel'? known: vessel, robot)",
    ]


def test_problem_rendering_marks_warnings():
    assert S.Problem("error", "a.b", "bad").render("f.yaml") == "f.yaml: a.b: bad"
    assert S.Problem("warning", "a.b", "odd").render("f.yaml") == "f.yaml: a.b: warning: odd"
    assert S.Problem("error", "", "empty").render("f.yaml") == "f.yaml: empty"


def test_yaml_syntax_error_gives_line_and_column():
    lines = errors_of("vehicles:\n  vessel: {kind: x\nleader: 1\n")
    assert len(lines) == 1 and re.fullmatch(r"t\.yaml: line 3, column \d+: invalid YAML: .+", lines[0])


def test_duplicate_keys_are_rejected():
    assert errors_of(MINIMAL + "timing: {duration_s: 9.0}\n") == [
        "t.yaml: line 12, column 1: invalid YAML: found duplicate key 'timing'"]


def test_unsafe_expressions_are_rejected_without_evaluating_them(tmp_path):
    marker = tmp_path / "pwned"
    payload = f"__import__('os').system('touch {marker}')"
    lines = errors_of(MINIMAL + f'disturbance: {{delta_x: "{payload}"}}\n')
    assert marker.exists() is False
    assert len(lines) == 1 and lines[0].startswith("t.yaml: disturbance.delta_x: expression")


def test_yaml_tags_that_build_python_objects_are_rejected():
    lines = errors_of("!!python/object/apply:os.system ['true']\n")
    assert len(lines) == 1 and "invalid YAML" in lines[0]


def test_resolve_names_paths_and_unknowns(tmp_path):
    assert S.resolve("quickstart") == S.shipped_scenarios()["quickstart"]
    assert S.resolve("quickstart.yaml") == S.shipped_scenarios()["quickstart"]
    own = tmp_path / "quickstart.yaml"
    own.write_text(MINIMAL)
    assert S.resolve(own) == own
    with pytest.raises(S.ScenarioError, match="no such file, nor a shipped scenario"):
        S.resolve("nope")


def test_unreadable_file_is_one_problem(tmp_path):
    with pytest.raises(S.ScenarioError) as info:
        S.load(tmp_path / "missing.yaml")
    assert info.value.lines() == ["missing.yaml: cannot read the file: No such file or directory"]
