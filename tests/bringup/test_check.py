"""hetform_bringup.check and the ``hetform`` CLI: shipped scenarios pass, the malformed corpus fails
with the expected one-line message, and each condition of the paper is checked as derived by hand."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hetform_bringup import __version__, cli
from hetform_bringup import check as C
from hetform_bringup import scenario as S
from scenario_texts import MINIMAL

HERE = Path(__file__).resolve().parent
CORPUS = sorted((HERE / "malformed").glob("*.yaml"))
REPO = HERE.parents[1]



def expected_messages(path: Path) -> list[str]:
    """The ``# expect:`` lines at the top of a corpus file."""
    lines = path.read_text().splitlines()
    return [line.split("# expect: ", 1)[1] for line in lines if line.startswith("# expect: ")]


def problems(text: str) -> list[str]:
    """check_scenario's problems of a valid scenario, rendered."""
    sc = S.loads(text, source="t.yaml")
    return [p.render("t.yaml") for p in C.check_scenario(sc)]


# ---------------------------------------------------------------------------------------------
# Shipped scenarios and the malformed corpus


SHIPPED_WARNINGS = {
    "quickstart": [],
    "line_abreast": ["disturbance.delta_omega: warning: |delta_omega| reaches 0.8951 > bounds.delta_omega = 0.75"],
    "example1_pentagram": ["disturbance.delta_omega: warning: |delta_omega| reaches 0.8951 > bounds.delta_omega = 0.75"],
    "example2_triangle": ["disturbance.delta_omega: warning: |delta_omega| reaches 0.8951 > bounds.delta_omega = 0.75"],
    "example2_pvtol_leader": ["leader.vehicle: warning: a PVTOL leader is expected to struggle",
                              "disturbance.delta_omega: warning: |delta_omega| reaches 0.8951"],
}


@pytest.mark.parametrize("name", sorted(SHIPPED_WARNINGS))
def test_shipped_scenarios_pass_with_only_their_known_warnings(name):
    report = C.check_file(S.shipped_scenarios()[name])
    assert report.errors == ()
    lines = report.lines()
    assert len(lines) == len(SHIPPED_WARNINGS[name])
    for line, start in zip(lines, SHIPPED_WARNINGS[name]):
        assert line.startswith(f"{name}.yaml: {start}")
    count = f" ({len(lines)} warning{'s' if len(lines) > 1 else ''})" if lines else ""
    assert report.summary() == f"{name}.yaml: ok{count}"


def test_the_corpus_has_at_least_25_files_each_with_an_expectation():
    assert len(CORPUS) >= 25
    assert all(expected_messages(path) for path in CORPUS)


