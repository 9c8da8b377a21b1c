"""Safe expression evaluator: values, symbolic derivatives, texts and the rejected corpus."""
from __future__ import annotations

import math
import timeit

import numpy as np
import pytest

from hetform_agent.expression import (
    MAX_LENGTH,
    Expression,
    ExpressionError,
    affine_text,
    format_number,
)

# (text, f(t), f'(t)) derived by hand.
CASES = [
    ("0.25*sin(t) + 0.5*sin(20*t)", lambda t: 0.25 * math.sin(t) + 0.5 * math.sin(20 * t),
     lambda t: 0.25 * math.cos(t) + 10 * math.cos(20 * t)),
    ("t/12 - 10", lambda t: t / 12 - 10, lambda t: 1 / 12),
    ("3*cos(0.5*t + pi/2)", lambda t: 3 * math.cos(0.5 * t + math.pi / 2),
     lambda t: -1.5 * math.sin(0.5 * t + math.pi / 2)),
    ("-t**2", lambda t: -t * t, lambda t: -2 * t),
    ("(-t)**3", lambda t: -t ** 3, lambda t: -3 * t * t),
    ("2**-t", lambda t: 2 ** -t, lambda t: -math.log(2) * 2 ** -t),
    ("e**(2*t)", lambda t: math.exp(2 * t), lambda t: 2 * math.exp(2 * t)),
    ("t**t", lambda t: t ** t, lambda t: t ** t * (math.log(t) + 1)),
    ("exp(-t/2)*tanh(3*t)", lambda t: math.exp(-t / 2) * math.tanh(3 * t),
     lambda t: -0.5 * math.exp(-t / 2) * math.tanh(3 * t)
     + 3 * math.exp(-t / 2) * (1 - math.tanh(3 * t) ** 2)),
    ("log(1 + t**2)", lambda t: math.log(1 + t * t), lambda t: 2 * t / (1 + t * t)),
    ("sqrt(1 + t)", lambda t: math.sqrt(1 + t), lambda t: 0.5 / math.sqrt(1 + t)),
    ("tan(t/4)", lambda t: math.tan(t / 4), lambda t: 0.25 / math.cos(t / 4) ** 2),
    ("1/(1 + t)", lambda t: 1 / (1 + t), lambda t: -1 / (1 + t) ** 2),
    ("abs(t - 1)", lambda t: abs(t - 1), lambda t: math.copysign(1.0, t - 1)),
    ("min(t, 1)", lambda t: min(t, 1), lambda t: 1.0 if t < 1 else 0.0),
    ("max(sin(t), 0.5, -t)", lambda t: max(math.sin(t), 0.5, -t),
     lambda t: math.cos(t) if math.sin(t) > 0.5 else 0.0),
    ("+t - -2", lambda t: t + 2, lambda t: 1.0),
]
TIMES = [0.3, 0.7, 1.9, 2.6]  # positive and away from every kink of the cases above


@pytest.mark.parametrize("text,f,df", CASES, ids=[c[0] for c in CASES])
def test_value_and_derivative_match_hand_results(text, f, df):
    expr = Expression.parse(text)
    derivative = expr.derivative()
    for t in TIMES:
        assert expr.value(t) == pytest.approx(f(t), rel=1e-12, abs=1e-12)
        assert derivative.value(t) == pytest.approx(df(t), rel=1e-10, abs=1e-12)


@pytest.mark.parametrize("text", [c[0] for c in CASES])
def test_derivatives_match_finite_differences_up_to_third_order(text):
    h = 1e-5
    expr = Expression.parse(text)
    for _ in range(3):
        derivative = expr.derivative()
        for t in TIMES:
            central = (expr.value(t + h) - expr.value(t - h)) / (2 * h)
            assert derivative.value(t) == pytest.approx(central, rel=1e-5, abs=1e-5)
        expr = derivative


