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
    k2 = derivative(1, _stage(y, half, k1))
    k3 = derivative(1, _stage(y, half, k2))
    k4 = derivative(2, _stage(y, h, k3))
    w = h / 6.0
    # Plain loops, not comprehensions: on the 1- to 6-element states a comprehension's own
    # function call (Python 3.11) cost more than its arithmetic.
    end = []
    for a, p, q, r, s in zip(y, k1, k2, k3, k4):
        end.append(a + w * (p + 2.0 * (q + r) + s))
    return tuple(end)


def _stage(y: Sequence[float], h: float, k: Sequence[float]) -> list[float]:
    """y + h k, the state a stage evaluates the derivative at."""
    out = []
    for a, b in zip(y, k):
        out.append(a + h * b)
    return out
