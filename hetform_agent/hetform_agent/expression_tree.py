"""The tree of an expression in t: nodes that print themselves and compile to closures.

A node is immutable and compares structurally. :func:`compile_float` turns a tree into plain
``math`` closures (the scalar hot path of :meth:`hetform_agent.expression.Expression.value`),
:func:`compile_array` into numpy ones; a subtree free of t is evaluated once and becomes a
constant. Parsing is :mod:`hetform_agent.expression_parser`, d/dt
:mod:`hetform_agent.expression_derivative`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Union

import numpy as np

from .expression_text import ExpressionError, format_number

FloatFn = Callable[[float], float]
ArrayFn = Callable[[np.ndarray], Union[np.ndarray, float]]


def _sign(x: float) -> float:
    """Sign of x as a float (0 at 0)."""
    return float((x > 0.0) - (x < 0.0))


# name -> (float implementation, numpy implementation, minimum arity, maximum arity)
FUNCTIONS: dict[str, tuple[Callable[..., float], Callable[..., np.ndarray], int, int]] = {
    "sin": (math.sin, np.sin, 1, 1),
    "cos": (math.cos, np.cos, 1, 1),
    "tan": (math.tan, np.tan, 1, 1),
    "exp": (math.exp, np.exp, 1, 1),
    "log": (math.log, np.log, 1, 1),
    "sqrt": (math.sqrt, np.sqrt, 1, 1),
    "tanh": (math.tanh, np.tanh, 1, 1),
    "abs": (abs, np.abs, 1, 1),
    "sign": (_sign, np.sign, 1, 1),
    "min": (min, np.minimum, 2, 1000),
    "max": (max, np.maximum, 2, 1000),
}
CONSTANTS = {"pi": math.pi, "e": math.e}

_ADD, _MUL, _UNARY, _POW, _ATOM = 1, 2, 3, 4, 5
"""Printing precedences, lowest binding first (Python's own order)."""

_BINARY_PRECEDENCE = {"+": _ADD, "-": _ADD, "*": _MUL, "/": _MUL, "**": _POW}
_ARRAY_OPS: dict[str, Callable[..., np.ndarray]] = {
    "+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide, "**": np.power,
}


class Node:
    """One node of an expression tree (immutable, compared structurally)."""

    depends_on_t: bool

    @property
    def precedence(self) -> int:
        return _ATOM

    def text(self) -> str:
        raise NotImplementedError

    def float_fn(self) -> FloatFn:
        """Closure evaluating this node on a float (children already folded where constant)."""
        raise NotImplementedError

    def array_fn(self) -> ArrayFn:
        """Closure evaluating this node on a numpy array."""
        raise NotImplementedError


@dataclass(frozen=True)
class Const(Node):
    """A number, or the constant ``pi`` / ``e`` by name (printed by name)."""

    value: float
    name: str | None = field(default=None, compare=False)
    depends_on_t = False

    @property
    def precedence(self) -> int:
        return _UNARY if self.value < 0.0 and self.name is None else _ATOM

    def text(self) -> str:
        return self.name or format_number(self.value)

    def float_fn(self) -> FloatFn:
        value = self.value
        return lambda t: value

    def array_fn(self) -> ArrayFn:
        value = self.value
        return lambda t: value


@dataclass(frozen=True)
class T(Node):
    """The variable t."""

    depends_on_t = True

    def text(self) -> str:
        return "t"

    def float_fn(self) -> FloatFn:
        return lambda t: t

    def array_fn(self) -> ArrayFn:
        return lambda t: t


@dataclass(frozen=True)
class Neg(Node):
    """Unary minus."""

    operand: Node
    depends_on_t: bool = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "depends_on_t", self.operand.depends_on_t)

    @property
    def precedence(self) -> int:
        return _UNARY

    def text(self) -> str:
        return "-" + _wrapped(self.operand, self.operand.precedence <= _UNARY)

    def float_fn(self) -> FloatFn:
        f = compile_float(self.operand)
        return lambda t: -f(t)

    def array_fn(self) -> ArrayFn:
        f = compile_array(self.operand)
        return lambda t: -f(t)


