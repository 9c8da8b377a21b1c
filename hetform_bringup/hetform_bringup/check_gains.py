"""Vehicles (Assumption 1, Sec. 5.3) and gains (Theorem 1, Remark 3, the sampled boundary layer)."""
from __future__ import annotations

from hetform_agent.common import LEADER_ID

from .check_report import agents_text, number_text
from .scenario import Gains, Problem, Scenario


SAMPLED_LAYER_LIMIT = 2.0
"""h k / phi above this makes the sampled tanh(./phi) layer unstable (docs/design.md#boundary-layer)."""


def vehicle_problems(scenario: Scenario) -> list[Problem]:
    """Findings of ``Vehicle.check_assumptions`` per vehicle definition, unused definitions, and
    a PVTOL vehicle leader (docs/design.md#pvtol-leader)."""
    used = {a.vehicle for a in scenario.agents} | {scenario.leader.vehicle}
    problems: list[Problem] = []
    for spec in scenario.vehicles:
        where = f"vehicles.{spec.name}"
        if spec.name not in used:
            problems.append(Problem("warning", where, "defined but used by no agent"))
            continue
        for finding in spec.model.check_assumptions(omega_radps=scenario.bounds.omega_max_rad_s):
            if finding.level != "ok":
                problems.append(Problem(finding.level, where, finding.message))
    leader = scenario.vehicle_of(LEADER_ID)
    if leader is not None and leader.kind == "pvtol":
        problems.append(Problem(
            "warning", "leader.vehicle", "a PVTOL leader is expected to struggle: its heading ODE (7)"
            " is second order with an unstable equilibrium, so it drifts from its path (started"
            " at theta = 0) or lags it (at -pi/2) (docs/design.md#pvtol-leader)"))
    return problems



def _controlled(scenario: Scenario) -> list[tuple[int, Gains, frozenset[str], str]]:
    """(id, gains, overridden gain keys, where of its entry) of every agent with a controller."""
    entries = [(a.id, a.gains, a.gain_overrides, f"agents[{k}]") for k, a in enumerate(scenario.agents)]
    leader = scenario.leader
    if leader.gains is not None:
        entries.insert(0, (LEADER_ID, leader.gains, leader.gain_overrides, "leader"))
    return entries


def delta_y_bound(scenario: Scenario, agent_id: int) -> float:
    """Delta_y of agent i: the scenario's, or d * Delta_omega for the robot, whose plant turns
    delta_omega into its only sway disturbance d * delta_omega (docs/design.md#robot)."""
    spec = scenario.vehicle_of(agent_id)
    lever = spec.model.nonholonomic_lever if spec is not None else None
    return scenario.bounds.delta_y if lever is None else lever * scenario.bounds.delta_omega


def gain_conditions(scenario: Scenario, agent_id: int, gains: Gains) -> list[tuple[str, str, str]]:
    """The gain conditions agent i violates, as (level, gain key it is about, message).

    Theorem 1: lambda < 0, c > 0, k2 > Delta_omega, k1 > omega_M Delta_x + c Delta_y (27) — an
    error under law (25), a warning under the default Remark 3 law, which needs k1 > Delta_x.
    Sampled layer: h k / phi <= 2 for k = k1, k2.
    """
    b, h = scenario.bounds, scenario.timing.period_s
    found: list[tuple[str, str, str]] = []
    if gains.lambda_ >= 0.0:
        found.append(("error", "lambda", f"lambda = {number_text(gains.lambda_)} must be negative (Eq. (8), Lemma 1)"))
    if gains.c <= 0.0:
        found.append(("error", "c", f"c = {number_text(gains.c)} must be positive (Eq. (22), Theorem 1)"))
    if gains.k2 <= b.delta_omega:
        found.append(("error", "k2", f"k2 = {number_text(gains.k2)} must exceed Delta_omega ="
                      f" {number_text(b.delta_omega)} (Eq. (21), Theorem 1)"))
    delta_y = delta_y_bound(scenario, agent_id)
    needed = b.omega_max_rad_s * b.delta_x + gains.c * delta_y
    if gains.k1 <= needed:
        paper = scenario.linear_law == "paper"
        note = "" if paper else "; only law (25) needs it, linear_law is remark3"
        found.append(("error" if paper else "warning", "k1", f"k1 = {number_text(gains.k1)} must exceed"
                      f" omega_M*Delta_x + c*Delta_y = {number_text(b.omega_max_rad_s)}*{number_text(b.delta_x)}"
                      f" + {number_text(gains.c)}*{number_text(delta_y)} = {number_text(needed)}"
                      f" (Eq. (27), Theorem 1){note}"))
    if scenario.linear_law == "remark3" and gains.k1 <= b.delta_x:
        found.append(("error", "k1", f"k1 = {number_text(gains.k1)} must exceed Delta_x ="
                      f" {number_text(b.delta_x)} (Remark 3)"))
    if gains.phi <= 0.0:
        found.append(("error", "phi", f"phi = {number_text(gains.phi)} must be positive"))
    else:
        for key in ("k1", "k2"):
            k = gains.value(key)
            ratio = h * k / gains.phi
            if ratio > SAMPLED_LAYER_LIMIT:
                found.append(("warning", "phi", f"h*{key}/phi = {number_text(h)}*{number_text(k)}/"
                              f"{number_text(gains.phi)} = {ratio:.3g} > 2: the sampled tanh(./phi) layer is"
                              " unstable; phi >"
                              f" {h * k / SAMPLED_LAYER_LIMIT:.3g} would be stable, e.g. phi: {h * k:.3g}"
                              " (docs/design.md#boundary-layer)"))
    if gains.omega_min < 0.0:
        found.append(("error", "omega_min", f"omega_min = {number_text(gains.omega_min)} must not be negative"))
    return found


def gain_problems(scenario: Scenario) -> list[Problem]:
    """:func:`gain_conditions` for every controlled agent, reported where the gain is set: a
    default gain's problem is one line naming every agent it affects."""
    affected: dict[tuple[str, str, str], list[int]] = {}
    for agent_id, gains, overrides, entry_where in _controlled(scenario):
        for level, key, message in gain_conditions(scenario, agent_id, gains):
            where = f"{entry_where}.gains.{key}" if key in overrides else f"gains.{key}"
            affected.setdefault((level, where, message), []).append(agent_id)
    return [Problem(level, where, message if not where.startswith("gains.")
                    else f"{message}; affects {agents_text(ids)}")
            for (level, where, message), ids in affected.items()]
