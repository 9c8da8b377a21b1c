"""Exact symbolic d/dt of an expression tree, kept small by simplifying constructors.

The constructors (``_add``, ``_mul``, ...) fold constant subtrees and drop 0 and 1 identities,
so repeated derivatives do not grow without need. ``abs``, ``min`` and ``max`` are piecewise:
d abs(u) = sign(u) u', d min(a, b) = (a' + b')/2 - sign(a - b)(a' - b')/2 (at a tie the mean of
the one-sided derivatives), d sign(u) = 0 (the jump is ignored).
"""
from __future__ import annotations

from typing import Any, Callable

from .expression_text import ExpressionError
from .expression_tree import ONE, TWO, ZERO, Bin, Call, Const, Neg, Node, T, constant_value


def differentiate(node: Node) -> Node:
    """d/dt of a tree, lightly simplified (0 for a subtree free of t).

    :raises ExpressionError: if a constant part of the derivative cannot be evaluated.
    """
    return _RULES[type(node)](node) if node.depends_on_t else ZERO


def _negation_rule(node: Neg) -> Node:
    """d(-u) = -u'."""
    return _neg(differentiate(node.operand))


def _binary_rule(node: Bin) -> Node:
    """Sum, product, quotient and power rules."""
    a, b, op = node.left, node.right, node.op
    da, db = differentiate(a), differentiate(b)
    if op == "+":
        return _add(da, db)
    if op == "-":
        return _sub(da, db)
    if op == "*":
        return _add(_mul(da, b), _mul(a, db))
    if op == "/":
        if not b.depends_on_t:
            return _div(da, b)
        return _div(_sub(_mul(da, b), _mul(a, db)), _pow(b, TWO))
    if not b.depends_on_t:
        return _mul(_mul(b, _pow(a, _sub(b, ONE))), da)
    if not a.depends_on_t:
        return _mul(_mul(node, _call("log", (a,))), db)
    return _mul(node, _add(_mul(db, _call("log", (a,))), _div(_mul(b, da), a)))


def _call_rule(node: Call) -> Node:
    """Chain rule; min and max as in the module docstring."""
    name = node.name
    if name in ("min", "max"):
        a, b = node.args
        da, db = differentiate(a), differentiate(b)
        mean = _div(_add(da, db), TWO)
        jump = _mul(_call("sign", (_sub(a, b),)), _div(_sub(da, db), TWO))
        return _sub(mean, jump) if name == "min" else _add(mean, jump)
    (u,) = node.args
    du = differentiate(u)
    if name == "sin":
        outer = _call("cos", (u,))
    elif name == "cos":
        outer = _neg(_call("sin", (u,)))
    elif name == "tan":
        outer = _add(ONE, _pow(node, TWO))
    elif name == "tanh":
        outer = _sub(ONE, _pow(node, TWO))
    elif name == "exp":
        outer = node
    elif name == "log":
        return _div(du, u)
    elif name == "sqrt":
        return _div(du, _mul(TWO, node))
    elif name == "abs":
        outer = _call("sign", (u,))
    else:  # sign: piecewise constant
        return ZERO
    return _mul(outer, du)


_RULES: dict[type, Callable[[Any], Node]] = {
    T: lambda node: ONE, Neg: _negation_rule, Bin: _binary_rule, Call: _call_rule,
}
"""The rule of each node type that can depend on t."""


# ---------------------------------------------------------------------------------------------
# Simplifying constructors


def _is(node: Node, value: float) -> bool:
    return isinstance(node, Const) and node.value == value


def _fold(node: Node) -> Node:
    """A subtree free of t replaced by its value, or left as is if it cannot be evaluated."""
    if node.depends_on_t or isinstance(node, Const):
        return node
    try:
        return Const(constant_value(node))
    except ExpressionError:
        return node


def _negated(node: Node) -> Node | None:
    """-node when node visibly carries a minus sign (so a + node prints as a - (-node))."""
    if isinstance(node, Neg):
        return node.operand
    if isinstance(node, Const) and node.value < 0.0:
        return Const(-node.value)
    if isinstance(node, Bin) and node.op in ("*", "/") and isinstance(node.left, Const) \
            and node.left.value < 0.0:
        return Bin(node.op, Const(-node.left.value), node.right)
    return None


def _add(a: Node, b: Node) -> Node:
    if _is(a, 0.0):
        return b
    if _is(b, 0.0):
        return a
    negated = _negated(b)
    if negated is not None:
        return _sub(a, negated)
    return _fold(Bin("+", a, b))


def _sub(a: Node, b: Node) -> Node:
    if _is(b, 0.0):
        return a
    if _is(a, 0.0):
        return _neg(b)
    negated = _negated(b)
    if negated is not None:
        return _add(a, negated)
    if a == b:
        return ZERO
    return _fold(Bin("-", a, b))


def _neg(a: Node) -> Node:
    if isinstance(a, Const):
        return Const(-a.value)
    if not a.depends_on_t:
        return _fold(Neg(a))
    if isinstance(a, Neg):
        return a.operand
    if isinstance(a, Bin) and a.op == "*" and isinstance(a.left, Const):
        return Bin("*", Const(-a.left.value), a.right)
    if isinstance(a, Bin) and a.op == "-":
        return Bin("-", a.right, a.left)
    return Neg(a)


def _mul(a: Node, b: Node) -> Node:
    if _is(a, 0.0) or _is(b, 0.0):
        return ZERO
    if _is(a, 1.0):
        return b
    if _is(b, 1.0):
        return a
    if not b.depends_on_t and a.depends_on_t:
        a, b = b, a  # constant factors to the left, where they fold
    if _is(a, -1.0):
        return _neg(b)
    if isinstance(a, Neg):
        return _neg(_mul(a.operand, b))
    if isinstance(b, Neg):
        return _neg(_mul(a, b.operand))
    if not a.depends_on_t and isinstance(b, Bin) and b.op == "*" and not b.left.depends_on_t:
        return _mul(_fold(Bin("*", a, b.left)), b.right)
    return _fold(Bin("*", a, b))


def _div(a: Node, b: Node) -> Node:
    if _is(a, 0.0):
        return ZERO
    if _is(b, 1.0):
        return a
    if a == b:
        return ONE
    if isinstance(a, Neg):
        return _neg(_div(a.operand, b))
    return _fold(Bin("/", a, b))


def _pow(a: Node, b: Node) -> Node:
    if _is(b, 0.0) or _is(a, 1.0):
        return ONE
    if _is(b, 1.0):
        return a
    return _fold(Bin("**", a, b))


def _call(name: str, args: tuple[Node, ...]) -> Node:
    return _fold(Call(name, args))
