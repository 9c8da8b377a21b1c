"""Texts of the expression grammar: the error, the number format, and builders of texts that parse back.

Every text here is accepted by :meth:`hetform_agent.expression.Expression.parse`; the tree
prints its numbers with :func:`format_number` so that a derivative's text re-parses too.
"""
from __future__ import annotations

import math


class ExpressionError(ValueError):
    """A text that is not a valid expression in t, or an evaluation outside its domain."""


def format_number(value: float) -> str:
    """Shortest text of a finite float that parses back to the same float.

    :param value: a finite number.
    :returns: e.g. ``"2"``, ``"-0.5"``, ``"1e-05"``.
    :raises ExpressionError: if ``value`` is nan or infinite.
    """
    value = float(value)
    if not math.isfinite(value):
        raise ExpressionError(f"number {value!r} is not finite")
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def scaled_text(coefficient: float, atom: str) -> str:
    """Text of ``coefficient * atom`` without the noise of a 0, 1 or -1 factor.

    :param coefficient: a finite number.
    :param atom: text of an atom (``t``, a number or a function call), so no parentheses are needed.
    :returns: e.g. ``"t"``, ``"-t"``, ``"0.5*cos(t)"``, ``"0"``.
    """
    if coefficient == 0.0:
        return "0"
    if coefficient == 1.0:
        return atom
    if coefficient == -1.0:
        return f"-{atom}"
    return f"{format_number(coefficient)}*{atom}"


def shifted_text(constant: float, term: str) -> str:
    """Text of ``term + constant`` with the sign folded in and a zero dropped.

    :param constant: a finite number.
    :param term: text of a sum term (anything that binds at least as tightly as ``+``).
    :returns: e.g. ``"0.5*t - 10"``.
    """
    if term == "0":
        return format_number(constant)
    if constant == 0.0:
        return term
    sign = "-" if constant < 0.0 else "+"
    return f"{term} {sign} {format_number(abs(constant))}"


def affine_text(constant: float, rate: float) -> str:
    """Text of ``constant + rate * t``, e.g. ``"0.08333333333333333*t - 10"``.

    :param constant: value at t = 0.
    :param rate: slope per second.
    :returns: a text accepted by :meth:`Expression.parse`.
    """
    return shifted_text(constant, scaled_text(rate, "t"))


def quoted(text: str) -> str:
    """A text for a message, cut to about 60 characters."""
    short = text if len(text) <= 60 else text[:57] + "..."
    return f"'{short}'"

