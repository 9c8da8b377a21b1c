"""Sampled switching terms: the paper's tanh(./phi) and the implicit projected term
(docs/design.md#implicit-switching)."""
from __future__ import annotations

import math

import pytest

from hetform_agent.switching import SwitchingError, implicit_switch, predicted, proj, switch


def test_proj_clamps_to_the_unit_interval():
    assert [proj(x) for x in (-3.0, -1.0, -0.25, 0.0, 0.5, 1.0, 7.0)] == [-1.0, -1.0, -0.25, 0.0, 0.5, 1.0, 1.0]


def test_implicit_term_is_zp_over_h_inside_the_layer_and_k_outside():
    k, h = 3.0, 0.01  # layer |zp| <= k h = 0.03
    assert implicit_switch(0.012, k, h) == pytest.approx(1.2)
    assert implicit_switch(-0.03, k, h) == pytest.approx(-3.0)
    assert implicit_switch(0.5, k, h) == 3.0
    assert implicit_switch(-0.031, k, h) == -3.0


def test_predicted_value_adds_one_period_of_drift():
    # z1 of Eq. (14) drifts with omega z2: zp = z1 + h omega z2.
    assert predicted(0.02, 0.5 * -0.4, 0.01) == pytest.approx(0.02 - 0.002)


def test_switch_selects_tanh_or_the_implicit_term():
    assert switch("tanh", 0.02, 99.0, 3.0, 0.05, 0.01) == pytest.approx(3.0 * math.tanh(0.4))
    assert switch("implicit", 0.01, 0.5, 3.0, 0.05, 0.01) == pytest.approx((0.01 + 0.005) / 0.01)


def test_inside_the_layer_one_step_lands_on_zero():
    # z' = a + u (no disturbance), exact over a period with u held: z_next = z + h (a + u) = 0.
    h, k, z, a = 0.01, 3.0, 0.015, -0.4
    u = -implicit_switch(predicted(z, a, h), k, h)
    assert z + h * (a + u) == pytest.approx(0.0, abs=1e-15)


def test_reaching_under_a_bounded_disturbance_without_chatter():
    # z' = u + d with |d| <= 0.75 < k = 3: z reaches the layer at a rate >= k - |d| and then stays
    # within h max|d| of zero, never jumping across it by more (tanh with h k / phi > 2 would).
    h, k, z = 0.01, 3.0, 1.0
    trace = []
    for n in range(200):
        t = n * h
        d_integral = -0.75 / 20.0 * (math.cos(20.0 * (t + h)) - math.cos(20.0 * t))
        z += h * -implicit_switch(z, k, h) + d_integral
        trace.append(z)
    reached = next(n for n, value in enumerate(trace) if abs(value) <= 0.75 * h)
    assert reached <= math.ceil(1.0 / ((k - 0.75) * h)) + 1
    assert all(abs(value) <= 0.75 * h + 1e-12 for value in trace[reached:])


def test_bad_arguments_are_rejected():
    with pytest.raises(SwitchingError):
        implicit_switch(0.1, 0.0, 0.01)
    with pytest.raises(SwitchingError):
        implicit_switch(0.1, 3.0, 0.0)
    with pytest.raises(SwitchingError, match="switching must be one of tanh, implicit"):
        switch("sign", 0.1, 0.0, 3.0, 0.05, 0.01)


def test_a_longer_horizon_removes_the_predicted_error_at_rate_one_over_n_h():
    # Inside the layer u = -zp / (n h): on z' = u the error shrinks by (1 - 1/n) per period.
    h, k, n, z = 0.01, 3.0, 4.0, 0.02
    for _ in range(5):
        u = -switch("implicit", z, 0.0, k, 0.05, h, n)
        z_next = z + h * u
        assert z_next == pytest.approx(z * (1.0 - 1.0 / n))
        z = z_next
