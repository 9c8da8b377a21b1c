"""The typed reads under the scenario's section parsers: each bad value is one problem, and reading goes on."""
from __future__ import annotations

import pytest

from hetform_bringup.scenario_reader import Reader, describe_ids, key_at, shown


def test_every_problem_is_kept_and_a_failed_read_returns_none():
    reader = Reader()
    assert reader.number("x", "a.b") is None
    assert reader.integer(1.5, "a.c") is None
    assert reader.vector([1.0, "y"], "a.d", 2) is None
    assert reader.vector([1, 2.5], "a.e", 2) == (1.0, 2.5)
    assert [(p.where, p.message) for p in reader.problems] == [
        ("a.b", "must be a number, got 'x'"),
        ("a.c", "must be an integer, got 1.5"),
        ("a.d[1]", "must be a number, got 'y'"),
    ]


@pytest.mark.parametrize("kwargs, value, message", [
    ({"positive": True}, 0, "must be positive, got 0"),
    ({"nonnegative": True}, -0.5, "must not be negative, got -0.5"),
    ({}, float("inf"), "must be finite, got inf"),
    ({}, True, "must be a number, got true"),
])
def test_number_bounds(kwargs, value, message):
    reader = Reader()
    assert reader.number(value, "k", **kwargs) is None
    assert [p.message for p in reader.problems] == [message]


def test_a_misspelt_key_is_suggested_once_not_also_reported_missing():
    reader = Reader()
    assert reader.mapping({"duraton_s": 1.0}, "timing", required=("duration_s",)) == {"duraton_s": 1.0}
    assert [(p.where, p.message) for p in reader.problems] == [
        ("timing.duraton_s", "unknown key 'duraton_s' (did you mean 'duration_s'?)")]


def test_strings_with_choices_and_expressions():
    reader = Reader()
    assert reader.string("lockstep", "mode", ("lockstep", "realtime")) == "lockstep"
    assert reader.string("lokstep", "mode", ("lockstep", "realtime")) is None
    assert reader.expression(2, "x") == "2"
    assert reader.expression(" sin(t) ", "y") == "sin(t)"
    assert reader.expression("import(t)", "z") is None
    assert [p.where for p in reader.problems] == ["mode", "z"]
    assert "did you mean 'lockstep'?" in reader.problems[0].message


def test_texts_of_paths_values_and_id_sets():
    assert key_at("", "agents") == "agents" and key_at("leader", "path") == "leader.path"
    assert shown(None) == "nothing" and shown({}) == "a mapping" and shown([1]) == "a list"
    assert shown("x" * 50) == repr("x" * 50)[:37] + "..."
    assert describe_ids([5, 0, 1, 2, 7, 3, 4]) == "0-5, 7"
    assert describe_ids([3]) == "3"
