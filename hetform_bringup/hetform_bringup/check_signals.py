"""Signals over the run: every expression finite (with the derivatives it needs), disturbances
within their declared bounds (Eq. (2)), and the excitation omegabar of each desired motion."""
from __future__ import annotations

import numpy as np

from hetform_agent.common import LEADER_ID
from hetform_agent.expression import Expression, ExpressionError
from hetform_agent.guidance import acts_on

from .check_report import agents_text, number_text
from .scenario import Problem, Scenario


_DERIVATIVE_NAMES = ("", "first derivative", "second derivative", "third derivative")
MAX_SAMPLES = 100_000
"""Expressions are checked at every control sample, or at this many evenly spaced ones in longer runs."""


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
                                     f" {number_text(bound)}, so Theorem 1's gain conditions do not cover"
                                     " it (Eq. (2))"), []).append(agent_id)
    return [Problem(level, where, f"{message}; affects {agents_text(ids)}" if where.startswith("disturbance.")
                    else message) for (level, where, message), ids in affected.items()]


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
    return [Problem("warning", "agents", f"the desired motion of {agents_text(still)} never turns"
                    " (omegabar = 0 over the run), so a lateral formation error is not corrected:"
                    " z2 needs omega != 0 (Theorem 1, Remark 3) and a persistently exciting omegabar"
                    " (Lemma 3); controller guidance: los corrects it on diagonal vessels and robots"
                    " (docs/guidance.md)")]
