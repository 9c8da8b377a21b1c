"""Assumption 2 (a directed spanning tree rooted at the leader, no self-loops, no cycles) and the
weights of Sec. 2.3 (w_ij > 0 summing to 1)."""
from __future__ import annotations

from collections import defaultdict
from typing import Iterable

from hetform_agent.common import LEADER_ID
from hetform_agent.expression import format_number

from .scenario import Agent, Problem, Scenario


WEIGHT_TOLERANCE = 1e-9
"""|sum_j w_ij - 1| above this is an error."""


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
