"""Scenario files: YAML -> validated, frozen dataclasses.

A scenario is one run of the formation problem of Sec. 2.4: the vehicles (model (1) kinds and
their parameters), the leader and its path, the followers with their neighbors N_i, weights
w_ij and offsets d_ij(t) of Eq. (5), the gains of Theorem 1 / Remark 3, the disturbances of
model (1), link faults, timing and recording. ``docs/scenarios.md`` is the annotated reference.

This module loads the file and is the entry point: :func:`load`, :func:`loads`, :func:`resolve`
and the model's types (re-exported from :mod:`hetform_bringup.scenario_model`). The schema
check (structure, types, names and ids, and that every expression parses with
``hetform_agent.expression``'s whitelisted names only) is :mod:`hetform_bringup.scenario_sections`,
built on the typed reads of :mod:`hetform_bringup.scenario_reader`. Whether the scenario satisfies
the paper's assumptions and gain conditions is :mod:`hetform_bringup.check`'s business.
Every problem found is collected (not just the first) as a :class:`Problem`; any error raises
:class:`ScenarioError` carrying them all.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

import yaml

from hetform_agent.common import DEFAULT_AGENT_TIMEOUT_S, DEFAULT_CONTROL_RATE_HZ, default_phi

from .scenario_model import (
    Agent, Bounds, CURRENT_KEY, ControllerSpec, DEFAULT_GAINS, DEFAULT_MAX_SUBSTEP_S,
    DEFAULT_OMEGA_MAX_RAD_S, DISTURBANCE_KEYS, Disturbance, FAULT_TYPES, Fault, GAIN_KEYS,
    Gains, LOS_KEYS, Leader, Level, NOISE_KEYS, Neighbor, OffsetSpec, PATH_TYPES, PathSpec, Pattern, Pose, Problem,
    Record, STOP_AGENT, Scenario, ScenarioError, Simulation, Timing, VehicleSpec,
)
from .scenario_reader import describe_ids
from .scenario_sections import SectionParser

SCENARIO_SUFFIXES = (".yaml", ".yml")


class _StrictLoader(yaml.SafeLoader):
    """yaml.SafeLoader that rejects a key given twice in one mapping (safe_load keeps the last)."""

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict:
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)
            seen: set = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                except TypeError:
                    continue  # unhashable: the base constructor reports it
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark,
                        f"found duplicate key {key!r}", key_node.start_mark)
                seen.add(key)
        return super().construct_mapping(node, deep)


def shipped_scenarios() -> dict[str, Path]:
    """The scenarios shipped in ``hetform_bringup/scenarios``, by name."""
    folder = resources.files("hetform_bringup") / "scenarios"
    return {Path(str(f)).stem: Path(str(f)) for f in sorted(folder.iterdir(), key=lambda f: f.name)
            if f.name.endswith(SCENARIO_SUFFIXES)}


def resolve(name_or_path: str | Path) -> Path:
    """A scenario file: an existing path, or the name of a shipped scenario.

    :raises ScenarioError: if it is neither.
    """
    path = Path(name_or_path)
    if path.exists():
        return path
    shipped = shipped_scenarios()
    stem = path.stem if path.suffix in SCENARIO_SUFFIXES and path.parent == Path(".") else str(path)
    if stem in shipped:
        return shipped[stem]
    raise ScenarioError(str(name_or_path), [Problem(
        "error", "", f"no such file, nor a shipped scenario (shipped: {', '.join(shipped)})")])


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    :param path: a YAML file.
    :returns: the scenario, with any schema warnings in ``warnings``.
    :raises ScenarioError: if the file cannot be read, is not YAML, or has schema errors.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        raise ScenarioError(path.name, [Problem("error", "", f"cannot read the file: {reason}")]) from None
    return loads(text, source=path.name, name=path.stem)


def loads(text: str, source: str = "<scenario>", name: str = "scenario") -> Scenario:
    """Validate a scenario given as YAML text.

    :param text: the YAML document.
    :param source: file name used in problem lines.
    :param name: scenario name if the document gives none.
    :returns: the scenario.
    :raises ScenarioError: on a YAML syntax error (with line and column) or schema errors.
    """
    try:
        document = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        message = f"invalid YAML: {err.problem or err.context}"
        raise ScenarioError(source, [Problem("error", where, message)]) from None
    except yaml.YAMLError as err:
        raise ScenarioError(source, [Problem("error", "", f"invalid YAML: {err}")]) from None
    parser = SectionParser()
    scenario = parser.scenario(document, source, name)
    if scenario is None or any(p.level == "error" for p in parser.problems):
        raise ScenarioError(source, parser.problems)
    return scenario


__all__ = [
    "Agent", "Bounds", "CURRENT_KEY", "ControllerSpec", "DEFAULT_AGENT_TIMEOUT_S", "DEFAULT_CONTROL_RATE_HZ",
    "DEFAULT_GAINS", "DEFAULT_MAX_SUBSTEP_S", "DEFAULT_OMEGA_MAX_RAD_S", "DISTURBANCE_KEYS", "Disturbance",
    "FAULT_TYPES", "Fault", "GAIN_KEYS", "Gains", "LOS_KEYS", "Leader", "Level", "NOISE_KEYS", "Neighbor",
    "OffsetSpec", "PATH_TYPES", "PathSpec", "Pattern", "Pose", "Problem", "Record", "SCENARIO_SUFFIXES",
    "STOP_AGENT", "Scenario", "ScenarioError", "Simulation", "Timing", "VehicleSpec", "default_phi", "describe_ids",
    "load", "loads", "resolve", "shipped_scenarios",
]
