"""Offsets d_ij(t), Eq. (5): the rotating pentagram pattern and linear offsets."""
from __future__ import annotations

import math

import pytest

from hetform_agent.expression import ExpressionError
from hetform_agent.offsets import Offset, linear_offset_texts, rotating_offset_texts


def _inner(k: int) -> tuple[float, float]:
    """Pentagram inner vertex k = 1..5: radius 3 m, angle 90 + 72 (k - 1) deg (docs/design.md#example1)."""
    angle = math.radians(90 + 72 * (k - 1))
    return 3 * math.cos(angle), 3 * math.sin(angle)


def _outer(k: int) -> tuple[float, float]:
    """Outer vertex 36 deg past inner vertex k, radius 9.434 m."""
    angle = math.radians(90 + 72 * (k - 1) + 36)
    return 9.434 * math.cos(angle), 9.434 * math.sin(angle)


def test_rotating_offset_to_the_leader_by_hand():
    offset = Offset.from_strings(*rotating_offset_texts(_inner(1), (0.0, 0.0), 0.5))
    d, d_dot, d_ddot = offset.evaluate(0.0)
    assert d == pytest.approx((0.0, 3.0), abs=1e-12)
    assert d_dot == pytest.approx((-1.5, 0.0), abs=1e-12)  # 0.5 rad/s * 3 m, tangential CCW
    assert d_ddot == pytest.approx((0.0, -0.75), abs=1e-12)  # centripetal 0.5^2 * 3
    # At t = pi the pattern has turned by pi/2: (0, 3) -> (-3, 0).
    d, d_dot, d_ddot = offset.evaluate(math.pi)
    assert d == pytest.approx((-3.0, 0.0), abs=1e-12)
    assert d_dot == pytest.approx((0.0, -1.5), abs=1e-12)
    assert d_ddot == pytest.approx((0.75, 0.0), abs=1e-12)


def test_rotating_offset_between_followers_is_the_rotated_difference():
    p7, p1 = _outer(1), _inner(1)  # edge 7 <- 1
    offset = Offset.from_strings(*rotating_offset_texts(p7, p1, 0.5, phase=0.2))
    for t in (0.0, 1.3, 7.0, 30.0):
        angle = 0.5 * t + 0.2
        c, s = math.cos(angle), math.sin(angle)
        rx, ry = p7[0] - p1[0], p7[1] - p1[1]
        d, _, _ = offset.evaluate(t)
        assert d == pytest.approx((c * rx - s * ry, s * rx + c * ry), abs=1e-12)
        assert math.hypot(*d) == pytest.approx(math.hypot(rx, ry), rel=1e-14)


def test_rotating_offset_derivatives_match_finite_differences():
    offset = Offset.from_strings(*rotating_offset_texts(_outer(3), _inner(3), -0.7, phase=1.0))
    h = 1e-5
    for t in (0.0, 2.1, 9.9):
        (d_minus, v_minus, _), (d_plus, v_plus, _) = offset.evaluate(t - h), offset.evaluate(t + h)
        _, d_dot, d_ddot = offset.evaluate(t)
        for axis in (0, 1):
            assert d_dot[axis] == pytest.approx((d_plus[axis] - d_minus[axis]) / (2 * h), abs=1e-8)
            assert d_ddot[axis] == pytest.approx((v_plus[axis] - v_minus[axis]) / (2 * h), abs=1e-8)


def test_rotating_degenerate_cases():
    assert rotating_offset_texts((1.0, 2.0), (1.0, 2.0), 0.5) == ("0", "0")
    x_text, y_text = rotating_offset_texts((1.0, 0.0), (0.0, 0.0), 0.0, phase=math.pi / 2)
    offset = Offset.from_strings(x_text, y_text)
    assert offset.x.is_constant and offset.y.is_constant
    assert offset.evaluate(4.0)[0] == pytest.approx((0.0, 1.0), abs=1e-15)


def test_linear_offset_example2():
    x_text, y_text = linear_offset_texts((-10.0, 10.0), (1 / 12, -1 / 12))  # d40 of Example 2
    offset = Offset.from_strings(x_text, y_text)
    for t in (0.0, 6.0, 60.0):
        d, d_dot, d_ddot = offset.evaluate(t)
        assert d == pytest.approx((t / 12 - 10, 10 - t / 12), abs=1e-12)
        assert d_dot == pytest.approx((1 / 12, -1 / 12), abs=1e-15)
        assert d_ddot == (0.0, 0.0)


def test_constant_offset_and_texts():
    offset = Offset.constant(1.5, -2.0)
    assert offset.evaluate(3.0) == ((1.5, -2.0), (0.0, 0.0), (0.0, 0.0))
    assert Offset.from_strings(*offset.texts) == offset


def test_bad_text_names_the_axis():
    with pytest.raises(ExpressionError, match="^offset y: expression 'u': name 'u' is not allowed"):
        Offset.from_strings("t", "u")


def test_a_component_outside_its_domain_names_its_text():
    offset = Offset.from_strings("1", "log(t)")
    assert offset.evaluate(1.0)[0] == (1.0, 0.0)
    with pytest.raises(ExpressionError, match=r"^expression 'log\(t\)' cannot be evaluated at t=-1.0"):
        offset.evaluate(-1.0)
