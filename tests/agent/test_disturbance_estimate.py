"""One-step disturbance estimate (docs/design.md#disturbance-estimate), alone and with the implicit term
on z' = u + d(t)."""
from __future__ import annotations

import math

import pytest

from hetform_agent.disturbance_estimate import DisturbanceEstimate, EstimateParameterError
from hetform_agent.switching import implicit_switch, predicted


def _exact_step(z: float, drift: float, u: float, h: float, d_integral: float) -> float:
    """z' = a + u + d over one period with a, u held: z + h (a + u) + integral of d."""
    return z + h * (drift + u) + d_integral


def test_constant_disturbance_is_recovered_after_one_period():
    est, h, d = DisturbanceEstimate(), 0.01, 0.37
    z, drift, u = 0.2, -0.1, 0.5
    assert est.update(z, h) == 0.0  # no previous sample: dhat starts at 0
    est.applied(z, drift, u)
    z = _exact_step(z, drift, u, h, h * d)
    assert est.update(z, h) == pytest.approx(d, rel=1e-12)


def test_low_pass_gives_a_first_order_response():
    # dhat_k = dhat_k-1 + h/(tau + h) (raw - dhat_k-1): a step of d reaches d (1 - r^k), r = tau/(tau + h).
    tau, h, d = 0.05, 0.01, 1.0
    est = DisturbanceEstimate(tau)
    z, u = 0.0, -0.2
    est.update(z, h)
    est.applied(z, 0.0, u)
    r = tau / (tau + h)
    for k in range(1, 20):
        z = _exact_step(z, 0.0, u, h, h * d)
        assert est.update(z, h) == pytest.approx(d * (1.0 - r ** k), rel=1e-9)
        est.applied(z, 0.0, u)


def test_hold_keeps_the_estimate_across_a_jump_and_reset_restarts():
    est, h = DisturbanceEstimate(), 0.01
    est.update(0.0, h)
    est.applied(0.0, 0.0, 0.0)
    held = est.update(0.002, h)  # 0.2
    est.applied(0.002, 0.0, 0.0)
    est.hold()
    assert est.update(5.0, h) == held  # a link change moved z by 5: not a disturbance
    est.applied(5.0, 0.0, 0.0)
    assert est.update(5.003, h) == pytest.approx(0.3)
    est.reset()
    assert est.value == 0.0 and est.update(1.0, h) == 0.0


def test_the_applied_input_not_the_requested_one_is_subtracted():
    # Anti-windup: with the input clipped to u_applied the estimate still sees only the disturbance.
    est, h, d = DisturbanceEstimate(), 0.01, -0.4
    est.update(0.0, h)
    u_requested, u_applied = 25.0, 4.0
    est.applied(0.0, 0.0, u_applied)
    z = _exact_step(0.0, 0.0, u_applied, h, h * d)
    assert est.update(z, h) == pytest.approx(d)
    assert u_requested != u_applied


@pytest.mark.parametrize("tau", [-0.01, math.nan, math.inf])
def test_bad_low_pass_is_rejected(tau):
    with pytest.raises(EstimateParameterError):
        DisturbanceEstimate(tau)


def _residual(h: float, estimate: bool) -> float:
    """max |z| over [3, 5] s on z' = u + d(t), u = -dhat - k proj(z / (k h)), d = 0.5 sin 3t + 0.25 sin t."""
    k = 3.0
    est = DisturbanceEstimate()
    z = 0.4
    worst = 0.0
    steps = round(5.0 / h)
    for n in range(steps):
        t = n * h
        dhat = est.update(z, h) if estimate else 0.0
        u = -dhat - implicit_switch(predicted(z, 0.0, h), k, h)
        est.applied(z, 0.0, u)
        integral = (-0.5 / 3.0 * (math.cos(3.0 * (t + h)) - math.cos(3.0 * t))
                    - 0.25 * (math.cos(t + h) - math.cos(t)))
        z = _exact_step(z, 0.0, u, h, integral)
        if t + h >= 3.0:
            worst = max(worst, abs(z))
    return worst


def test_implicit_law_with_the_estimate_leaves_a_residual_of_order_h_squared():
    coarse, fine = _residual(0.01, True), _residual(0.005, True)
    # z_k+1 = h (dbar_k - dbar_k-1) ~ h^2 d': max |d'| = 1.75, so about 1.75 h^2.
    assert coarse < 2.0 * 0.01 ** 2
    assert 3.5 < coarse / fine < 4.5


def test_without_the_estimate_the_residual_is_of_order_h():
    coarse, fine = _residual(0.01, False), _residual(0.005, False)
    # z_k+1 = h dbar_k: about h max |d| over the window.
    d_max = max(abs(0.5 * math.sin(3.0 * t) + 0.25 * math.sin(t)) for t in (3.0 + n * 1e-3 for n in range(2001)))
    assert coarse == pytest.approx(0.01 * d_max, rel=0.02)
    assert 1.8 < coarse / fine < 2.2
