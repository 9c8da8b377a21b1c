"""Safe expressions in t with exact symbolic derivatives.

Every offset component d_ij(t) of Eq. (5), every disturbance delta(t) of model (1) and every
expression path is a text in ``t``. This module turns such a text into an :class:`Expression`
without ever handing user text to ``eval``/``exec``/``compile``: ``ast.parse`` only tokenises,
a whitelist walk rejects everything but the grammar below, and the accepted tree is rebuilt
from our own node classes.

Grammar: numbers, the name ``t``, the constants ``pi`` and ``e``, binary ``+ - * / **``, unary
``+ -``, parentheses, and calls of ``sin cos tan exp log sqrt tanh abs sign min max`` (``min``
and ``max`` take two or more arguments).

Derivatives are symbolic and exact where the function is differentiable. ``abs``, ``min`` and
``max`` are piecewise: d abs(u) = sign(u) u', d min(a, b) = (a' + b')/2 - sign(a - b)(a' - b')/2
(so at a tie the mean of the one-sided derivatives), d sign(u) = 0 (the jump is ignored).
``sign`` is in the grammar only so that these derivatives print as re-parsable text.

Evaluation of a float uses plain ``math`` through pre-built closures (about 1 us for a short
expression) and raises :class:`ExpressionError` outside the domain (log(-1), 1/0); evaluation
of a numpy array is vectorised and gives nan/inf there instead.
"""
from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from typing import Callable, Union, overload

import numpy as np
import numpy.typing as npt

MAX_LENGTH = 2000
"""Longest accepted expression text [characters]."""

MAX_DEPTH = 100
"""Deepest accepted nesting of the syntax tree [levels]."""

FloatFn = Callable[[float], float]
ArrayFn = Callable[[np.ndarray], Union[np.ndarray, float]]
ArrayLike = Union[npt.ArrayLike, np.ndarray]


class ExpressionError(ValueError):
    """A text that is not a valid expression in t, or an evaluation outside its domain."""


def _sign(x: float) -> float:
    """Sign of x as a float (0 at 0)."""
    return float((x > 0.0) - (x < 0.0))


# name -> (float implementation, numpy implementation, minimum arity, maximum arity)
_FUNCTIONS: dict[str, tuple[Callable[..., float], Callable[..., np.ndarray], int, int]] = {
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
_CONSTANTS = {"pi": math.pi, "e": math.e}
_ALLOWED_NAMES = "t, pi, e"
_ALLOWED_FUNCTIONS = ", ".join(_FUNCTIONS)

_ADD, _MUL, _UNARY, _POW, _ATOM = 1, 2, 3, 4, 5
"""Printing precedences, lowest binding first (Python's own order)."""

_BINARY_PRECEDENCE = {"+": _ADD, "-": _ADD, "*": _MUL, "/": _MUL, "**": _POW}
_ARRAY_OPS: dict[str, Callable[..., np.ndarray]] = {
    "+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide, "**": np.power,
}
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


# ---------------------------------------------------------------------------------------------
# Node tree


class _Node:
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

    def diff(self) -> _Node:
        """d/dt of a node that depends on t."""
        raise NotImplementedError


@dataclass(frozen=True)
class _Const(_Node):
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
class _T(_Node):
    depends_on_t = True

    def text(self) -> str:
        return "t"

    def float_fn(self) -> FloatFn:
        return lambda t: t

    def array_fn(self) -> ArrayFn:
        return lambda t: t

    def diff(self) -> _Node:
        return _ONE


@dataclass(frozen=True)
class _Neg(_Node):
    operand: _Node
    depends_on_t: bool = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "depends_on_t", self.operand.depends_on_t)

    @property
    def precedence(self) -> int:
        return _UNARY

    def text(self) -> str:
        return "-" + _wrapped(self.operand, self.operand.precedence <= _UNARY)

    def float_fn(self) -> FloatFn:
        f = _compile_float(self.operand)
        return lambda t: -f(t)

    def array_fn(self) -> ArrayFn:
        f = _compile_array(self.operand)
        return lambda t: -f(t)

    def diff(self) -> _Node:
        return _neg(_diff(self.operand))


