"""Accuracy of the ``precise`` controller preset on the paper's Example 1 at 100 Hz, in-process (plain loop)."""
from __future__ import annotations

import numpy as np

from hetform_bringup.plain_loop import run_scenario
from hetform_bringup.scenario import load, resolve


def test_precise_keeps_example1_below_a_centimetre_from_35_s():
    # design-notes section 7: implicit switching + disturbance estimate + heading corrector; the
    # paper's tanh(./0.05) layer is still at 3 cm here and levels off at 1-2 cm (bench/accuracy.py).
    scenario = load(resolve("example1_pentagram"))
    result = run_scenario(scenario, duration_s=35.5, agent_overrides={"controller.preset": "precise"})
    assert result.diverged is None
    rms = result.rms_position_error()
    assert rms[0] > 1.0
    assert np.all(rms[result.t >= 35.0 - 1e-9] < 0.01)
