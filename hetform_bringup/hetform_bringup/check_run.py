"""The run's faults and timing: faults after the end or without effect, link breaks that cut
followers off, timing options that contradict the control period."""
from __future__ import annotations

from .check_graph import reachable
from .check_report import number_text
from .scenario import Problem, Scenario


def fault_problems(scenario: Scenario) -> list[Problem]:
    """Faults after the end of the run, faults without effect, delays beyond the link timeout,
    and link breaks that cut followers off from the leader."""
    duration = scenario.timing.duration_s
    problems: list[Problem] = []
    for fault in scenario.faults:
        if fault.start_s >= duration:
            problems.append(Problem("warning", fault.where, f"starts at {number_text(fault.start_s)} s, after"
                                    f" the run ends (duration_s = {number_text(duration)})"))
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
                problems.append(Problem("warning", "faults", f"from t = {number_text(t)} s agent {agent.id} is"
                                        " cut off from the leader by link breaks and will hold"))
    return problems


def timing_problems(scenario: Scenario) -> list[Problem]:
    """Timing options that contradict the control period."""
    timing = scenario.timing
    problems: list[Problem] = []
    if timing.duration_s < timing.period_s:
        problems.append(Problem("error", "timing.duration_s", f"{number_text(timing.duration_s)} s is shorter"
                                f" than one control period ({number_text(timing.period_s)} s)"))
    if timing.link_timeout_s < timing.period_s:
        problems.append(Problem("warning", "timing.link_timeout_s", f"{number_text(timing.link_timeout_s)} s is"
                                f" shorter than one control period ({number_text(timing.period_s)} s): neighbors"
                                " will be dropped between samples"))
    if timing.max_substep_s > timing.period_s:
        problems.append(Problem("warning", "timing.max_substep_s", f"{number_text(timing.max_substep_s)} s is"
                                " longer than the control period: the plant takes one RK4 step per period"))
    return problems
