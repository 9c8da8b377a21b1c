"""Position offsets d_ij(t) of the formation, Eq. (5), and their time derivatives.

Agent i's desired position is qbar_i = sum_j w_ij (p_j + d_ij(t)), Eq. (6); the feasible
trajectory and the error dynamics also need d_ij' and d_ij''. Each component is an
:class:`~hetform_agent.expression.Expression` in t, differentiated symbolically once.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from hetform_agent.common import Vec2
from hetform_agent.expression import EVALUATION_ERRORS, Expression, ExpressionError, affine_text, scaled_text
from hetform_agent.expression_tree import FloatFn


@dataclass(frozen=True)
class Offset:
    """Position offset d_ij(t) = (d^x_ij(t), d^y_ij(t)) of Eqs. (5)-(6), world frame [m]."""

    x: Expression
    y: Expression
    _dx: Expression = field(init=False, repr=False, compare=False)
    _dy: Expression = field(init=False, repr=False, compare=False)
    _ddx: Expression = field(init=False, repr=False, compare=False)
    _ddy: Expression = field(init=False, repr=False, compare=False)
    _fns: tuple[FloatFn, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        dx, dy = self.x.derivative(), self.y.derivative()
        object.__setattr__(self, "_dx", dx)
        object.__setattr__(self, "_dy", dy)
        object.__setattr__(self, "_ddx", dx.derivative())
        object.__setattr__(self, "_ddy", dy.derivative())
        object.__setattr__(self, "_fns", tuple(e.float_fn for e in self._expressions))

    @property
    def _expressions(self) -> tuple[Expression, ...]:
        return self.x, self.y, self._dx, self._dy, self._ddx, self._ddy

    @classmethod
    def from_strings(cls, x_text: str, y_text: str) -> Offset:
        """Offset from two expression texts in t, Eq. (5).

        :param x_text: d^x_ij(t), e.g. ``"t/12 - 10"``.
        :param y_text: d^y_ij(t).
        :returns: the offset.
        :raises ExpressionError: naming the axis, if a text is not a valid expression.
        """
        return cls(_parse_axis("x", x_text), _parse_axis("y", y_text))

    @classmethod
    def constant(cls, x: float, y: float) -> Offset:
        """A time-invariant offset (x, y) [m], Eq. (5)."""
        return cls(Expression.constant(x), Expression.constant(y))

    @property
    def texts(self) -> tuple[str, str]:
        """The two component texts, as passed in ROS parameters ``offsets_x``/``offsets_y``."""
        return self.x.text, self.y.text

    def evaluate(self, t: float) -> tuple[Vec2, Vec2, Vec2]:
        """d_ij(t) of Eq. (5) with its first and second time derivatives.

        :param t: time [s].
        :returns: ``(d, d_dot, d_ddot)``, each an (x, y) tuple of floats [m, m/s, m/s^2].
        :raises ExpressionError: naming the component's text, if t is outside its domain.
        """
        x, y, dx, dy, ddx, ddy = self._fns
        try:
            return (x(t), y(t)), (dx(t), dy(t)), (ddx(t), ddy(t))
        except EVALUATION_ERRORS:
            for expression in self._expressions:
                expression.value(t)  # the first failing component raises its ExpressionError
            raise


def _parse_axis(axis: str, text: str) -> Expression:
    try:
        return Expression.parse(text)
    except ExpressionError as err:
        raise ExpressionError(f"offset {axis}: {err}") from None


def rotating_offset_texts(p_i: Vec2, p_j: Vec2, rate: float, phase: float = 0.0) -> tuple[str, str]:
    """Texts of d_ij(t) = R(rate t + phase)(P_i - P_j) for a pattern rotating rigidly, Eq. (5).

    docs/design.md#example1 (pentagram): D_i(t) = R(0.5 t) P_i and d_ij = D_i - D_j, which is
    R(0.5 t)(P_i - P_j) since R is linear; for the leader j = 0 at the centre, P_0 = (0, 0).
    The texts are written in polar form r cos(rate t + phi), r sin(rate t + phi).

    :param p_i: pattern position P_i of agent i at rotation angle 0 [m].
    :param p_j: pattern position P_j of neighbor j [m].
    :param rate: rotation rate, counter-clockwise positive [rad/s].
    :param phase: rotation angle at t = 0 [rad].
    :returns: ``(x_text, y_text)`` accepted by :meth:`Offset.from_strings`.
    :raises ExpressionError: if an input is not finite.
    """
    rel_x, rel_y = p_i[0] - p_j[0], p_i[1] - p_j[1]
    radius = math.hypot(rel_x, rel_y)
    if rate == 0.0:
        c, s = math.cos(phase), math.sin(phase)
        return affine_text(c * rel_x - s * rel_y, 0.0), affine_text(s * rel_x + c * rel_y, 0.0)
    if radius == 0.0:
        return "0", "0"
    angle = affine_text(phase + math.atan2(rel_y, rel_x), rate)
    return scaled_text(radius, f"cos({angle})"), scaled_text(radius, f"sin({angle})")


def linear_offset_texts(a: Vec2, b: Vec2) -> tuple[str, str]:
    """Texts of d_ij(t) = a + b t per axis, Eq. (5) (Example 2: a = (-10, -10), b = (1/12, 1/12)).

    :param a: offset at t = 0 [m].
    :param b: rate of change [m/s].
    :returns: ``(x_text, y_text)`` accepted by :meth:`Offset.from_strings`.
    :raises ExpressionError: if an input is not finite.
    """
    return affine_text(a[0], b[0]), affine_text(a[1], b[1])
