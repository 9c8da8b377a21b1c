"""Typed reads of a scenario document: each checks one YAML value and records a problem if it is bad.

:class:`Reader` collects every :class:`~hetform_bringup.scenario_model.Problem` (not just the
first); a read that fails returns None (or a fallback), so the caller carries on and finds the
next problem. The section parsers (:mod:`hetform_bringup.scenario_sections`) build on it.
"""
from __future__ import annotations

import difflib
import math
from typing import Iterable


from hetform_agent.common import is_number
from hetform_agent.expression import Expression, ExpressionError, format_number

from .scenario_model import Problem

def key_at(where: str, key: object) -> str:
    """Path of a mapping child, ``where.key``."""
    return f"{where}.{key}" if where else str(key)


def item_at(where: str, index: int) -> str:
    """Path of a list element, ``where[index]``."""
    return f"{where}[{index}]"


def shown(value: object) -> str:
    """A short rendering of a YAML value for messages."""
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def is_id(value: object) -> bool:
    """True for an int that is not a bool (YAML gives both)."""
    return isinstance(value, int) and not isinstance(value, bool)



def describe_ids(ids: Iterable[int]) -> str:
    """Compact text of a set of ids, e.g. ``'0-5, 7'``."""
    ordered = sorted(set(ids))
    runs: list[str] = []
    start = prev = None
    for i in ordered + [None]:
        if start is not None and i is not None and i == prev + 1:
            prev = i
            continue
        if start is not None:
            runs.append(str(start) if start == prev else f"{start}-{prev}")
        start = prev = i
    return ", ".join(runs)


class Reader:
    """Typed reads of YAML values; every problem found is kept in ``problems``."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def error(self, where: str, message: str) -> None:
        self.problems.append(Problem("error", where, message))

    def mapping(self, value: object, where: str, required: Iterable[str] = (),
                optional: Iterable[str] = ()) -> dict | None:
        """``value`` if it is a mapping; unknown keys and missing required ones are reported
        (a missing key already suggested for a misspelt one is not reported twice)."""
        if not isinstance(value, dict):
            self.error(where, f"must be a mapping, got {shown(value)}")
            return None
        required = tuple(required)
        known = required + tuple(optional)
        suggested = set()
        for key in value:
            if key not in known:
                message, hint = unknown_key(key, known)
                suggested.add(hint)
                self.error(key_at(where, key) if isinstance(key, str) else where, message)
        for key in required:
            if key not in value and key not in suggested:
                self.error(key_at(where, key), "missing (required)")
        return value

    def number(self, value: object, where: str, *, positive: bool = False,
               nonnegative: bool = False) -> float | None:
        if not is_number(value):
            self.error(where, f"must be a number, got {shown(value)}")
            return None
        number = float(value)
        if not math.isfinite(number):
            self.error(where, f"must be finite, got {shown(value)}")
        elif positive and number <= 0.0:
            self.error(where, f"must be positive, got {format_number(number)}")
        elif nonnegative and number < 0.0:
            self.error(where, f"must not be negative, got {format_number(number)}")
        else:
            return number
        return None

    def optional_number(self, m: dict, key: str, where: str, default: float, **kwargs: bool) -> float:
        if key not in m:
            return default
        number = self.number(m[key], key_at(where, key), **kwargs)
        return default if number is None else number

    def integer(self, value: object, where: str, minimum: int | None = None) -> int | None:
        if not is_id(value):
            self.error(where, f"must be an integer, got {shown(value)}")
            return None
        if minimum is not None and value < minimum:
            self.error(where, f"must be at least {minimum}, got {value}")
            return None
        return value

    def string(self, value: object, where: str, choices: tuple[str, ...] | None = None) -> str | None:
        if not isinstance(value, str):
            self.error(where, f"must be a string, got {shown(value)}")
            return None
        if choices is not None and value not in choices:
            hint = difflib.get_close_matches(value, choices, n=1)
            guess = f"did you mean '{hint[0]}'? " if hint else ""
            self.error(where, f"unknown value '{value}' ({guess}known: {', '.join(choices)})")
            return None
        return value

    def vector(self, value: object, where: str, size: int) -> tuple[float, ...] | None:
        if not isinstance(value, list) or len(value) != size:
            self.error(where, f"must be a list of {size} numbers, got {shown(value)}")
            return None
        numbers = [self.number(v, item_at(where, k)) for k, v in enumerate(value)]
        return None if any(n is None for n in numbers) else tuple(numbers)  # type: ignore[arg-type]

    def expression(self, value: object, where: str) -> str | None:
        """An expression text in t (a number becomes its text)."""
        if is_number(value):
            try:
                return format_number(value)  # type: ignore[arg-type]
            except ExpressionError as err:
                self.error(where, str(err))
                return None
        if not isinstance(value, str):
            self.error(where, f"must be a number or an expression in t, got {shown(value)}")
            return None
        try:
            Expression.parse(value)
        except ExpressionError as err:
            self.error(where, str(err))
            return None
        return value.strip()


def unknown_key(key: object, known: tuple[str, ...]) -> tuple[str, str | None]:
    """Message for a key the schema does not know, and the known key it probably meant."""
    if not isinstance(key, str):
        return f"unexpected key {shown(key)} (known: {', '.join(known)})", None
    hint = difflib.get_close_matches(key, known, n=1)
    if hint:
        return f"unknown key '{key}' (did you mean '{hint[0]}'?)", hint[0]
    return f"unknown key '{key}' (known: {', '.join(known)})", None
