"""The controller's sampling options in closed loop (docs/design.md#sampling-safe): the heading corrector.

One vessel (Eq. (29)) keeps 2 m behind a virtual leader on a circle of 4 m at 0.5 rad/s, under the
paper's disturbances, with implicit switching and the disturbance estimate. It starts on its slot,
so after 36 s what is left of the start is far below the floor (the slow lateral mode decays like
exp(-omega^2 t), test_closed_loop). Holding pbar'' over a period biases the feasible
heading by O(h) and the floor follows; the corrector's linear interpolation makes it O(h^2).
"""
from __future__ import annotations

import math

import pytest

from closed_loop_support import PAPER_DISTURBANCE, rms, run
from hetform_agent.controller import ControllerConfig, ControllerConfigError, FormationController, controller_preset
from hetform_agent.offsets import Offset
from hetform_agent.paths import circle_path
from hetform_agent.vehicles import make_vehicle
from hetform_sim.world import World
from hetform_sim.world_config import AgentConfig, EdgeConfig, LeaderConfig, WorldConfig

pytestmark = pytest.mark.slow  # closed-loop runs of whole small formations
BEHIND = Offset.constant(-2.0, 0.0)


def _floor(h: float, corrector: bool) -> float:
    """RMS of the true |e| over [36, 48] s at control period h."""
    vessel = make_vehicle("vessel_diagonal", "eq29")
    world = World(WorldConfig((AgentConfig(1, vessel, (2.0, 0.0, 0.5 * math.pi), PAPER_DISTURBANCE),),
                              (EdgeConfig(0, 1, 1.0, BEHIND),), LeaderConfig("virtual", circle_path(4.0, 0.5)),
                              control_period_s=h))
    options = {**controller_preset("precise"), "heading_corrector": corrector}
    config = ControllerConfig({0: (1.0, BEHIND)}, control_period_s=h, link_timeout_s=3 * h, **options)
    trace = run(world, {1: FormationController(vessel, config)}, 48.0)
    return rms(trace.errors[1][round(36.0 / h):])


@pytest.fixture(scope="module")
def floors() -> dict[tuple[float, bool], float]:
    return {(h, corrector): _floor(h, corrector) for h in (0.02, 0.01) for corrector in (False, True)}


def test_without_the_corrector_the_floor_shrinks_like_h(floors):
    assert 1.8 < floors[(0.02, False)] / floors[(0.01, False)] < 2.6


def test_with_the_corrector_the_floor_shrinks_like_h_squared(floors):
    assert 3.3 < floors[(0.02, True)] / floors[(0.01, True)] < 4.8
    assert floors[(0.01, True)] < floors[(0.01, False)] / 10.0


def test_presets_are_fresh_copies_and_unknown_names_are_errors():
    options = controller_preset("precise")
    options["switching"] = "tanh"
    assert controller_preset("precise")["switching"] == "implicit"
    assert ControllerConfig({0: (1.0, BEHIND)}, **controller_preset("paper")) == ControllerConfig({0: (1.0, BEHIND)})
    with pytest.raises(ControllerConfigError, match="unknown controller preset 'fast' .known: paper, precise, robust"):
        controller_preset("fast")


@pytest.mark.parametrize("options, message", [
    ({"switching": "sign"}, "switching must be one of tanh, implicit"),
    ({"implicit_periods": 0.5}, "implicit_periods must be >= 1"),
    ({"accel_lowpass_s": -0.1}, "accel_lowpass_s must be >= 0"),
    ({"estimate_lowpass_s": math.inf}, "estimate_lowpass_s must be a finite number"),
    ({"heading_corrector": 1}, "heading_corrector must be true or false"),
])
def test_bad_sampling_options_are_rejected(options, message):
    with pytest.raises(ControllerConfigError, match=message):
        ControllerConfig({0: (1.0, BEHIND)}, **options)
