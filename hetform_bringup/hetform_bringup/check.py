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
"""
from __future__ import annotations

import dataclasses
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from hetform_agent.common import LEADER_ID
from hetform_agent.expression import Expression, ExpressionError, format_number
from hetform_agent.guidance import acts_on

from .scenario import (
    Agent,
    Gains,
    Problem,
    Scenario,
    ScenarioError,
    describe_ids,
    load,
)

WEIGHT_TOLERANCE = 1e-9
"""|sum_j w_ij - 1| above this is an error."""
SAMPLED_LAYER_LIMIT = 2.0
"""h k / phi above this makes the sampled tanh(./phi) layer unstable (docs/design.md#boundary-layer)."""
_DERIVATIVE_NAMES = ("", "first derivative", "second derivative", "third derivative")
MAX_SAMPLES = 100_000
"""Expressions are checked at every control sample, or at this many evenly spaced ones in longer runs."""


@dataclass(frozen=True)
class CheckReport:
    """Everything ``hetform check`` found in one file; ``scenario`` is None if it did not load."""

    source: str
    problems: tuple[Problem, ...]
    scenario: Scenario | None

    @property
    def errors(self) -> tuple[Problem, ...]:
        """Problems of level 'error'."""
        return tuple(p for p in self.problems if p.level == "error")

    @property
    def warnings(self) -> tuple[Problem, ...]:
        """Problems of level 'warning'."""
        return tuple(p for p in self.problems if p.level == "warning")

    def lines(self) -> list[str]:
        """One line per problem."""
        return [p.render(self.source) for p in self.problems]

    def summary(self) -> str:
        """Closing line, e.g. ``quickstart.yaml: ok`` or ``x.yaml: 2 errors, 1 warning``."""
        counts = [_count(len(self.errors), "error"), _count(len(self.warnings), "warning")]
        found = ", ".join(c for c in counts if c)
        if not self.errors:
            return f"{self.source}: ok" + (f" ({found})" if found else "")
        return f"{self.source}: {found}"


def _count(n: int, noun: str) -> str:
    return "" if n == 0 else f"{n} {noun}" + ("" if n == 1 else "s")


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


# ---------------------------------------------------------------------------------------------
# Assumption 2 and the weights of Sec. 2.3


def _agent_where(scenario: Scenario, agent_id: int) -> str:
    """``agents[k]`` of a follower, ``leader`` for agent 0."""
    if agent_id == LEADER_ID:
        return "leader"
    index = next(k for k, a in enumerate(scenario.agents) if a.id == agent_id)
    return f"agents[{index}]"


def reachable(scenario: Scenario, broken: Iterable[tuple[int, int]] = ()) -> set[int]:
    """Agents reachable from the leader along edges j -> i (information flow), minus ``broken``.

    :param broken: edges (source, target) to leave out.
    """
    cut = set(broken)
    outputs: dict[int, list[int]] = defaultdict(list)
    for source, target, _ in scenario.edges():
        if (source, target) not in cut:
            outputs[source].append(target)
    seen, stack = {LEADER_ID}, [LEADER_ID]
    while stack:
        for target in outputs[stack.pop()]:
            if target not in seen:
                seen.add(target)
                stack.append(target)
    return seen


def cycles(scenario: Scenario) -> list[list[int]]:
    """One directed cycle j1 -> j2 -> ... -> j1 per strongly connected group of followers.

    Self-loops are left to :func:`graph_problems`; each cycle starts at its smallest id.
    """
    inputs = {a.id: [n.id for n in a.neighbors if n.id != a.id] for a in scenario.agents}
    outputs: dict[int, list[int]] = defaultdict(list)
    for target, sources in inputs.items():
        for source in sources:
            outputs[source].append(target)
    found: list[list[int]] = []
    covered: set[int] = set()
    for start in sorted(inputs):
        if start in covered:
            continue
        path = _path_back(start, outputs)
        if path is not None:
            found.append(path)
            covered.update(path)
    return found


def _path_back(start: int, outputs: dict[int, list[int]]) -> list[int] | None:
    """Shortest directed path start -> ... -> start (breadth first), or None."""
    parents: dict[int, int] = {}
    frontier = [start]
    while frontier:
        following = []
        for node in frontier:
            for nxt in outputs.get(node, ()):
                if nxt == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(parents[path[-1]])
                    return path[::-1]
                if nxt not in parents:
                    parents[nxt] = node
                    following.append(nxt)
        frontier = following
    return None


def graph_problems(scenario: Scenario) -> list[Problem]:
    """Assumption 2 (spanning tree rooted at the leader, no self-loops or cycles) and the weights."""
    problems: list[Problem] = []
    for k, agent in enumerate(scenario.agents):
        where = f"agents[{k}].neighbors"
        if not agent.neighbors:
            problems.append(Problem("error", where, f"agent {agent.id} has no neighbors: it is not"
                                    " reachable from the leader (Assumption 2)"))
            continue
        if any(n.id == agent.id for n in agent.neighbors):
            problems.append(Problem("error", where, f"agent {agent.id} listens to itself"
                                    " (no self-loops, Assumption 2)"))
        problems.extend(_weight_problems(agent, where))
    in_cycles: set[int] = set()
    for cycle in cycles(scenario):
        in_cycles.update(cycle)
        loop = " -> ".join(str(i) for i in cycle + cycle[:1])
        problems.append(Problem("error", f"{_agent_where(scenario, cycle[0])}.neighbors",
                                f"information flows in a cycle {loop} (no loops, Assumption 2)"))
    seen = reachable(scenario)
    for k, agent in enumerate(scenario.agents):
        if agent.id not in seen and agent.neighbors and agent.id not in in_cycles:
            problems.append(Problem("error", f"agents[{k}].neighbors",
                                    f"agent {agent.id} is not reachable from the leader: no directed"
                                    f" path 0 -> {agent.id} (Assumption 2)"))
    return problems


def _weight_problems(agent: Agent, where: str) -> list[Problem]:
    """w_ij > 0 and sum_j w_ij = 1 (Sec. 2.3)."""
    problems = [Problem("error", where, f"w_{agent.id},{n.id} = {format_number(n.weight)} must be"
                        " positive (Sec. 2.3)") for n in agent.neighbors if n.weight <= 0.0]
    total = sum(n.weight for n in agent.neighbors)
    if abs(total - 1.0) > WEIGHT_TOLERANCE:
        problems.append(Problem("error", where, f"weights of agent {agent.id} sum to {total:.6g},"
                                " not 1 (Sec. 2.3)"))
    return problems


# ---------------------------------------------------------------------------------------------
# Vehicles: Assumption 1 and Sec. 5.3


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


# ---------------------------------------------------------------------------------------------
# Gains: Theorem 1, Remark 3 and the sampled boundary layer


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
        found.append(("error", "lambda", f"lambda = {_num(gains.lambda_)} must be negative (Eq. (8), Lemma 1)"))
    if gains.c <= 0.0:
        found.append(("error", "c", f"c = {_num(gains.c)} must be positive (Eq. (22), Theorem 1)"))
    if gains.k2 <= b.delta_omega:
        found.append(("error", "k2", f"k2 = {_num(gains.k2)} must exceed Delta_omega ="
                      f" {_num(b.delta_omega)} (Eq. (21), Theorem 1)"))
    delta_y = delta_y_bound(scenario, agent_id)
    needed = b.omega_max_rad_s * b.delta_x + gains.c * delta_y
    if gains.k1 <= needed:
        paper = scenario.linear_law == "paper"
        note = "" if paper else "; only law (25) needs it, linear_law is remark3"
        found.append(("error" if paper else "warning", "k1", f"k1 = {_num(gains.k1)} must exceed"
                      f" omega_M*Delta_x + c*Delta_y = {_num(b.omega_max_rad_s)}*{_num(b.delta_x)}"
                      f" + {_num(gains.c)}*{_num(delta_y)} = {_num(needed)} (Eq. (27), Theorem 1){note}"))
    if scenario.linear_law == "remark3" and gains.k1 <= b.delta_x:
        found.append(("error", "k1", f"k1 = {_num(gains.k1)} must exceed Delta_x = {_num(b.delta_x)} (Remark 3)"))
    if gains.phi <= 0.0:
        found.append(("error", "phi", f"phi = {_num(gains.phi)} must be positive"))
    else:
        for key in ("k1", "k2"):
            k = gains.value(key)
            ratio = h * k / gains.phi
            if ratio > SAMPLED_LAYER_LIMIT:
                found.append(("warning", "phi", f"h*{key}/phi = {_num(h)}*{_num(k)}/{_num(gains.phi)} ="
                              f" {ratio:.3g} > 2: the sampled tanh(./phi) layer is unstable; phi >"
                              f" {h * k / SAMPLED_LAYER_LIMIT:.3g} would be stable, e.g. phi: {h * k:.3g}"
                              " (docs/design.md#boundary-layer)"))
    if gains.omega_min < 0.0:
        found.append(("error", "omega_min", f"omega_min = {_num(gains.omega_min)} must not be negative"))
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
                    else f"{message}; affects {_agents_text(ids)}")
            for (level, where, message), ids in affected.items()]


