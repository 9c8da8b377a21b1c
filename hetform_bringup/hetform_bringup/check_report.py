"""What ``hetform check`` reports: the :class:`CheckReport` of a file, and the texts of numbers
and agent sets in its problem lines."""
from __future__ import annotations

from dataclasses import dataclass

from hetform_agent.expression import format_number

from .scenario import Problem, Scenario, describe_ids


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

def agents_text(ids: list[int]) -> str:
    return f"agent {ids[0]}" if len(ids) == 1 else f"agents {describe_ids(ids)}"


def number_text(value: float) -> str:
    """A number for messages: short, exact for simple values."""
    return format_number(value) if abs(value - round(value, 6)) < 1e-12 else f"{value:.6g}"
