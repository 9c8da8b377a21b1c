"""Scenario keys ``controller:`` and ``noise:`` (global, per agent, leader) and the parameters they become."""
from __future__ import annotations

import pytest

from hetform_agent.controller import CONTROLLER_PRESETS, DEFAULT_PRESET
from hetform_bringup import scenario as S
from hetform_bringup.params import agent_parameters, simulator_parameters
from hetform_bringup.plain_loop import build
from hetform_sim.world_config import NO_NOISE, REALISTIC_NOISE, SensorNoise

BASE = """
vehicles:
  vessel: {kind: vessel_diagonal, parameters: eq29}
  robot: {kind: diff_drive, parameters: eq31}
leader:
  type: vehicle
  vehicle: vessel
  initial_pose: [0.0, 0.0, 0.0]
  path: {type: line, speed_mps: 1.0}
  LEADER
agents:
  - {id: 1, vehicle: vessel, initial_pose: [-2.0, 1.0, 0.0], neighbors: [{id: 0, offset: [-2.0, 1.0]}] AGENT1}
  - {id: 2, vehicle: robot, initial_pose: [-2.0, -1.0, 0.0], neighbors: [{id: 1, offset: [0.0, -2.0]}]}
timing: {duration_s: 5.0}
"""


def loads(top: str = "", leader: str = "", agent1: str = "") -> S.Scenario:
    text = BASE.replace("LEADER", leader).replace("AGENT1", f", {agent1}" if agent1 else "") + top
    return S.loads(text, source="t.yaml", name="t")


def errors_of(**parts: str) -> list[str]:
    with pytest.raises(S.ScenarioError) as info:
        loads(**parts)
    return info.value.lines()


def test_defaults_are_the_default_preset_and_exact_sensors():
    sc = loads()
    assert sc.controller == S.ControllerSpec(DEFAULT_PRESET, ())
    assert all(a.controller.options() == CONTROLLER_PRESETS[DEFAULT_PRESET] for a in sc.agents)
    assert sc.noise == NO_NOISE and all(a.noise == NO_NOISE for a in (sc.leader, *sc.agents))
    assert not any(".noise." in name for name in simulator_parameters(sc))
    assert agent_parameters(sc, 1)["controller.preset"] == DEFAULT_PRESET


def test_agent_keys_merge_over_the_global_section():
    sc = loads("controller: {preset: robust, implicit_periods: 2}\nnoise: {preset: realistic}\n",
               leader="controller: {heading_corrector: false}",
               agent1="controller: {preset: paper}, noise: {velocity_mps: 0.03}")
    leader, one, two = sc.leader, sc.agent(1), sc.agent(2)
    assert leader.controller.options() == {**CONTROLLER_PRESETS["robust"], "implicit_periods": 2.0,
                                           "heading_corrector": False}
    # The agent's preset replaces the global one; the global implicit_periods stays in force.
    assert one.controller.options() == {**CONTROLLER_PRESETS["paper"], "implicit_periods": 2.0}
    assert two.controller.options() == {**CONTROLLER_PRESETS["robust"], "implicit_periods": 2.0}
    assert leader.noise == two.noise == REALISTIC_NOISE
    assert one.noise == SensorNoise(**{**REALISTIC_NOISE.__dict__, "velocity_mps": 0.03})


def test_parameters_carry_the_preset_the_overrides_and_the_noise():
    sc = loads("controller: {accel_lowpass_s: 0.05}\n",
               agent1="controller: {switching: tanh, disturbance_estimate: false}, noise: {preset: realistic}")
    params = agent_parameters(sc, 1)
    assert {k: v for k, v in params.items() if k.startswith("controller.")} == {
        "controller.preset": DEFAULT_PRESET, "controller.switching": "tanh",
        "controller.disturbance_estimate": False, "controller.accel_lowpass_s": 0.05}
    sim = simulator_parameters(sc)
    assert sim["agent_1.noise.velocity_mps"] == 0.01 and sim["agent_1.noise.relative_position_m"] == 0.005
    assert not any(name.startswith(("agent_0.noise", "agent_2.noise")) for name in sim)
    # ... and what the nodes build from them (the plain loop parses them as the nodes do).
    world, setups, _ = build(sc)
    assert [a.noise for a in world.config.agents] == [NO_NOISE, REALISTIC_NOISE, NO_NOISE]
    config = setups[1].config
    assert (config.switching, config.disturbance_estimate, config.accel_lowpass_s) == ("tanh", False, 0.05)
    assert setups[0].config.switching == CONTROLLER_PRESETS[DEFAULT_PRESET]["switching"]


@pytest.mark.parametrize("parts, message", [
    (dict(top="controller: {preset: precice}\n"),
     "controller.preset: unknown value 'precice' (did you mean 'precise'?"),
    (dict(top="controller: {switching: sign}\n"), "controller.switching: unknown value 'sign'"),
    (dict(top="controller: {heading_corrector: 1}\n"), "controller.heading_corrector: must be true or false"),
    (dict(top="controller: {implicit_periods: 0.5}\n"), "controller.implicit_periods: must be at least 1"),
    (dict(top="controller: {accel_lowpass: 0.1}\n"), "controller.accel_lowpass: unknown key 'accel_lowpass' "
                                                      "(did you mean 'accel_lowpass_s'?)"),
    (dict(agent1="noise: {preset: loud}"), "agents[0].noise.preset: unknown value 'loud'"),
    (dict(top="noise: {velocity_mps: -0.01}\n"), "noise.velocity_mps: must not be negative"),
    (dict(leader="noise: {heading: 0.01}"), "leader.noise.heading: unknown key 'heading'"),
])
def test_bad_keys_are_reported_where_they_are(parts, message):
    assert any(message in line for line in errors_of(**parts)), errors_of(**parts)


def test_a_virtual_leader_takes_no_controller_or_noise():
    text = BASE.replace("""  type: vehicle
  vehicle: vessel
  initial_pose: [0.0, 0.0, 0.0]
  path: {type: line, speed_mps: 1.0}
  LEADER""", """  type: virtual
  path: {type: line, speed_mps: 1.0}
  noise: {preset: realistic}""").replace("AGENT1", "")
    with pytest.raises(S.ScenarioError) as info:
        S.loads(text, source="t.yaml")
    assert any("leader.noise: a virtual leader has no plant or controller" in line for line in info.value.lines())