def _agents_text(ids: list[int]) -> str:
    return f"agent {ids[0]}" if len(ids) == 1 else f"agents {describe_ids(ids)}"


def _num(value: float) -> str:
    """A number for messages: short, exact for simple values."""
    return format_number(value) if abs(value - round(value, 6)) < 1e-12 else f"{value:.6g}"


# ---------------------------------------------------------------------------------------------
# Expressions over the run, disturbance bounds


def _times(scenario: Scenario) -> np.ndarray:
    """The control sample times of the run, t = 0, h, ..., duration (at most MAX_SAMPLES of them)."""
    steps = max(1, int(round(scenario.timing.duration_s * scenario.timing.control_rate_hz)))
    return np.linspace(0.0, steps * scenario.timing.period_s, min(steps, MAX_SAMPLES - 1) + 1)


def _not_finite(text: str, times: np.ndarray, orders: int) -> str | None:
    """Why ``text`` or one of its first ``orders`` derivatives is not finite on ``times``, or None."""
    expression = Expression.parse(text)
    for order in range(orders + 1):
        values = np.broadcast_to(expression.value(times), times.shape)
        bad = ~np.isfinite(values)
        if bad.any():
            what = f"its {_DERIVATIVE_NAMES[order]}" if order else "it"
            return f"'{text}': {what} is not finite at t = {times[bad.argmax()]:.6g} s"
        if order < orders:
            try:
                expression = expression.derivative()
            except ExpressionError as err:
                return f"'{text}': its {_DERIVATIVE_NAMES[order + 1]} cannot be formed ({err})"
    return None


