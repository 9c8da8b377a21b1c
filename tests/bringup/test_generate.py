"""Generated ring formations (hetform_bringup.generate) are valid scenarios of the promised shape."""
from __future__ import annotations

import pytest

from hetform_bringup.check import check_scenario
from hetform_bringup.cli import main
from hetform_bringup.generate import ring_counts, ring_formation, tree_depth
from hetform_bringup.scenario import loads


def test_ring_counts_share_the_followers_by_radius():
    assert [ring_counts(n) for n in (3, 5, 10, 20, 40)] == [
        [1, 1, 1], [2, 1, 2], [2, 3, 5], [3, 7, 10], [4, 8, 12, 16]]
    with pytest.raises(ValueError, match="a generated formation needs at least 3 followers, got 2"):
        ring_counts(2)


@pytest.mark.parametrize("n", [3, 5, 10, 20, 40])
def test_generated_formations_pass_the_scenario_checker(n):
    scenario = loads(ring_formation(n))
    assert [p.render("gen") for p in check_scenario(scenario) if p.level == "error"] == []
    assert sorted(a.id for a in scenario.agents) == list(range(1, n + 1))
    neighbors = {a.id: [nb.id for nb in a.neighbors] for a in scenario.agents}
    assert all(len(js) == 1 for js in neighbors.values()), "one parent each: a spanning tree"
    assert tree_depth(neighbors) == len(ring_counts(n)) >= 3
    kinds = {scenario.vehicle(a.vehicle).kind for a in scenario.agents}
    assert kinds == {"vessel_diagonal", "diff_drive"}
    assert scenario.pattern.rate_rad_s == 0.5


def test_tree_depth():
    assert tree_depth({1: [0], 2: [1], 3: [1, 2], 4: [0]}) == 3
    assert tree_depth({}) == 0


def test_hetform_generate_writes_a_file(tmp_path, capsys):
    out = tmp_path / "rings.yaml"
    assert main(["generate", "7", "--out", str(out), "--duration", "12"]) == 0
    assert capsys.readouterr().out == f"wrote {out}\n"
    scenario = loads(out.read_text())
    assert (scenario.name, len(scenario.agents), scenario.timing.duration_s) == ("rings_7", 7, 12.0)
    assert main(["generate", "1"]) == 1
    assert capsys.readouterr().err == "error: a generated formation needs at least 3 followers, got 1\n"


@pytest.mark.parametrize("argv, message", [
    (["-5"], "a generated formation needs at least 3 followers, got -5"),
    (["10", "--duration", "-5"], "the duration (--duration) must be a positive number of seconds, got -5.0"),
    (["10", "--duration", "nan"], "the duration (--duration) must be a positive number of seconds, got nan"),
    (["10", "--rate", "inf"], "the rotation rate (--rate) must be a finite number of rad/s, got inf"),
])
def test_an_impossible_argument_is_one_line_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "rings.yaml"
    assert main(["generate", *argv, "--out", str(out)]) == 1
    assert capsys.readouterr().err == f"error: {message}\n"
    assert not out.exists()


def test_a_bad_ring_spacing_is_refused():
    with pytest.raises(ValueError, match="the ring spacing must be a positive number of metres, got 0.0"):
        ring_formation(5, spacing_m=0.0)