@pytest.mark.parametrize("text", [c[0] for c in CASES])
def test_text_reparses_to_the_same_function(text):
    expr = Expression.parse(text)
    for e in (expr, expr.derivative(), expr.derivative().derivative()):
        again = Expression.parse(e.text)
        assert again == e
        assert again.text == e.text
        assert [again.value(t) for t in TIMES] == [e.value(t) for t in TIMES]


def test_numpy_arrays_are_evaluated_elementwise():
    times = np.linspace(0.1, 3.0, 7).reshape(7, 1)
    for text, f, _ in CASES:
        values = Expression.parse(text).value(times)
        assert values.shape == times.shape
        np.testing.assert_allclose(values.ravel(), [f(t) for t in times.ravel()], rtol=1e-12, atol=1e-12)


def test_constant_on_an_array_broadcasts_and_is_constant():
    expr = Expression.parse("2*pi")
    assert expr.is_constant
    assert not Expression.parse("0*t").is_constant
    np.testing.assert_array_equal(expr.value(np.zeros(3)), np.full(3, 2 * math.pi))
    assert expr.derivative().is_constant
    assert expr.derivative().value(5.0) == 0.0


def test_array_outside_domain_gives_nan_but_scalar_raises():
    expr = Expression.parse("log(t)")
    values = expr.value(np.array([-1.0, 1.0]))
    assert math.isnan(values[0]) and values[1] == 0.0
    with pytest.raises(ExpressionError, match="cannot be evaluated at t=-1.0"):
        expr.value(-1.0)
    with pytest.raises(ExpressionError, match="cannot be evaluated"):
        Expression.parse("1/t").value(0.0)
    with pytest.raises(ExpressionError, match="cannot be evaluated"):
        Expression.parse("t**0.5").value(-4.0)  # math.pow: no complex results


def test_repeated_derivatives_stay_small():
    expr = Expression.parse("0.25*sin(t) + 0.5*sin(20*t)")
    texts = []
    for _ in range(4):
        expr = expr.derivative()
        texts.append(expr.text)
    assert texts == [
        "0.25*cos(t) + 10*cos(20*t)",
        "-0.25*sin(t) - 200*sin(20*t)",
        "-0.25*cos(t) - 4000*cos(20*t)",
        "0.25*sin(t) + 80000*sin(20*t)",
    ]
    assert Expression.parse("t/12 - 10").derivative().derivative().text == "0"


def test_piecewise_derivatives_at_the_kinks():
    assert Expression.parse("abs(t)").derivative().value(0.0) == 0.0
    assert Expression.parse("abs(t)").derivative().value(-2.0) == -1.0
    # At a tie min/max take the mean of the one-sided derivatives.
    assert Expression.parse("max(t, 0)").derivative().value(0.0) == 0.5
    assert Expression.parse("min(2*t, t)").derivative().value(0.0) == 1.5
    assert Expression.parse("abs(t)").derivative().derivative().value(1.0) == 0.0


def test_constants_and_equality():
    assert Expression.parse("pi").value(0.0) == math.pi
    assert Expression.parse("e").value(0.0) == math.e
    assert Expression.parse(" t + 1 ") == Expression.parse("t+1")
    assert Expression.constant(2.5).value(7.0) == 2.5
    assert hash(Expression.parse("sin(t)")) == hash(Expression.parse("sin( t )"))
    with pytest.raises(ExpressionError, match="not finite"):
        Expression.constant(math.inf)


def test_text_builders():
    assert format_number(2.0) == "2"
    assert format_number(-0.5) == "-0.5"
    assert affine_text(-10.0, 1 / 12) == "0.08333333333333333*t - 10"
    assert affine_text(0.0, -1.0) == "-t"
    assert affine_text(3.0, 0.0) == "3"
    assert Expression.parse(affine_text(-10.0, 1 / 12)).value(12.0) == pytest.approx(-9.0)
    with pytest.raises(ExpressionError, match="not finite"):
        format_number(math.nan)