@dataclass(frozen=True)
class _Bin(_Node):
    op: str
    left: _Node
    right: _Node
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
        fa, fb = _compile_float(self.left), _compile_float(self.right)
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
                if isinstance(self.right, _T):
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
        fa, fb = _compile_array(self.left), _compile_array(self.right)
        return lambda t: op(fa(t), fb(t))

    def diff(self) -> _Node:
        a, b, op = self.left, self.right, self.op
        da, db = _diff(a), _diff(b)
        if op == "+":
            return _add(da, db)
        if op == "-":
            return _sub(da, db)
        if op == "*":
            return _add(_mul(da, b), _mul(a, db))
        if op == "/":
            if not b.depends_on_t:
                return _div(da, b)
            return _div(_sub(_mul(da, b), _mul(a, db)), _pow(b, _TWO))
        if not b.depends_on_t:
            return _mul(_mul(b, _pow(a, _sub(b, _ONE))), da)
        if not a.depends_on_t:
            return _mul(_mul(self, _call("log", (a,))), db)
        return _mul(self, _add(_mul(db, _call("log", (a,))), _div(_mul(b, da), a)))


@dataclass(frozen=True)
class _Call(_Node):
    name: str
    args: tuple[_Node, ...]
    depends_on_t: bool = field(init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "depends_on_t", any(a.depends_on_t for a in self.args))

    def text(self) -> str:
        return f"{self.name}({', '.join(a.text() for a in self.args)})"

    def float_fn(self) -> FloatFn:
        fn = _FUNCTIONS[self.name][0]
        if len(self.args) == 1:
            (arg,) = self.args
            if isinstance(arg, _T):
                return fn
            f = _compile_float(arg)
            return lambda t: fn(f(t))
        fa, fb = (_compile_float(a) for a in self.args)
        return lambda t: fn(fa(t), fb(t))

    def array_fn(self) -> ArrayFn:
        fn = _FUNCTIONS[self.name][1]
        fs = tuple(_compile_array(a) for a in self.args)
        if len(fs) == 1:
            (f,) = fs
            return lambda t: fn(f(t))
        fa, fb = fs
        return lambda t: fn(fa(t), fb(t))

    def diff(self) -> _Node:
        name = self.name
        if name in ("min", "max"):
            a, b = self.args
            da, db = _diff(a), _diff(b)
            mean = _div(_add(da, db), _TWO)
            jump = _mul(_call("sign", (_sub(a, b),)), _div(_sub(da, db), _TWO))
            return _sub(mean, jump) if name == "min" else _add(mean, jump)
        (u,) = self.args
        du = _diff(u)
        if name == "sin":
            outer = _call("cos", (u,))
        elif name == "cos":
            outer = _neg(_call("sin", (u,)))
        elif name == "tan":
            outer = _add(_ONE, _pow(self, _TWO))
        elif name == "tanh":
            outer = _sub(_ONE, _pow(self, _TWO))
        elif name == "exp":
            outer = self
        elif name == "log":
            return _div(du, u)
        elif name == "sqrt":
            return _div(du, _mul(_TWO, self))
        elif name == "abs":
            outer = _call("sign", (u,))
        else:  # sign: piecewise constant
            return _ZERO
        return _mul(outer, du)


_ZERO, _ONE, _TWO = _Const(0.0), _Const(1.0), _Const(2.0)


def _wrapped(node: _Node, parenthesise: bool) -> str:
    text = node.text()
    return f"({text})" if parenthesise else text


def _compile_float(node: _Node) -> FloatFn:
    """Float closure of a node; a subtree free of t is evaluated once and becomes a constant."""
    if node.depends_on_t or isinstance(node, _Const):
        return node.float_fn()
    value = _constant_value(node)
    return lambda t: value


def _compile_array(node: _Node) -> ArrayFn:
    """Array closure of a node, with subtrees free of t folded to their float value."""
    if node.depends_on_t or isinstance(node, _Const):
        return node.array_fn()
    value = _constant_value(node)
    return lambda t: value


def _constant_value(node: _Node) -> float:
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


def _diff(node: _Node) -> _Node:
    return node.diff() if node.depends_on_t else _ZERO


# ---------------------------------------------------------------------------------------------
# Simplifying constructors, used for derivatives: constant folding and 0/1 identities keep
# repeated derivatives small.


def _is(node: _Node, value: float) -> bool:
    return isinstance(node, _Const) and node.value == value


def _fold(node: _Node) -> _Node:
    """A subtree free of t replaced by its value, or left as is if it cannot be evaluated."""
    if node.depends_on_t or isinstance(node, _Const):
        return node
    try:
        return _Const(_constant_value(node))
    except ExpressionError:
        return node


