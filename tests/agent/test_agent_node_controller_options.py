"""The agent node's controller.* parameters: a preset and per-option overrides (docs/design.md#sampling-safe)."""
from __future__ import annotations

import pytest

from hetform_agent.controller import CONTROLLER_PRESETS, DEFAULT_PRESET
from hetform_agent.agent_parameters import AgentConfigError, build_setup
from hetform_agent.node import AgentNode
from hetform_agent.vehicles import PARAMETER_SETS

EQ29 = PARAMETER_SETS["eq29"][1]
VALUES = {"vehicle.kind": "vessel_diagonal", "neighbors": [1], "weights": [1.0], "offsets_x": ["0"],
          "offsets_y": ["0"], **{f"vehicle.{k}": v for k, v in EQ29.items()}}
OPTIONS = ("switching", "disturbance_estimate", "estimate_lowpass_s", "heading_corrector", "accel_lowpass_s",
           "implicit_periods", "guidance", "los_k_l", "los_c_max", "los_t_max", "los_k_i", "los_e_i", "los_i_max")


def options_of(values: dict) -> dict:
    config = build_setup(2, {**VALUES, **values}).config
    return {name: getattr(config, name) for name in OPTIONS}


def test_unset_the_default_preset_applies():
    assert options_of({}) == CONTROLLER_PRESETS[DEFAULT_PRESET]


@pytest.mark.parametrize("preset", sorted(CONTROLLER_PRESETS))
def test_each_preset_sets_its_options(preset):
    assert options_of({"controller.preset": preset}) == CONTROLLER_PRESETS[preset]


def test_an_option_overrides_the_preset_and_leaves_the_others():
    options = options_of({"controller.preset": "precise", "controller.switching": "tanh",
                          "controller.accel_lowpass_s": 0.05})
    assert options == {**CONTROLLER_PRESETS["precise"], "switching": "tanh", "accel_lowpass_s": 0.05}


def test_guidance_and_its_gains_override_the_preset():
    options = options_of({"controller.preset": "paper", "controller.guidance": "los", "controller.los_k_i": 0.2})
    assert options == {**CONTROLLER_PRESETS["paper"], "guidance": "los", "los_k_i": 0.2}


@pytest.mark.parametrize("values, message", [
    ({"controller.preset": "fast"}, "controller.preset: unknown controller preset 'fast' (known: paper, precise"),
    ({"controller.switching": "sign"}, "controller: switching must be one of tanh, implicit"),
    ({"controller.implicit_periods": 0.5}, "controller: implicit_periods must be >= 1"),
    ({"controller.estimate_lowpass_s": -0.1}, "controller: estimate_lowpass_s must be >= 0"),
    ({"controller.guidance": "pure_pursuit"}, "controller: guidance must be one of none, los, got 'pure_pursuit'"),
    ({"controller.los_k_l": 0.0}, "controller: los_k_l must be > 0, got 0.0"),
    ({"controller.los_i_max": -1.0}, "controller: los_i_max must be >= 0, got -1.0"),
])
def test_bad_options_are_one_line_errors(values, message):
    with pytest.raises(AgentConfigError) as info:
        build_setup(2, {**VALUES, **values})
    assert message in str(info.value)


def test_the_node_declares_the_options_and_rejects_a_misspelt_one(ros_context):
    node = AgentNode(2, parameter_overrides={**VALUES, "controller.preset": "robust",
                                             "controller.heading_corrector": False}, context=ros_context)
    try:
        assert node.get_parameter("controller.preset").value == "robust"
        assert node.setup.config.heading_corrector is False and node.setup.config.accel_lowpass_s == 0.1
    finally:
        node.destroy_node()
    with pytest.raises(AgentConfigError, match=r"unknown parameter\(s\) controller.heading_corector"):
        AgentNode(2, parameter_overrides={**VALUES, "controller.heading_corector": True}, context=ros_context)
