"""The shared RK4 step against hand-derived cases."""
from __future__ import annotations

import pytest

from hetform_agent.rk4 import rk4_step


def test_linear_ode_gives_the_fourth_order_taylor_polynomial():
    # y' = y: RK4's step is exactly 1 + h + h^2/2 + h^3/6 + h^4/24 times y.
    h = 0.1
    (y,) = rk4_step(lambda stage, y: (y[0],), (2.0,), h)
    assert y == pytest.approx(2.0 * (1 + h + h**2 / 2 + h**3 / 6 + h**4 / 24), rel=1e-15)


def test_stage_inputs_integrate_a_quadratic_exactly():
    # y' = tau^2 with tau = 0, h/2, h at stages 0, 1, 2: Simpson's rule, exact for a quadratic: h^3 / 3.
    h = 0.3
    times = (0.0, 0.5 * h, h)
    (y,) = rk4_step(lambda stage, y: (times[stage] ** 2,), (1.0,), h)
    assert y == pytest.approx(1.0 + h**3 / 3, rel=1e-15)


def test_the_stages_are_start_midpoint_midpoint_end():
    seen = []
    rk4_step(lambda stage, y: seen.append(stage) or (0.0, 0.0), (0.0, 1.0), 0.01)
    assert seen == [0, 1, 1, 2]


def test_a_second_order_system_as_two_states():
    # theta'' = -theta (harmonic oscillator), state (theta, omega): energy is kept to O(h^5) per step.
    state = (1.0, 0.0)
    h = 0.01
    for _ in range(628):
        state = rk4_step(lambda stage, y: (y[1], -y[0]), state, h)
    assert state[0] ** 2 + state[1] ** 2 == pytest.approx(1.0, abs=1e-9)
