"""RK4 integration of a vehicle's physical plant with zero-order-hold inputs and disturbances."""
from __future__ import annotations

import math
from typing import Callable, Sequence, cast

from hetform_agent.rk4 import rk4_step as rk4
from hetform_agent.vehicles import State, Vehicle

MAX_SUBSTEP_S = 0.01
"""Default longest RK4 substep of a plant [s]: one step per 100 Hz period. The fastest rate of
every shipped plant (largest |eigenvalue| of its Jacobian over speeds up to 3 m/s) is at most
16 1/s (robot Eq. (31); vessels 8-10, PVTOL 2), so h |lambda| <= 0.16, far inside RK4's stability
bound (2.8), and the disturbances' sin 20t is sampled 31 times per period
(docs/realtime.md#substeps)."""

DisturbanceFn = Callable[[float], Sequence[float]]
"""t -> (delta_x, delta_y, delta_omega) in the sense of model (1)."""


def _rk4(vehicle: Vehicle, state: Sequence[float], actuators: Sequence[float], h: float,
         d_start: Sequence[float], d_mid: Sequence[float], d_end: Sequence[float]) -> State:
    """One RK4 step of model (1) with the disturbance already evaluated at the stage times."""
    f, disturbances = vehicle.plant_derivative, (d_start, d_mid, d_end)
    return cast(State, rk4(lambda stage, y: f(y, actuators, disturbances[stage]), state, h))


def rk4_step(vehicle: Vehicle, state: Sequence[float], actuators: Sequence[float], t: float, h: float,
             disturbance_fn: DisturbanceFn) -> State:
    """One classic fourth-order Runge-Kutta step of the vehicle's physical plant.

    :param vehicle: the model whose ``plant_derivative`` is integrated.
    :param state: [x, y, theta, v_x, v_y, omega] at t.
    :param actuators: physical inputs, held constant over the step (zero-order hold).
    :param t: start time [s].
    :param h: step length [s].
    :param disturbance_fn: the disturbance of model (1) as a function of time, evaluated at
        the stage times t, t + h/2, t + h.
    :returns: the state at t + h.
    """
    return _rk4(vehicle, state, actuators, h, disturbance_fn(t), disturbance_fn(t + 0.5 * h),
                disturbance_fn(t + h))


def substep_count(period: float, max_substep_s: float) -> int:
    """The number of equal substeps of at most max_substep_s that make up one period.

    :param period: the interval to split [s], > 0.
    :param max_substep_s: the longest allowed substep [s], > 0.
    :returns: at least 1.
    """
    # The tolerance keeps 0.01 / 0.001 = 10.000000000000002 from becoming 11 substeps.
    return max(1, math.ceil(period / max_substep_s - 1e-9))


def integrate(vehicle: Vehicle, state: Sequence[float], actuators: Sequence[float], t0: float,
              period: float, disturbance_fn: DisturbanceFn, max_substep_s: float = MAX_SUBSTEP_S) -> State:
    """Integrate the plant over one control period with equal RK4 substeps <= max_substep_s.

    The substep boundaries are t0 + k * period / n, so the disturbance evaluated at the end of
    one substep is reused at the start of the next.

    :param vehicle: the model whose ``plant_derivative`` is integrated.
    :param state: [x, y, theta, v_x, v_y, omega] at t0.
    :param actuators: physical inputs, held over the whole period (zero-order hold).
    :param t0: start time [s].
    :param period: length of the control period [s].
    :param disturbance_fn: the disturbance of model (1) as a function of time.
    :param max_substep_s: the longest RK4 substep [s].
    :returns: the state at t0 + period.
    """
    n = substep_count(period, max_substep_s)
    h = period / n
    t_start = t0
    d_start = disturbance_fn(t_start)
    for k in range(1, n + 1):
        t_end = t0 + k * h
        d_end = disturbance_fn(t_end)
        state = _rk4(vehicle, state, actuators, h, d_start, disturbance_fn(0.5 * (t_start + t_end)), d_end)
        t_start, d_start = t_end, d_end
    return cast(State, state)  # n >= 1: the last _rk4 step's State
