"""`hetform run --strict-realtime` end to end: the verdict, the exit code and the recorded timing agree."""
from __future__ import annotations

import pytest

from hetform_bringup.cli import main as hetform
from hetform_bringup.report import load_run, make_report

pytestmark = pytest.mark.timeout(300)


@pytest.mark.slow
@pytest.mark.parametrize("layout", [["--in-process"], []], ids=["in-process", "process-per-node"])
def test_strict_realtime_exit_code_follows_the_printed_verdict_and_the_bag_has_it(tmp_path, domain_id, capfd, layout):
    code = hetform(["run", "quickstart", "--strict-realtime", *layout, "--duration", "1",
                    "--run-dir", str(tmp_path / "run"), "--domain", str(domain_id)])
    captured = capfd.readouterr()
    timing = load_run(tmp_path / "run" / "bag").timing
    assert timing is not None and timing.mode == "realtime" and timing.steps == 100
    assert [(a.on_time + a.late + a.missing) for a in timing.agents] == [100] * len(timing.agents)
    # The summary printed exactly what the bag recorded (/sim/run_stats), verdict included.
    printed = captured.out.splitlines()
    assert all(line in printed for line in timing.lines())
    if timing.kept_up:
        assert code == 0 and "realtime NOT kept" not in captured.out
    else:
        assert code == 5 and "realtime NOT kept" in captured.out
        assert captured.err.splitlines()[-1] == "error: --strict-realtime: the run did not keep real time"
    assert make_report(load_run(tmp_path / "run" / "bag"))["timing"] == timing.as_dict()
