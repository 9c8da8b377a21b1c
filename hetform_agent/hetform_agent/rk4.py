"""The classic fourth-order Runge-Kutta step, shared by the plants (model (1)) and the heading ODE (7)."""
from __future__ import annotations

from typing import Callable, Sequence

StageDerivative = Callable[[int, Sequence[float]], Sequence[float]]
"""(stage, y) -> y' at the step's start (stage 0), its midpoint (1) or its end (2)."""


def rk4_step(derivative: StageDerivative, y: Sequence[float], h: float) -> tuple[float, ...]:
    """One classic RK4 step of y' = f(t, y) over h.

    The caller evaluates its time-dependent inputs (disturbances, the desired motion) once per
    stage time and ``derivative`` picks them by stage, so the two midpoint stages share them.

    :param derivative: f at a stage: ``derivative(stage, y)``.
    :param y: the state at the start of the step.
    :param h: step length [s].
    :returns: the state at the end of the step.
    """
    half = 0.5 * h
    k1 = derivative(0, y)
    k2 = derivative(1, [a + half * b for a, b in zip(y, k1)])
    k3 = derivative(1, [a + half * b for a, b in zip(y, k2)])
    k4 = derivative(2, [a + h * b for a, b in zip(y, k3)])
    w = h / 6.0
    return tuple([a + w * (p + 2.0 * (q + r) + s) for a, p, q, r, s in zip(y, k1, k2, k3, k4)])