def _negated(node: _Node) -> _Node | None:
    """-node when node visibly carries a minus sign (so a + node prints as a - (-node))."""
    if isinstance(node, _Neg):
        return node.operand
    if isinstance(node, _Const) and node.value < 0.0:
        return _Const(-node.value)
    if isinstance(node, _Bin) and node.op in ("*", "/") and isinstance(node.left, _Const) \
            and node.left.value < 0.0:
        return _Bin(node.op, _Const(-node.left.value), node.right)
    return None


def _add(a: _Node, b: _Node) -> _Node:
    if _is(a, 0.0):
        return b
    if _is(b, 0.0):
        return a
    negated = _negated(b)
    if negated is not None:
        return _sub(a, negated)
    return _fold(_Bin("+", a, b))


def _sub(a: _Node, b: _Node) -> _Node:
    if _is(b, 0.0):
        return a
    if _is(a, 0.0):
        return _neg(b)
    negated = _negated(b)
    if negated is not None:
        return _add(a, negated)
    if a == b:
        return _ZERO
    return _fold(_Bin("-", a, b))


def _neg(a: _Node) -> _Node:
    if isinstance(a, _Const):
        return _Const(-a.value)
    if not a.depends_on_t:
        return _fold(_Neg(a))
    if isinstance(a, _Neg):
        return a.operand
    if isinstance(a, _Bin) and a.op == "*" and isinstance(a.left, _Const):
        return _Bin("*", _Const(-a.left.value), a.right)
    if isinstance(a, _Bin) and a.op == "-":
        return _Bin("-", a.right, a.left)
    return _Neg(a)


def _mul(a: _Node, b: _Node) -> _Node:
    if _is(a, 0.0) or _is(b, 0.0):
        return _ZERO
    if _is(a, 1.0):
        return b
    if _is(b, 1.0):
        return a
    if not b.depends_on_t and a.depends_on_t:
        a, b = b, a  # constant factors to the left, where they fold
    if _is(a, -1.0):
        return _neg(b)
    if isinstance(a, _Neg):
        return _neg(_mul(a.operand, b))
    if isinstance(b, _Neg):
        return _neg(_mul(a, b.operand))
    if not a.depends_on_t and isinstance(b, _Bin) and b.op == "*" and not b.left.depends_on_t:
        return _mul(_fold(_Bin("*", a, b.left)), b.right)
    return _fold(_Bin("*", a, b))


def _div(a: _Node, b: _Node) -> _Node:
    if _is(a, 0.0):
        return _ZERO
    if _is(b, 1.0):
        return a
    if a == b:
        return _ONE
    if isinstance(a, _Neg):
        return _neg(_div(a.operand, b))
    return _fold(_Bin("/", a, b))


def _pow(a: _Node, b: _Node) -> _Node:
    if _is(b, 0.0) or _is(a, 1.0):
        return _ONE
    if _is(b, 1.0):
        return a
    return _fold(_Bin("**", a, b))


def _call(name: str, args: tuple[_Node, ...]) -> _Node:
    return _fold(_Call(name, args))


# ---------------------------------------------------------------------------------------------
# Parsing


class _Rejected(Exception):
    """Internal: the reason a text is rejected, without the text itself."""


def _number(value: object) -> _Const:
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
    return _Const(number)


def _from_ast(node: ast.AST, depth: int) -> _Node:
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
            return _T()
        if node.id in _CONSTANTS:
            return _Const(_CONSTANTS[node.id], node.id)
        if node.id in _FUNCTIONS:
            raise _Rejected(f"function '{node.id}' must be called, e.g. {node.id}(t)")
        raise _Rejected(f"name '{node.id}' is not allowed (allowed: {_ALLOWED_NAMES})")
    if isinstance(node, ast.UnaryOp):
        operand = _from_ast(node.operand, depth)
        if isinstance(node.op, ast.UAdd):
            return operand
        if isinstance(node.op, ast.USub):
            if isinstance(operand, _Const) and operand.name is None:
                return _Const(-operand.value)
            return _Neg(operand)
        raise _Rejected(f"operator '{_AST_OTHER_OPS.get(type(node.op), '?')}' is not allowed")
    if isinstance(node, ast.BinOp):
        op = _AST_OPS.get(type(node.op))
        if op is None:
            raise _Rejected(f"operator '{_AST_OTHER_OPS.get(type(node.op), '?')}' is not allowed"
                            " (allowed: + - * / **)")
        return _Bin(op, _from_ast(node.left, depth), _from_ast(node.right, depth))
    if isinstance(node, ast.Call):
        return _call_from_ast(node, depth)
    reason = _REJECTED_NODES.get(type(node), f"{type(node).__name__} is not allowed")
    raise _Rejected(reason)


