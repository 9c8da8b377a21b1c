"""The ROS-free loop is the same maths as the lockstep graph: identical ground truth."""
from __future__ import annotations

import numpy as np

from hetform_bringup.cli import main as hetform
from hetform_bringup.plain_loop import run_scenario
from hetform_bringup.report import load_run
from hetform_bringup.scenario import load, resolve


def test_plain_loop_reproduces_the_in_process_lockstep_run(tmp_path, domain_id, capfd):
    code = hetform(["run", "quickstart", "--in-process", "--duration", "3", "--run-dir", str(tmp_path / "run"),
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