@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_malformed_scenario_fails_with_its_expected_message(path, capsys):
    report = C.check_file(path)
    assert report.errors
    for expected in expected_messages(path):
        assert any(line.startswith(f"{path.name}: {expected}") for line in report.lines()), report.lines()
    assert cli.main(["check", str(path)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[:-1] == report.lines() and out[-1] == report.summary()


@pytest.mark.slow
def test_cli_never_prints_a_traceback_for_the_corpus():
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(str(REPO / p) for p in
                                                      ("hetform_agent", "hetform_sim", "hetform_bringup"))}
    done = subprocess.run([sys.executable, "-m", "hetform_bringup.cli", "check", *map(str, CORPUS)],
                          capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 1
    assert done.stderr == "" and "Traceback" not in done.stdout
    for path in CORPUS:
        assert f"{path.name}: {expected_messages(path)[0]}" in done.stdout


# ---------------------------------------------------------------------------------------------
# Assumption 2 and weights


GRAPH = """
vehicles: {v: {kind: vessel_diagonal, parameters: eq29}}
leader: {type: virtual, path: {type: sine}}
agents:
  - {id: 1, vehicle: v, initial_pose: [0, 0, 0], neighbors: [{id: 0, offset: [0, 1]}]}
  - {id: 2, vehicle: v, initial_pose: [0, 0, 0], neighbors: [{id: 4, offset: [0, 1]}]}
  - {id: 3, vehicle: v, initial_pose: [0, 0, 0], neighbors: [{id: 2, offset: [0, 1]}]}
  - {id: 4, vehicle: v, initial_pose: [0, 0, 0], neighbors: [{id: 3, offset: [0, 1]}]}
  - {id: 5, vehicle: v, initial_pose: [0, 0, 0], neighbors: [{id: 4, offset: [0, 1]}]}
timing: {duration_s: 1.0}
"""


def test_cycles_and_reachability_by_hand():
    sc = S.loads(GRAPH)
    assert C.cycles(sc) == [[2, 3, 4]]  # 3 hears 2, 4 hears 3, 2 hears 4: information 2 -> 3 -> 4 -> 2
    assert C.reachable(sc) == {0, 1}
    lines = problems(GRAPH)
    assert "t.yaml: agents[1].neighbors: information flows in a cycle 2 -> 3 -> 4 -> 2 (no loops, Assumption 2)" in lines
    # members of the cycle are reported once, agent 5 downstream of it as unreachable
    assert [line for line in lines if "not reachable" in line] == [
        "t.yaml: agents[4].neighbors: agent 5 is not reachable from the leader: no directed path 0 -> 5 (Assumption 2)"]


def test_reachable_without_broken_edges():
    sc = S.loads(MINIMAL)
    assert C.reachable(sc) == {0, 1, 2}
    assert C.reachable(sc, broken=[(1, 2)]) == {0, 1}
    assert C.reachable(sc, broken=[(0, 1)]) == {0}


def test_weights_within_tolerance_pass_and_slightly_off_fail():
    two = MINIMAL.replace("neighbors: [{id: 1, offset: [0.0, -2.0]}]",
                          "neighbors: [{id: 0, weight: W0, offset: [-2, -1]}, {id: 1, weight: 0.7, offset: [0.0, -2.0]}]")
    assert not [line for line in problems(two.replace("W0", "0.3")) if "sum to" in line]  # 0.3 + 0.7 in floats
    assert "t.yaml: agents[1].neighbors: weights of agent 2 sum to 1.001, not 1 (Sec. 2.3)" in problems(
        two.replace("W0", "0.301"))


# ---------------------------------------------------------------------------------------------
# Gains: Theorem 1, Remark 3, the sampled layer


BOUNDED = MINIMAL + "bounds: {delta_x: 0.75, delta_omega: 0.75}\n"


def test_k1_condition_uses_d_delta_omega_for_the_robot():
    # omega_M Delta_x + c Delta_y: vessel 2*0.75 + 3*0 = 1.5; robot 2*0.75 + 3*(0.08*0.75) = 1.68
    lines = problems(BOUNDED + "gains: {k1: 1.6}\n")
    k1 = [line for line in lines if "k1" in line]
    assert k1 == ["t.yaml: gains.k1: warning: k1 = 1.6 must exceed omega_M*Delta_x + c*Delta_y = 2*0.75 + 3*0.06"
                  " = 1.68 (Eq. (27), Theorem 1); only law (25) needs it, linear_law is remark3; affects agent 2"]
    sc = S.loads(BOUNDED, source="t.yaml")
    assert C.delta_y_bound(sc, 2) == pytest.approx(0.06) and C.delta_y_bound(sc, 1) == 0.0


def test_k1_condition_is_an_error_under_the_paper_law_and_remark3_needs_k1_above_delta_x():
    lines = problems(BOUNDED + "linear_law: paper\ngains: {k1: 1.6}\n")
    assert [line.split(": ")[1] for line in lines if "k1 = 1.6" in line] == ["gains.k1"]
    assert all("warning" not in line for line in lines if "k1 = 1.6" in line)
    lines = problems(BOUNDED + "gains: {k1: 0.7}\n")
    assert "t.yaml: gains.k1: k1 = 0.7 must exceed Delta_x = 0.75 (Remark 3); affects agents 1-2" in lines


def test_gain_problems_are_reported_where_the_gain_is_set():
    text = BOUNDED.replace("neighbors: [{id: 1, offset: [0.0, -2.0]}]}",
                           "neighbors: [{id: 1, offset: [0.0, -2.0]}], gains: {k2: 0.5, c: -1}}")
    lines = problems(text)
    assert "t.yaml: agents[1].gains.k2: k2 = 0.5 must exceed Delta_omega = 0.75 (Eq. (21), Theorem 1)" in lines
    assert "t.yaml: agents[1].gains.c: c = -1 must be positive (Eq. (22), Theorem 1)" in lines
    assert not [line for line in lines if "agents[0]" in line or line.startswith("t.yaml: gains.")]


def test_sampled_boundary_layer_warns_and_suggests_a_stable_phi():
    lines = problems(MINIMAL + "gains: {phi: 0.01}\n")
    # h k / phi = 0.01 * 3 / 0.01 = 3 > 2, stable for phi > h k / 2 = 0.015
    assert lines.count("t.yaml: gains.phi: warning: h*k1/phi = 0.01*3/0.01 = 3 > 2: the sampled tanh(./phi) layer"
                       " is unstable; phi > 0.015 would be stable, e.g. phi: 0.03 (docs/design.md#boundary-layer);"
                       " affects agents 1-2") == 1
    assert len([line for line in lines if "h*k2/phi" in line]) == 1


@pytest.mark.parametrize("rate, k, warned", [(100.0, 3.0, False), (50.0, 5.0, False), (100.0, 9.9, False),
                                             (100.0, 10.5, True), (1000.0, 3.0, False)])
def test_default_phi_is_stable_for_the_paper_gains(rate, k, warned):
    text = MINIMAL.replace("timing: {duration_s: 5.0}", f"timing: {{duration_s: 5.0, control_rate_hz: {rate}}}")
    lines = problems(text + f"gains: {{k1: {k}, k2: {k}, c: 3}}\n")
    assert any("sampled tanh" in line for line in lines) is warned


def test_gain_conditions_for_a_vehicle_leader():
    text = BOUNDED.replace("  type: virtual\n", "  type: vehicle\n  vehicle: vessel\n  initial_pose: [0, 0, 0]\n"
                           "  gains: {lambda: 0.5}\n")
    assert "t.yaml: leader.gains.lambda: lambda = 0.5 must be negative (Eq. (8), Lemma 1)" in problems(text)


# ---------------------------------------------------------------------------------------------
# Vehicles, expressions, excitation, faults, timing


def test_vehicle_findings_unused_definitions_and_a_pvtol_leader():
    text = MINIMAL.replace("robot: {kind: diff_drive, parameters: eq31}",
                           "robot: {kind: diff_drive, parameters: eq31}\n  ship: {kind: vessel_coupled, parameters: cybership2}"
                           "\n  spare: {kind: pvtol, parameters: pvtol_example2}").replace("vehicle: vessel,", "vehicle: ship,")
    lines = problems(text)
    assert "t.yaml: vehicles.spare: warning: defined but used by no agent" in lines
    assert "t.yaml: vehicles.vessel: warning: defined but used by no agent" in lines
    ship = [line for line in lines if line.startswith("t.yaml: vehicles.ship: warning: ")]
    assert ship and any("Eq. (3)" in line for line in ship) and any("Eq. (4)" in line for line in ship)
    pvtol = text.replace("  type: virtual\n", "  type: vehicle\n  vehicle: spare\n  initial_pose: [0, 0, 0]\n")
    assert any(line.startswith("t.yaml: leader.vehicle: warning: a PVTOL leader is expected to struggle")
               for line in problems(pvtol))


def test_disturbance_bounds_and_the_robot_delta_y():
    lines = problems(MINIMAL + "bounds: {delta_x: 1.0}\ndisturbance: {delta_x: 2*sin(t), delta_y: 0.1}\n")
    assert ("t.yaml: disturbance.delta_x: warning: |delta_x| reaches 2 > bounds.delta_x = 1, so Theorem 1's gain"
            " conditions do not cover it (Eq. (2)); affects agents 1-2") in lines
    assert "t.yaml: disturbance.delta_y: warning: |delta_y| reaches 0.1 > bounds.delta_y = 0, so Theorem 1's gain" \
           " conditions do not cover it (Eq. (2)); affects agent 1" in lines
    assert ("t.yaml: disturbance.delta_y: warning: ignored by the robot's plant: its sway disturbance is"
            " d*delta_omega (docs/design.md#robot); affects agent 2") in lines


def test_path_expressions_need_three_finite_derivatives():
    lines = problems(MINIMAL.replace("path: {type: sine}", "path: {type: expression, x: t, y: 'abs(t - 1)**1.5'}"))
    assert lines == ["t.yaml: leader.path.y: 'abs(t - 1)**1.5': its second derivative is not finite at t = 1 s"]


@pytest.mark.parametrize("path, offset, still", [
    ("{type: line, speed_mps: 1}", "[-2.0, 1.0]", True),
    ("{type: line, speed_mps: 1}", "{type: linear, initial: [-2, 1], rate: [0.1, 0.2]}", True),
    ("{type: line, speed_mps: 1}", '["2*cos(0.5*t)", "2*sin(0.5*t)"]', False),
    ("{type: circle, radius_m: 10, rate_rad_s: 0.1}", "[-2.0, 1.0]", False),
])
def test_followers_whose_desired_motion_never_turns_are_warned(path, offset, still):
    text = MINIMAL.replace("path: {type: sine}", f"path: {path}").replace("offset: [-2.0, 1.0]", f"offset: {offset}")
    warned = [line for line in problems(text + "controller: {guidance: none}\n") if "never turns" in line]
    assert bool(warned) is still
    if still:
        assert warned[0].startswith("t.yaml: agents: warning: the desired motion of agents 1-2 never turns")
        assert warned[0].endswith("controller guidance: los corrects it on diagonal vessels and robots"
                                  " (docs/guidance.md)")


def test_los_guidance_lifts_the_straight_line_warning_where_it_acts():
    line = MINIMAL.replace("path: {type: sine}", "path: {type: line, speed_mps: 1}")
    assert not [line for line in problems(line + "controller: {guidance: los}\n") if "never turns" in line]
    # On a coupled vessel LOS does not act (second-order ODE (7)): still warned, for that agent only.
    coupled = line.replace("vessel: {kind: vessel_diagonal, parameters: eq29}",
                           "vessel: {kind: vessel_coupled, parameters: cybership2}")
    warned = [line for line in problems(coupled + "controller: {guidance: los}\n") if "never turns" in line]
    assert len(warned) == 1 and warned[0].startswith("t.yaml: agents: warning: the desired motion of agent 1 never")


def test_nominal_turn_rate_on_a_circle_equals_its_rate():
    sc = S.loads(MINIMAL.replace("path: {type: sine}", "path: {type: circle, radius_m: 10, rate_rad_s: 0.1}"))
    times = np.linspace(0.0, 5.0, 11)
    rates = C.nominal_turn_rates(sc, times)
    assert set(rates) == {1, 2}
    for omega in rates.values():
        assert omega == pytest.approx(np.full(times.shape, 0.1))


def test_link_breaks_that_cut_followers_off_and_faults_without_effect():
    lines = problems(MINIMAL + "faults:\n"
                     "  - {type: link_break, edge: \"0->1\", at_s: 3.0}\n"
                     "  - {type: packet_loss, edge: [1, 2], probability: 0}\n"
                     "  - {type: delay, edge: [1, 2], seconds: 0.05}\n"
                     "  - {type: stop_agent, id: 2, at_s: 7.0}\n")
    assert [line for line in lines if "cut off" in line] == [
        "t.yaml: faults: warning: from t = 3 s agent 1 is cut off from the leader by link breaks and will hold",
        "t.yaml: faults: warning: from t = 3 s agent 2 is cut off from the leader by link breaks and will hold"]
    assert "t.yaml: faults[1]: warning: a packet_loss of 0 has no effect" in lines
    # A delay longer than link_timeout_s is no break: silence is timed from arrival (docs/faults.md).
    assert not any("faults[2]" in line for line in lines)
    assert "t.yaml: faults[3]: warning: starts at 7 s, after the run ends (duration_s = 5)" in lines


def test_a_break_that_leaves_another_path_warns_nobody():
    sc = S.load(S.resolve("example1_pentagram"))
    assert C.fault_problems(sc) == []


def test_timing_problems():
    text = MINIMAL.replace("timing: {duration_s: 5.0}",
                           "timing: {duration_s: 0.005, link_timeout_s: 0.005, max_substep_s: 0.02}")
    lines = problems(text)
    assert "t.yaml: timing.duration_s: 0.005 s is shorter than one control period (0.01 s)" in lines
    assert any(line.startswith("t.yaml: timing.link_timeout_s: warning: 0.005 s is shorter") for line in lines)
    assert any(line.startswith("t.yaml: timing.max_substep_s: warning: 0.02 s is longer") for line in lines)


# ---------------------------------------------------------------------------------------------
# Reports, load_checked and the CLI


def test_load_checked_raises_on_check_errors_and_keeps_warnings(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(MINIMAL + "gains: {lambda: 2}\n")
    with pytest.raises(S.ScenarioError) as info:
        C.load_checked(bad)
    assert info.value.lines() == ["bad.yaml: gains.lambda: lambda = 2 must be negative (Eq. (8), Lemma 1); affects agents 1-2"]
    sc = C.load_checked(S.resolve("line_abreast"))
    assert [p.level for p in sc.warnings] == ["warning"]


def test_report_summaries():
    ok = C.CheckReport("a.yaml", (), None)
    mixed = C.CheckReport("b.yaml", (S.Problem("error", "x", "m"), S.Problem("error", "y", "m"),
                                     S.Problem("warning", "z", "m")), None)
    assert ok.summary() == "a.yaml: ok"
    assert mixed.summary() == "b.yaml: 2 errors, 1 warning"


def test_cli_version_list_and_check_exit_codes(capsys):
    with pytest.raises(SystemExit) as done:
        cli.main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"hetform {__version__}"
    assert cli.main(["list", "-q"]) == 0
    assert capsys.readouterr().out.split() == sorted(S.shipped_scenarios())
    assert cli.main(["list"]) == 0
    assert "Paper Example 1" in capsys.readouterr().out
    assert cli.main(["check", "quickstart", "example1_pentagram"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "quickstart.yaml: ok" in out and "example1_pentagram.yaml: ok (1 warning)" in out
    assert cli.main(["check", "quickstart", "no_such_scenario"]) == 1
    assert capsys.readouterr().out.splitlines()[-1].startswith("no_such_scenario: no such file, nor a shipped scenario")


def test_cli_without_a_command_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as done:
        cli.main([])
    assert done.value.code == 2 and "COMMAND" in capsys.readouterr().err


def test_cli_has_one_subparser_per_command():
    parser = cli.build_parser()
    commands = next(a for a in parser._actions if a.dest == "command")
    assert {"check", "list"} <= set(commands.choices)
    assert len(cli.COMMANDS) == len(commands.choices)