def _call_from_ast(node: ast.Call, depth: int) -> _Node:
    if isinstance(node.func, ast.Attribute):
        raise _Rejected("attribute access is not allowed")
    if not isinstance(node.func, ast.Name):
        raise _Rejected("only calls of named functions are allowed")
    name = node.func.id
    if name not in _FUNCTIONS:
        raise _Rejected(f"function call to '{name}' is not allowed (allowed: {_ALLOWED_FUNCTIONS})")
    if node.keywords:
        raise _Rejected("keyword arguments are not allowed")
    args = [_from_ast(a, depth) for a in node.args]
    low, high = _FUNCTIONS[name][2:]
    if not low <= len(args) <= high:
        wanted = "exactly 1 argument" if high == 1 else f"at least {low} arguments"
        raise _Rejected(f"{name}() takes {wanted}, got {len(args)}")
    result = _Call(name, (args[0],)) if len(args) == 1 else _Call(name, (args[0], args[1]))
    for extra in args[2:]:  # min(a, b, c) = min(min(a, b), c)
        result = _Call(name, (result, extra))
    return result


def _quoted(text: str) -> str:
    short = text if len(text) <= 60 else text[:57] + "..."
    return f"'{short}'"


@dataclass(frozen=True)
class Expression:
    """A real function of time t, built by :meth:`parse` (never construct directly).

    Instances are immutable and compare equal when their trees are equal.
    """

    _root: _Node
    text: str = field(init=False, compare=False)
    """Readable text that re-parses to the same function."""
    _float: FloatFn = field(init=False, repr=False, compare=False)
    _array: ArrayFn = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "text", self._root.text())
        object.__setattr__(self, "_float", _compile_float(self._root))
        object.__setattr__(self, "_array", _compile_array(self._root))

    @classmethod
    def parse(cls, text: str) -> Expression:
        """Parse and check an expression text in t.

        :param text: e.g. ``"0.25*sin(t) + 0.5*sin(20*t)"``.
        :returns: the expression.
        :raises ExpressionError: with a one-line reason if the text is not in the grammar,
            too long, nested too deeply, or has a constant part that is not finite.
        """
        if not isinstance(text, str):
            raise ExpressionError(f"expression must be a string, got {type(text).__name__}")
        if len(text) > MAX_LENGTH:
            raise ExpressionError(f"expression {_quoted(text)}: too long ({len(text)} characters,"
                                  f" at most {MAX_LENGTH})")
        source = text.strip()
        if not source:
            raise ExpressionError("expression is empty")
        try:
            tree = ast.parse(source, mode="eval")
        except SyntaxError as err:
            lead = len(text) - len(text.lstrip())
            column = f"at column {err.offset + lead}" if err.offset else "at the end"
            raise ExpressionError(f"expression {_quoted(text)}: syntax error {column}: {err.msg}") from None
        except (ValueError, RecursionError, MemoryError) as err:
            raise ExpressionError(f"expression {_quoted(text)}: cannot be parsed ({err})") from None
        try:
            root = _from_ast(tree.body, 1)
            return cls(root)
        except _Rejected as err:
            raise ExpressionError(f"expression {_quoted(text)}: {err}") from None
        except ExpressionError as err:
            raise ExpressionError(f"expression {_quoted(text)}: {err}") from None

    @classmethod
    def constant(cls, value: float) -> Expression:
        """The constant function ``value``.

        :raises ExpressionError: if ``value`` is not finite.
        """
        try:
            return cls(_number(value))
        except _Rejected as err:
            raise ExpressionError(f"constant {value!r}: {err}") from None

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
            except (ValueError, ZeroDivisionError, OverflowError) as err:
                raise ExpressionError(f"expression {_quoted(self.text)} cannot be evaluated"
                                      f" at t={t!r}: {err}") from None
        times = np.asarray(t, dtype=float)
        with np.errstate(all="ignore"):
            return self._array(times) + np.zeros_like(times)

    def derivative(self) -> Expression:
        """Exact symbolic d/dt, lightly simplified (see the module docstring for abs/min/max).

        :raises ExpressionError: if a constant part of the derivative cannot be evaluated
            (e.g. d/dt (-1)**t needs log(-1)).
        """
        return Expression(_diff(self._root))

    def __str__(self) -> str:
        return self.text

    def __repr__(self) -> str:
        return f"Expression({self.text!r})"