REJECTED = [
    ("__import__('os')", "function call to '__import__' is not allowed"),
    ("t.__class__", "attribute access is not allowed"),
    ("os.system('x')", "attribute access is not allowed"),
    ("[t]", "lists are not allowed"),
    ("(t, 1)", "tuples are not allowed"),
    ("{t: 1}", "dicts are not allowed"),
    ("lambda: 1", "lambda functions are not allowed"),
    ("x", "name 'x' is not allowed (allowed: t, pi, e)"),
    ('"s"', "strings are not allowed"),
    ("f'{t}'", "strings are not allowed"),
    ("t if t else 1", "conditional expressions are not allowed"),
    ("sin()", "sin() takes exactly 1 argument, got 0"),
    ("sin(t, t)", "sin() takes exactly 1 argument, got 2"),
    ("max(t)", "max() takes at least 2 arguments, got 1"),
    ("sin(x=t)", "keyword arguments are not allowed"),
    ("sin", "function 'sin' must be called"),
    ("1e999", "not finite"),
    ("10**400", "constant '10**400' cannot be evaluated"),
    ("1/0", "constant '1/0' cannot be evaluated"),
    ("t ** ", "syntax error at the end"),
    ("t +* 2", "syntax error at column 4"),
    ("sin(t", "syntax error"),
    ("exec('1')", "function call to 'exec' is not allowed"),
    ("(t).real", "attribute access is not allowed"),
    ("t[0]", "subscripts are not allowed"),
    ("[i for i in t]", "comprehensions are not allowed"),
    ("t < 1", "comparisons are not allowed"),
    ("t and 1", "'and'/'or' are not allowed"),
    ("t // 2", "operator '//' is not allowed"),
    ("t % 2", "operator '%' is not allowed"),
    ("not t", "operator 'not' is not allowed"),
    ("True", "boolean constants are not allowed"),
    ("2j", "complex numbers are not allowed"),
    ("(y := 1)", "assignment expressions are not allowed"),
    ("", "expression is empty"),
    ("t" + "+t" * (MAX_LENGTH // 2), f"at most {MAX_LENGTH}"),
    ("t" + "+t" * 150, "nested too deeply"),
    ("-" * 500 + "t", "nested too deeply"),
    ("(" * 300 + "t" + ")" * 300, "syntax error"),
]


@pytest.mark.parametrize("text,fragment", REJECTED, ids=[r[0][:30] for r in REJECTED])
def test_rejected_inputs_have_a_one_line_message(text, fragment):
    with pytest.raises(ExpressionError) as info:
        Expression.parse(text)
    message = str(info.value)
    assert fragment in message
    assert "\n" not in message
    assert len(message) < 250


def test_non_string_input_is_rejected():
    with pytest.raises(ExpressionError, match="must be a string"):
        Expression.parse(1.5)  # type: ignore[arg-type]


def test_message_quotes_the_text():
    with pytest.raises(ExpressionError, match=r"^expression '__import__\('os'\)': function call"):
        Expression.parse("__import__('os')")


def test_scalar_evaluation_is_fast():
    expr = Expression.parse("0.25*sin(t) + 0.5*sin(20*t)")
    n = 20000
    seconds = min(timeit.repeat(lambda: expr.value(0.3), number=n, repeat=3)) / n
    assert seconds < 5e-6  # about 0.4 us measured; a loose bound for a loaded machine


@pytest.mark.parametrize("text,f", [
    ("sin(0.5*t - 0.0676)", lambda t: math.sin(0.5 * t - 0.0676)),
    ("cos(0.5*t + 1.25)", lambda t: math.cos(0.5 * t + 1.25)),
    ("sin(20*t)", lambda t: math.sin(20 * t)),
    ("tanh(-2*t)", lambda t: math.tanh(-2 * t)),
])
def test_a_function_of_an_affine_argument_is_bit_identical_to_python(text, f):
    # One closure evaluates fn(a*t + b); it must round exactly as the nested operations do.
    expr = Expression.parse(text)
    for t in TIMES + [1e-3, 123.456]:
        assert expr.value(t) == f(t)
        assert expr.float_fn(t) == f(t)
