"""``hetform check``: a scenario against the paper's assumptions and gain conditions.

On top of the schema (:mod:`hetform_bringup.scenario`) this checks
- Assumption 2: a directed spanning tree rooted at the leader (every follower reachable from
  agent 0), no self-loops, no cycles; weights w_ij > 0 summing to 1 (Sec. 2.3);
- Assumption 1 and the conditions of Sec. 5.3 for every vehicle (``Vehicle.check_assumptions``);
- Theorem 1: lambda < 0, c > 0, k2 > Delta_omega, k1 > omega_M Delta_x + c Delta_y (27), and
  Remark 3's k1 > Delta_x for the default law;
- the sampled boundary layer: tanh(./phi) at period h is unstable for h k / phi > 2
  (docs/design.md#boundary-layer);
- every expression finite over the run (offsets with two derivatives, paths with three),
  disturbances within their declared bounds (Eq. (2)), faults that cut agents off;
- excitation: a follower whose desired motion never turns has omegabar = 0, where z2 is not
  controlled (Remark 3) and Lemma 3's persistent excitation fails, so its lateral error stays,
  unless LOS guidance corrects it (``guidance: los`` on a kind it acts on, docs/guidance.md).
Every problem is one line; errors make ``hetform check`` exit 1, warnings do not.

This module is the entry point (:func:`check_file`, :func:`load_checked`, :func:`check_scenario`);
the checks are :mod:`~hetform_bringup.check_graph`, :mod:`~hetform_bringup.check_gains`,
:mod:`~hetform_bringup.check_signals` and :mod:`~hetform_bringup.check_run`, the report
:mod:`~hetform_bringup.check_report`.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

from .check_gains import SAMPLED_LAYER_LIMIT, delta_y_bound, gain_conditions, gain_problems, vehicle_problems
from .check_graph import WEIGHT_TOLERANCE, cycles, graph_problems, reachable
from .check_report import CheckReport
from .check_run import fault_problems, timing_problems
from .check_signals import (
    MAX_SAMPLES, TURN_RATE_FLOOR_RAD_S, excitation_problems, expression_problems, nominal_turn_rates,
)
from .scenario import Problem, Scenario, ScenarioError, load


def check_file(path: str | Path) -> CheckReport:
    """Load and check one scenario file; never raises for a bad scenario.

    :param path: the YAML file.
    :returns: the report (schema problems if it does not load, else schema warnings plus
        :func:`check_scenario`'s problems).
    """
    try:
        scenario = load(path)
    except ScenarioError as err:
        return CheckReport(err.source, err.problems, None)
    return CheckReport(scenario.source, scenario.warnings + tuple(check_scenario(scenario)), scenario)


def load_checked(path: str | Path) -> Scenario:
    """A scenario that passed every check, for ``hetform run``.

    :returns: the scenario with every warning (schema and checks) in ``warnings``.
    :raises ScenarioError: if the file does not load or any check gives an error.
    """
    report = check_file(path)
    if report.errors or report.scenario is None:
        raise ScenarioError(report.source, report.problems)
    return dataclasses.replace(report.scenario, warnings=report.problems)


def check_scenario(scenario: Scenario) -> list[Problem]:
    """Every assumption and condition of the paper that the scenario can be checked against.

    :returns: problems in a stable order: graph, vehicles, gains, expressions, excitation (only
        if there is no error so far: it needs a sound graph and finite expressions), faults, timing.
    """
    problems = (graph_problems(scenario) + vehicle_problems(scenario) + gain_problems(scenario)
                + expression_problems(scenario))
    if not any(p.level == "error" for p in problems):
        problems += excitation_problems(scenario)
    return problems + fault_problems(scenario) + timing_problems(scenario)


__all__ = [
    "MAX_SAMPLES", "SAMPLED_LAYER_LIMIT", "TURN_RATE_FLOOR_RAD_S", "WEIGHT_TOLERANCE", "CheckReport", "check_file",
    "check_scenario", "cycles", "delta_y_bound", "excitation_problems", "expression_problems", "fault_problems",
    "gain_conditions", "gain_problems", "graph_problems", "load_checked", "nominal_turn_rates", "reachable",
    "timing_problems", "vehicle_problems",
]
