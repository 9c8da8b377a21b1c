"""Safe expressions in t with exact symbolic derivatives.

Every offset component d_ij(t) of Eq. (5), every disturbance delta(t) of model (1) and every
expression path is a text in ``t``. This module turns such a text into an :class:`Expression`
without ever handing user text to ``eval``/``exec``/``compile``: ``ast.parse`` only tokenises,
a whitelist walk rejects everything but the grammar below (:mod:`hetform_agent.expression_parser`),
and the accepted tree is rebuilt from our own node classes (:mod:`hetform_agent.expression_tree`).
The texts it prints and the helpers that build texts are :mod:`hetform_agent.expression_text`.

Grammar: numbers, the name ``t``, the constants ``pi`` and ``e``, binary ``+ - * / **``, unary
``+ -``, parentheses, and calls of ``sin cos tan exp log sqrt tanh abs sign min max`` (``min``
and ``max`` take two or more arguments).

Derivatives are symbolic and exact where the function is differentiable. ``abs``, ``min`` and
``max`` are piecewise: d abs(u) = sign(u) u', d min(a, b) = (a' + b')/2 - sign(a - b)(a' - b')/2
(so at a tie the mean of the one-sided derivatives), d sign(u) = 0 (the jump is ignored).
``sign`` is in the grammar only so that these derivatives print as re-parsable text
(:mod:`hetform_agent.expression_derivative`).

Evaluation of a float uses plain ``math`` through pre-built closures (about 1 us for a short
expression) and raises :class:`ExpressionError` outside the domain (log(-1), 1/0); evaluation
of a numpy array is vectorised and gives nan/inf there instead.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union, overload

import numpy as np
import numpy.typing as npt

from .expression_derivative import differentiate
from .expression_parser import MAX_DEPTH, MAX_LENGTH, constant_tree, parse_tree
from .expression_text import ExpressionError, affine_text, format_number, quoted, scaled_text, shifted_text
from .expression_tree import ArrayFn, FloatFn, Node, compile_array, compile_float

ArrayLike = Union[npt.ArrayLike, np.ndarray]
EVALUATION_ERRORS = (ValueError, ZeroDivisionError, OverflowError)
"""What :attr:`Expression.float_fn` raises outside the domain (math's own errors)."""


@dataclass(frozen=True)
class Expression:
    """A real function of time t, built by :meth:`parse` (never construct directly).

    Instances are immutable and compare equal when their trees are equal.
    """

    _root: Node
    text: str = field(init=False, compare=False)
    """Readable text that re-parses to the same function."""
    _float: FloatFn = field(init=False, repr=False, compare=False)
    _array: ArrayFn = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "text", self._root.text())
        object.__setattr__(self, "_float", compile_float(self._root))
        object.__setattr__(self, "_array", compile_array(self._root))

    @classmethod
    def parse(cls, text: str) -> Expression:
        """Parse and check an expression text in t.

        :param text: e.g. ``"0.25*sin(t) + 0.5*sin(20*t)"``.
        :returns: the expression.
        :raises ExpressionError: with a one-line reason if the text is not in the grammar,
            too long, nested too deeply, or has a constant part that is not finite.
        """
        root = parse_tree(text)
        try:
            return cls(root)
        except ExpressionError as err:
            raise ExpressionError(f"expression {quoted(text)}: {err}") from None

    @classmethod
    def constant(cls, value: float) -> Expression:
        """The constant function ``value``.

        :raises ExpressionError: if ``value`` is not finite.
        """
        return cls(constant_tree(value))

    @property
    def float_fn(self) -> FloatFn:
        """The bare scalar closure behind :meth:`value`, for hot loops: a float t only, and outside
        the domain it raises one of :data:`EVALUATION_ERRORS` instead of an :class:`ExpressionError`."""
        return self._float

    @property
    def is_constant(self) -> bool:
        """True if the expression does not depend on t."""
        return not self._root.depends_on_t

    @overload
    def value(self, t: float) -> float: ...

    @overload
    def value(self, t: ArrayLike) -> np.ndarray: ...

    def value(self, t: float | ArrayLike) -> float | np.ndarray:
        """Value at time t.

        :param t: a float (fast scalar path) or an array of times (vectorised).
        :returns: a float for a scalar t, an array of t's shape otherwise (nan/inf outside the domain).
        :raises ExpressionError: for a scalar t outside the domain (e.g. log of a negative number).
        """
        if isinstance(t, (float, int)):
            try:
                return self._float(t)
            except EVALUATION_ERRORS as err:
                raise ExpressionError(f"expression {quoted(self.text)} cannot be evaluated"
                                      f" at t={t!r}: {err}") from None
        times = np.asarray(t, dtype=float)
        with np.errstate(all="ignore"):
            return self._array(times) + np.zeros_like(times)

    def derivative(self) -> Expression:
        """Exact symbolic d/dt, lightly simplified (see the module docstring for abs/min/max).

        :raises ExpressionError: if a constant part of the derivative cannot be evaluated
            (e.g. d/dt (-1)**t needs log(-1)).
        """
        return Expression(differentiate(self._root))

    def __str__(self) -> str:
        return self.text

    def __repr__(self) -> str:
        return f"Expression({self.text!r})"


__all__ = [
    "EVALUATION_ERRORS", "MAX_DEPTH", "MAX_LENGTH", "ArrayLike", "Expression", "ExpressionError", "affine_text",
    "format_number", "scaled_text", "shifted_text",
]