def expression_problems(scenario: Scenario) -> list[Problem]:
    """Offsets (with d' and d''), the leader's path (up to the jerk) and disturbances must be
    finite at every control sample; disturbances must stay within their declared bounds."""
    times = _times(scenario)
    problems: list[Problem] = []
    for k, agent in enumerate(scenario.agents):
        for n in agent.neighbors:
            for axis, text in (("x", n.offset.x), ("y", n.offset.y)):
                reason = _not_finite(text, times, 2)
                if reason:
                    problems.append(Problem("error", f"agents[{k}].neighbors", f"offset d_ij of edge"
                                            f" {n.id}->{agent.id}, {axis}: {reason}"))
    if scenario.leader.path.type == "expression":
        for axis, text in (("x", scenario.leader.path.x), ("y", scenario.leader.path.y)):
            reason = _not_finite(text, times, 3)
            if reason:
                problems.append(Problem("error", f"leader.path.{axis}", reason))
    problems.extend(_disturbance_problems(scenario, times))
    return problems


def _disturbed(scenario: Scenario) -> list[tuple[int, str, tuple[str, str, str]]]:
    """(id, where of its entry, disturbance texts) of every vehicle with a plant."""
    entries = [(a.id, f"agents[{k}]", a.disturbance.texts) for k, a in enumerate(scenario.agents)]
    if scenario.leader.disturbance is not None:
        entries.insert(0, (LEADER_ID, "leader", scenario.leader.disturbance.texts))
    return entries


