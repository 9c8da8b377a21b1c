"""Parsing an expression text in t into a tree, without ever handing it to ``eval``.

``ast.parse`` only tokenises; a whitelist walk rejects everything but the grammar of
:mod:`hetform_agent.expression`, and the accepted syntax tree is rebuilt from the nodes of
:mod:`hetform_agent.expression_tree`.
"""
from __future__ import annotations

import ast
import math

from .expression_text import ExpressionError, quoted
from .expression_tree import CONSTANTS, FUNCTIONS, Bin, Call, Const, Neg, Node, T

MAX_LENGTH = 2000
"""Longest accepted expression text [characters]."""

MAX_DEPTH = 100
"""Deepest accepted nesting of the syntax tree [levels]."""

_ALLOWED_NAMES = "t, pi, e"
_ALLOWED_FUNCTIONS = ", ".join(FUNCTIONS)

_AST_OPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_AST_OTHER_OPS = {
    ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.LShift: "<<", ast.RShift: ">>",
    ast.BitOr: "|", ast.BitXor: "^", ast.BitAnd: "&", ast.Not: "not", ast.Invert: "~",
}
_REJECTED_NODES: dict[type, str] = {
    ast.Attribute: "attribute access is not allowed",
    ast.Subscript: "subscripts are not allowed",
    ast.Slice: "slices are not allowed",
    ast.List: "lists are not allowed",
    ast.Tuple: "tuples are not allowed",
    ast.Set: "sets are not allowed",
    ast.Dict: "dicts are not allowed",
    ast.ListComp: "comprehensions are not allowed",
    ast.SetComp: "comprehensions are not allowed",
    ast.DictComp: "comprehensions are not allowed",
    ast.GeneratorExp: "comprehensions are not allowed",
    ast.Lambda: "lambda functions are not allowed",
    ast.IfExp: "conditional expressions are not allowed",
    ast.Compare: "comparisons are not allowed",
    ast.BoolOp: "'and'/'or' are not allowed",
    ast.NamedExpr: "assignment expressions are not allowed",
    ast.JoinedStr: "strings are not allowed",
    ast.Starred: "starred arguments are not allowed",
    ast.Await: "'await' is not allowed",
}


def parse_tree(text: str) -> Node:
    """The tree of an expression text in t.

    :param text: e.g. ``"0.25*sin(t) + 0.5*sin(20*t)"``.
    :returns: the root node.
    :raises ExpressionError: with a one-line reason if the text is not in the grammar,
        too long or nested too deeply.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"expression must be a string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression {quoted(text)}: too long ({len(text)} characters,"
                              f" at most {MAX_LENGTH})")
    source = text.strip()
    if not source:
        raise ExpressionError("expression is empty")
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError as err:
        lead = len(text) - len(text.lstrip())
        column = f"at column {err.offset + lead}" if err.offset else "at the end"
        raise ExpressionError(f"expression {quoted(text)}: syntax error {column}: {err.msg}") from None
    except (ValueError, RecursionError, MemoryError) as err:
        raise ExpressionError(f"expression {quoted(text)}: cannot be parsed ({err})") from None
    try:
        return _from_ast(tree.body, 1)
    except _Rejected as err:
        raise ExpressionError(f"expression {quoted(text)}: {err}") from None


def constant_tree(value: float) -> Const:
    """The node of a constant.

    :raises ExpressionError: if ``value`` is not a finite number.
    """
    try:
        return _number(value)
    except _Rejected as err:
        raise ExpressionError(f"constant {value!r}: {err}") from None


class _Rejected(Exception):
    """Internal: the reason a text is rejected, without the text itself."""


def _number(value: object) -> Const:
    if isinstance(value, bool):
        raise _Rejected("boolean constants are not allowed")
    if isinstance(value, (str, bytes)):
        raise _Rejected("strings are not allowed")
    if isinstance(value, complex):
        raise _Rejected("complex numbers are not allowed")
    if not isinstance(value, (int, float)):
        raise _Rejected(f"'{value!r}' is not allowed")
    try:
        number = float(value)
    except OverflowError:
        raise _Rejected("number is too large") from None
    if not math.isfinite(number):
        raise _Rejected(f"number {value!r} is not finite")
    return Const(number)


def _from_ast(node: ast.AST, depth: int) -> Node:
    """Our node tree for a whitelisted Python syntax tree.

    :raises _Rejected: on anything outside the grammar.
    """
    if depth > MAX_DEPTH:
        raise _Rejected(f"nested too deeply (more than {MAX_DEPTH} levels)")
    depth += 1
    if isinstance(node, ast.Constant):
        return _number(node.value)
    if isinstance(node, ast.Name):
        if node.id == "t":
            return T()
        if node.id in CONSTANTS:
            return Const(CONSTANTS[node.id], node.id)
        if node.id in FUNCTIONS:
            raise _Rejected(f"function '{node.id}' must be called, e.g. {node.id}(t)")
        raise _Rejected(f"name '{node.id}' is not allowed (allowed: {_ALLOWED_NAMES})")
    if isinstance(node, ast.UnaryOp):
        operand = _from_ast(node.operand, depth)
        if isinstance(node.op, ast.UAdd):
            return operand
        if isinstance(node.op, ast.USub):
            if isinstance(operand, Const) and operand.name is None:
                return Const(-operand.value)
            return Neg(operand)
        raise _Rejected(f"operator '{_AST_OTHER_OPS.get(type(node.op), '?')}' is not allowed")
    if isinstance(node, ast.BinOp):
        op = _AST_OPS.get(type(node.op))
        if op is None:
            raise _Rejected(f"operator '{_AST_OTHER_OPS.get(type(node.op), '?')}' is not allowed"
                            " (allowed: + - * / **)")
        return Bin(op, _from_ast(node.left, depth), _from_ast(node.right, depth))
    if isinstance(node, ast.Call):
        return _call_from_ast(node, depth)
    reason = _REJECTED_NODES.get(type(node), f"{type(node).__name__} is not allowed")
    raise _Rejected(reason)


def _call_from_ast(node: ast.Call, depth: int) -> Node:
    if isinstance(node.func, ast.Attribute):
        raise _Rejected("attribute access is not allowed")
    if not isinstance(node.func, ast.Name):
        raise _Rejected("only calls of named functions are allowed")
    name = node.func.id
    if name not in FUNCTIONS:
        raise _Rejected(f"function call to '{name}' is not allowed (allowed: {_ALLOWED_FUNCTIONS})")
    if node.keywords:
        raise _Rejected("keyword arguments are not allowed")
    args = [_from_ast(a, depth) for a in node.args]
    low, high = FUNCTIONS[name][2:]
    if not low <= len(args) <= high:
        wanted = "exactly 1 argument" if high == 1 else f"at least {low} arguments"
        raise _Rejected(f"{name}() takes {wanted}, got {len(args)}")
    result = Call(name, (args[0],)) if len(args) == 1 else Call(name, (args[0], args[1]))
    for extra in args[2:]:  # min(a, b, c) = min(min(a, b), c)
        result = Call(name, (result, extra))
    return result
