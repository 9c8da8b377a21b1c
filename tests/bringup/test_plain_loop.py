"""The ROS-free loop is the same maths as the lockstep graph: identical ground truth."""
from __future__ import annotations

import numpy as np
import pytest

from hetform_bringup.cli import main as hetform
from hetform_bringup.plain_loop import run_scenario
from hetform_bringup.report import load_run
from hetform_bringup.scenario import load, resolve

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("delivery", ["best_effort", "reliable"])
def test_plain_loop_reproduces_the_in_process_lockstep_run(tmp_path, domain_id, capfd, delivery):
    """With either lockstep delivery (docs/design.md#qos): the lockstep protocol, not DDS, makes a step complete."""
    scenario_file = tmp_path / "quickstart.yaml"
    scenario_file.write_text(resolve("quickstart").read_text().replace(
        "mode: lockstep}", f"mode: lockstep, lockstep_delivery: {delivery}}}"))
    assert load(scenario_file).timing.lockstep_delivery == delivery
    code = hetform(["run", str(scenario_file), "--in-process", "--duration", "3", "--run-dir", str(tmp_path / "run"),
                    "--domain", str(domain_id), "--topics", "/sim/ground_truth"])
    assert code == 0, capfd.readouterr().out
    recorded = load_run(tmp_path / "run" / "bag")
    scenario = load(resolve("quickstart"))
    assert all(a.controller.options()["guidance"] == "los" for a in scenario.agents)  # the comparison covers LOS
    plain = run_scenario(scenario, duration_s=3.0)
    assert plain.diverged is None and plain.t.shape == recorded.t.shape
    np.testing.assert_allclose(plain.t, recorded.t, rtol=0, atol=1e-12)  # stamps travel as integer ns
    # The nodes get t from integer-nanosecond stamps, the loop from k*h: the last bits differ.
    np.testing.assert_allclose(plain.formation_error, recorded.error, rtol=0, atol=1e-9)
    np.testing.assert_allclose(plain.pose[:, :, 0], recorded.x, rtol=0, atol=1e-9)
    assert plain.rms_position_error()[0] > 0.1  # not a trivial run


def test_a_stopped_agent_is_silent_in_the_plain_loop_too():
    from hetform_bringup.scenario import loads

    text = resolve("example2_triangle").read_text() + "\nfaults:\n  - {type: stop_agent, id: 4, at_s: 1.0}\n"
    plain = run_scenario(loads(text), duration_s=2.0)
    t = plain.t[:-1]
    # Agent 4's last sample is from 1.00 (measured before it stopped): held 3 periods, then dropped.
    assert np.all(plain.modes[5][:-1][t > 1.035] == 3) and np.all(plain.modes[5][:-1][t < 1.0] != 3)  # HOLD
    assert np.all(plain.modes[3][:-1][t > 1.035] == 2) and np.all(plain.modes[3][:-1][t < 1.0] != 2)  # DEGRADED