@dataclass(frozen=True)
class Bin(Node):
    """A binary operation ``+ - * / **``."""

    op: str
    left: Node
    right: Node
    depends_on_t: bool = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "depends_on_t", self.left.depends_on_t or self.right.depends_on_t)

    @property
    def precedence(self) -> int:
        return _BINARY_PRECEDENCE[self.op]

    def text(self) -> str:
        left, right = self.left, self.right
        if self.op == "**":
            # Python's ** is right-associative and binds tighter than a unary minus on its left.
            return f"{_wrapped(left, left.precedence <= _POW)}**{_wrapped(right, right.precedence < _UNARY)}"
        prec = self.precedence
        sep = f" {self.op} " if prec == _ADD else self.op
        return f"{_wrapped(left, left.precedence < prec)}{sep}{_wrapped(right, right.precedence <= prec)}"

    def float_fn(self) -> FloatFn:
        op = self.op
        fa, fb = compile_float(self.left), compile_float(self.right)
        # Specialising a constant operand saves one closure call per node on the hot path.
        ca = None if self.left.depends_on_t else fa(0.0)
        cb = None if self.right.depends_on_t else fb(0.0)
        if op == "+":
            if ca is not None:
                return lambda t: ca + fb(t)
            if cb is not None:
                return lambda t: fa(t) + cb
            return lambda t: fa(t) + fb(t)
        if op == "-":
            if ca is not None:
                return lambda t: ca - fb(t)
            if cb is not None:
                return lambda t: fa(t) - cb
            return lambda t: fa(t) - fb(t)
        if op == "*":
            if ca is not None:
                if isinstance(self.right, T):
                    return lambda t: ca * t
                return lambda t: ca * fb(t)
            if cb is not None:
                return lambda t: fa(t) * cb
            return lambda t: fa(t) * fb(t)
        if op == "/":
            if cb is not None:
                return lambda t: fa(t) / cb
            return lambda t: fa(t) / fb(t)
        # math.pow raises on a negative base with a fractional exponent instead of going complex.
        pow_ = math.pow
        if cb is not None:
            return lambda t: pow_(fa(t), cb)
        return lambda t: pow_(fa(t), fb(t))

    def array_fn(self) -> ArrayFn:
        op = _ARRAY_OPS[self.op]
        fa, fb = compile_array(self.left), compile_array(self.right)
        return lambda t: op(fa(t), fb(t))


@dataclass(frozen=True)
class Call(Node):
    """A call of a function of :data:`FUNCTIONS` (two arguments for min and max)."""

    name: str
    args: tuple[Node, ...]
    depends_on_t: bool = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "depends_on_t", any(a.depends_on_t for a in self.args))

    def text(self) -> str:
        return f"{self.name}({', '.join(a.text() for a in self.args)})"

    def float_fn(self) -> FloatFn:
        fn = FUNCTIONS[self.name][0]
        if len(self.args) == 1:
            (arg,) = self.args
            if isinstance(arg, T):
                return fn
            affine = _affine_in_t(arg)
            # sin(a*t + b) and the like (every rotating offset and its derivatives) in one closure,
            # with the same operations in the same order as the nested ones.
            if affine is not None:
                a, op, b = affine
                if op == "+":
                    return lambda t: fn(a * t + b)
                if op == "-":
                    return lambda t: fn(a * t - b)
                return lambda t: fn(a * t)
            f = compile_float(arg)
            return lambda t: fn(f(t))
        fa, fb = (compile_float(a) for a in self.args)
        return lambda t: fn(fa(t), fb(t))

    def array_fn(self) -> ArrayFn:
        fn = FUNCTIONS[self.name][1]
        fs = tuple(compile_array(a) for a in self.args)
        if len(fs) == 1:
            (f,) = fs
            return lambda t: fn(f(t))
        fa, fb = fs
        return lambda t: fn(fa(t), fb(t))


ZERO, ONE, TWO = Const(0.0), Const(1.0), Const(2.0)


def _wrapped(node: Node, parenthesise: bool) -> str:
    text = node.text()
    return f"({text})" if parenthesise else text


def _scale_of_t(node: Node) -> float | None:
    """a if the node is ``a*t`` with a constant a, else None."""
    if isinstance(node, Bin) and node.op == "*" and isinstance(node.right, T) and not node.left.depends_on_t:
        return constant_value(node.left)
    return None


def _affine_in_t(node: Node) -> tuple[float, str, float] | None:
    """(a, op, b) if the node is ``a*t + b`` or ``a*t - b`` (op '+' or '-'), (a, '', 0) if it is
    ``a*t``, with constants a and b; else None."""
    scale = _scale_of_t(node)
    if scale is not None:
        return scale, "", 0.0
    if isinstance(node, Bin) and node.op in ("+", "-") and not node.right.depends_on_t:
        scale = _scale_of_t(node.left)
        if scale is not None:
            return scale, node.op, constant_value(node.right)
    return None


def compile_float(node: Node) -> FloatFn:
    """Float closure of a node; a subtree free of t is evaluated once and becomes a constant."""
    if node.depends_on_t or isinstance(node, Const):
        return node.float_fn()
    value = constant_value(node)
    return lambda t: value


def compile_array(node: Node) -> ArrayFn:
    """Array closure of a node, with subtrees free of t folded to their float value."""
    if node.depends_on_t or isinstance(node, Const):
        return node.array_fn()
    value = constant_value(node)
    return lambda t: value


def constant_value(node: Node) -> float:
    """Value of a subtree free of t.

    :raises ExpressionError: if it is outside the domain of its functions or not finite.
    """
    try:
        value = node.float_fn()(0.0)
    except (ValueError, ZeroDivisionError, OverflowError) as err:
        raise ExpressionError(f"constant '{node.text()}' cannot be evaluated: {err}") from None
    if not math.isfinite(value):
        raise ExpressionError(f"constant '{node.text()}' is not finite")
    return value