def _disturbance_problems(scenario: Scenario, times: np.ndarray) -> list[Problem]:
    keys = ("delta_x", "delta_y", "delta_omega")
    bounds = (scenario.bounds.delta_x, scenario.bounds.delta_y, scenario.bounds.delta_omega)
    defaults = scenario.disturbance.texts
    peaks: dict[str, float | str] = {}
    affected: dict[tuple[str, str, str], list[int]] = {}
    for agent_id, entry_where, texts in _disturbed(scenario):
        lever = scenario.vehicle_of(agent_id).model.nonholonomic_lever  # type: ignore[union-attr]
        for key, text, bound, default in zip(keys, texts, bounds, defaults):
            where = f"disturbance.{key}" if text == default else f"{entry_where}.disturbance.{key}"
            if text not in peaks:
                reason = _not_finite(text, times, 0)
                peaks[text] = reason if reason else float(np.max(np.abs(np.broadcast_to(
                    Expression.parse(text).value(times), times.shape))))
            peak = peaks[text]
            if isinstance(peak, str):
                affected.setdefault(("error", where, peak), []).append(agent_id)
            elif key == "delta_y" and lever is not None:
                if peak > 0.0:
                    affected.setdefault(("warning", where, "ignored by the robot's plant: its sway"
                                         " disturbance is d*delta_omega (docs/design.md#robot)"),
                                        []).append(agent_id)
            elif peak > bound * (1.0 + 1e-9):
                affected.setdefault(("warning", where, f"|{key}| reaches {peak:.4g} > bounds.{key} ="
                                     f" {_num(bound)}, so Theorem 1's gain conditions do not cover"
                                     " it (Eq. (2))"), []).append(agent_id)
    return [Problem(level, where, f"{message}; affects {_agents_text(ids)}" if where.startswith("disturbance.")
                    else message) for (level, where, message), ids in affected.items()]


# ---------------------------------------------------------------------------------------------
# Excitation: omegabar of the desired motion


TURN_RATE_FLOOR_RAD_S = 1e-6
"""A nominal |omegabar| below this over the whole run counts as 'never turns'."""


