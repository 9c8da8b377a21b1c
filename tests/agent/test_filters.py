"""Filtered numerical derivative: backward-Euler dirty derivative against hand-derived responses."""
from __future__ import annotations

import math

import pytest

from hetform_agent.filters import FilteredDerivative, FilterParameterError


def test_ramp_response_is_a_first_order_lag_to_the_slope():
    # x = a t sampled at h: y_k = (tau y_k-1 + a h)/(tau + h), so y_k = a (1 - r^k), r = tau/(tau + h).
    a, h, tau = 2.5, 0.01, 0.03
    filt = FilteredDerivative(tau)
    assert filt.update(0.0, h) == 0.0
    r = tau / (tau + h)
    for k in range(1, 40):
        assert filt.update(a * k * h, h) == pytest.approx(a * (1.0 - r ** k), rel=1e-12)
    assert filt.value == pytest.approx(a, rel=1e-4)


def test_zero_time_constant_is_the_difference_quotient():
    filt = FilteredDerivative(0.0)
    filt.update(1.0, 0.1)
    assert filt.update(1.3, 0.1) == pytest.approx(3.0)
    assert filt.update(1.2, 0.05) == pytest.approx(-2.0)


def test_sine_is_differentiated_with_the_lag_of_the_filter():
    # Steady state of s/(tau s + 1) at frequency w: amplitude w/sqrt(1 + (w tau)^2).
    w, h, tau = 2.0, 0.001, 0.01
    filt = FilteredDerivative(tau)
    peak = 0.0
    for k in range(6000):
        y = filt.update(math.sin(w * k * h), h)
        if k * h > 3.0:
            peak = max(peak, abs(y))
    assert peak == pytest.approx(w / math.sqrt(1.0 + (w * tau) ** 2), rel=2e-3)


def test_reset_reseats_without_a_kick():
    filt = FilteredDerivative(0.01)
    for k in range(50):
        filt.update(0.5 * k * 0.01, 0.01)
    held = filt.value
    filt.reset()
    # A jump of 10 across the reset is not differentiated: the estimate is held ...
    assert filt.update(10.0, 0.01) == held
    # ... and the next sample is differentiated against the re-seated input.
    assert filt.update(10.0 + 0.005, 0.01) == pytest.approx((0.01 * held + 0.005) / 0.02)


def test_non_positive_period_leaves_the_filter_untouched():
    filt = FilteredDerivative(0.02)
    filt.update(0.0, 0.01)
    y = filt.update(0.1, 0.01)
    assert filt.update(5.0, 0.0) == y
    assert filt.update(0.15, 0.01) == pytest.approx((0.02 * y + 0.05) / 0.03)


@pytest.mark.parametrize("tau", [-0.1, math.nan, math.inf])
def test_bad_time_constant_is_rejected(tau):
    with pytest.raises(FilterParameterError):
        FilteredDerivative(tau)