def _path_rates(scenario: Scenario, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and acceleration of the leader's path at ``times``, each of shape (2, n)."""
    path = scenario.leader.path
    if path.type == "expression":
        axes = [Expression.parse(path.x), Expression.parse(path.y)]
        first = [a.derivative() for a in axes]
        second = [d.derivative() for d in first]
        return (np.array([np.broadcast_to(d.value(times), times.shape) for d in first]),
                np.array([np.broadcast_to(d.value(times), times.shape) for d in second]))
    built = path.build()
    return (np.array([built.velocity(float(t)) for t in times]).T,
            np.array([built.acceleration(float(t)) for t in times]).T)


def nominal_turn_rates(scenario: Scenario, times: np.ndarray) -> dict[int, np.ndarray]:
    """omegabar of each follower's desired motion, Eq. (6), with every agent exactly in formation.

    Along the graph (leader first) pbar_i' = sum_j w_ij (p_j' + d_ij') and likewise for pbar_i'';
    omegabar = (x' y'' - y' x'') / |p'|^2, taken as 0 where the desired speed is below 1 mm/s.
    The graph must be acyclic (Assumption 2).

    :returns: follower id -> omegabar at ``times`` [rad/s].
    """
    rates = {LEADER_ID: _path_rates(scenario, times)}
    pending = list(scenario.agents)
    while pending:
        ready = [a for a in pending if all(n.id in rates for n in a.neighbors)]
        if not ready:
            raise ValueError("the graph has a cycle")
        for agent in ready:
            velocity, acceleration = np.zeros((2, times.size)), np.zeros((2, times.size))
            for n in agent.neighbors:
                for axis, text in enumerate((n.offset.x, n.offset.y)):
                    first = Expression.parse(text).derivative()
                    velocity[axis] += n.weight * (rates[n.id][0][axis] + first.value(times))
                    acceleration[axis] += n.weight * (rates[n.id][1][axis] + first.derivative().value(times))
            rates[agent.id] = (velocity, acceleration)
            pending.remove(agent)
    turn: dict[int, np.ndarray] = {}
    for agent in scenario.agents:
        (vx, vy), (ax, ay) = rates[agent.id]
        speed2 = vx * vx + vy * vy
        turn[agent.id] = np.where(speed2 > 1e-6, (vx * ay - vy * ax) / np.maximum(speed2, 1e-6), 0.0)
    return turn


def excitation_problems(scenario: Scenario) -> list[Problem]:
    """Followers whose desired motion never turns (a straight path with constant or linear offsets)
    and whose controller has no LOS guidance that acts on their kind."""
    guided = {a.id for a in scenario.agents if a.controller.options()["guidance"] == "los"
              and acts_on(scenario.vehicle(a.vehicle).model)}
    still = [i for i, omega in nominal_turn_rates(scenario, _times(scenario)).items()
             if float(np.max(np.abs(omega))) < TURN_RATE_FLOOR_RAD_S and i not in guided]
    if not still:
        return []
    return [Problem("warning", "agents", f"the desired motion of {_agents_text(still)} never turns"
                    " (omegabar = 0 over the run), so a lateral formation error is not corrected:"
                    " z2 needs omega != 0 (Theorem 1, Remark 3) and a persistently exciting omegabar"
                    " (Lemma 3); controller guidance: los corrects it on diagonal vessels and robots"
                    " (docs/guidance.md)")]


# ---------------------------------------------------------------------------------------------
# Faults and timing


def fault_problems(scenario: Scenario) -> list[Problem]:
    """Faults after the end of the run, faults without effect, delays beyond the link timeout,
    and link breaks that cut followers off from the leader."""
    duration = scenario.timing.duration_s
    problems: list[Problem] = []
    for fault in scenario.faults:
        if fault.start_s >= duration:
            problems.append(Problem("warning", fault.where, f"starts at {_num(fault.start_s)} s, after"
                                    f" the run ends (duration_s = {_num(duration)})"))
        if fault.kind in ("packet_loss", "delay") and fault.value == 0.0:
            problems.append(Problem("warning", fault.where, f"a {fault.kind} of 0 has no effect"))
    breaks = [f for f in scenario.faults if f.kind == "link_break" and f.start_s < duration]
    reported: set[int] = set()
    connected = reachable(scenario)
    for t in sorted({f.start_s for f in breaks}):
        broken = [(f.source, f.target) for f in breaks if f.start_s <= t and (f.end_s is None or t < f.end_s)]
        seen = reachable(scenario, broken)  # type: ignore[arg-type]
        for agent in scenario.agents:
            if agent.id not in seen and agent.id not in reported and agent.id in connected:
                reported.add(agent.id)
                problems.append(Problem("warning", "faults", f"from t = {_num(t)} s agent {agent.id} is"
                                        " cut off from the leader by link breaks and will hold"))
    return problems


def timing_problems(scenario: Scenario) -> list[Problem]:
    """Timing options that contradict the control period."""
    timing = scenario.timing
    problems: list[Problem] = []
    if timing.duration_s < timing.period_s:
        problems.append(Problem("error", "timing.duration_s", f"{_num(timing.duration_s)} s is shorter"
                                f" than one control period ({_num(timing.period_s)} s)"))
    if timing.link_timeout_s < timing.period_s:
        problems.append(Problem("warning", "timing.link_timeout_s", f"{_num(timing.link_timeout_s)} s is"
                                f" shorter than one control period ({_num(timing.period_s)} s): neighbors"
                                " will be dropped between samples"))
    if timing.max_substep_s > timing.period_s:
        problems.append(Problem("warning", "timing.max_substep_s", f"{_num(timing.max_substep_s)} s is"
                                " longer than the control period: the plant takes one RK4 step per period"))
    return problems
