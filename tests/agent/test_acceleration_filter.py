"""Neighbor acceleration low-pass (tracking loop) with the complementary velocity blend, world frame."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hetform_agent.acceleration_filter import AccelerationFilterError, AccelerationLowPass
from hetform_agent.motion import Motion, NeighborSample, RelativePose, with_world_motion, world_motion


def _sample(t: float, velocity: tuple[float, float], acceleration: tuple[float, float], heading: float = 0.7,
            omega: float = 0.3, j: int = 2) -> NeighborSample:
    """A sample of neighbor j whose world velocity and acceleration are the given ones."""
    motion = with_world_motion(Motion(t, heading, 0.0, 0.0, omega, 0.0, 0.0, 0.4), velocity, acceleration)
    return NeighborSample(j, RelativePose(1.5, -0.5, 0.2), motion)


def test_zero_time_constant_passes_the_samples_through():
    sample = _sample(0.0, (1.0, 2.0), (0.1, -0.3))
    assert AccelerationLowPass(0.0).filter({2: sample}, 0.01) == {2: sample}


def test_uniform_acceleration_passes_unchanged():
    # v = v0 + a t with a constant: the low-pass holds a, the blend predicts v exactly.
    filt, h, a = AccelerationLowPass(0.1), 0.01, (0.4, -0.25)
    for k in range(30):
        t = k * h
        v = (1.0 + a[0] * t, -0.5 + a[1] * t)
        (out,) = filt.filter({2: _sample(t, v, a, heading=0.1 * k)}, h).values()
        velocity, acceleration = world_motion(out.motion)
        assert velocity == pytest.approx(v, abs=1e-12) and acceleration == pytest.approx(a, abs=1e-12)


def test_a_steadily_changing_acceleration_is_followed_without_lag():
    # The tracking loop has two integrators: for a = a0 + J t the error dies out (critically
    # damped, time constant tau), and the velocity blend integrates a_f (trapezoid, exact for linear a).
    tau, h = 0.1, 0.01
    filt = AccelerationLowPass(tau)
    a0, jerk, v0 = (0.3, -0.2), (0.5, 0.25), (1.0, 0.5)
    errors = []
    for k in range(300):
        t = k * h
        a = (a0[0] + jerk[0] * t, a0[1] + jerk[1] * t)
        v = (v0[0] + a0[0] * t + 0.5 * jerk[0] * t * t, v0[1] + a0[1] * t + 0.5 * jerk[1] * t * t)
        (out,) = filt.filter({2: _sample(t, v, a)}, h).values()
        velocity, acceleration = world_motion(out.motion)
        errors.append((math.dist(acceleration, a), math.dist(velocity, v)))
    assert max(e for e, _ in errors[:20]) > 1e-3  # it started without the jerk ...
    assert errors[-1][0] < 1e-6 and errors[-1][1] < 1e-6  # ... and ends on the ramp exactly


def test_white_acceleration_noise_keeps_five_h_over_four_tau_of_its_variance():
    # a_f = (1 + 2 tau s) / (1 + tau s)^2 a: noise bandwidth 5 / (4 tau), so variance x 5 h / (4 tau).
    tau, h, sigma = 0.1, 0.01, 0.05
    rng = np.random.default_rng(5)
    filt = AccelerationLowPass(tau)
    out = []
    for k in range(8000):
        a = (sigma * rng.standard_normal(), sigma * rng.standard_normal())
        (sample,) = filt.filter({2: _sample(k * h, (1.0, 0.0), a)}, h).values()
        out.append(world_motion(sample.motion)[1])
    spread = np.std(np.array(out[100:]), axis=0)
    assert spread == pytest.approx([sigma * math.sqrt(5.0 * h / (4.0 * tau))] * 2, rel=0.15)


def test_white_velocity_noise_is_attenuated_by_the_blend():
    # With a = 0 the blend is v_f <- v_f + g (v - v_f): variance g / (2 - g) of the input's.
    tau, h, sigma = 0.1, 0.01, 0.01
    g = h / (tau + h)
    rng = np.random.default_rng(3)
    filt = AccelerationLowPass(tau)
    out = []
    for k in range(8000):
        v = (1.0 + sigma * rng.standard_normal(), sigma * rng.standard_normal())
        (sample,) = filt.filter({2: _sample(k * h, v, (0.0, 0.0))}, h).values()
        out.append(world_motion(sample.motion)[0])
    spread = np.std(np.array(out[100:]), axis=0)
    assert spread == pytest.approx([sigma * math.sqrt(g / (2.0 - g))] * 2, rel=0.1)


def test_pose_heading_and_rates_are_untouched():
    filt = AccelerationLowPass(0.1)
    filt.filter({2: _sample(0.0, (1.0, 0.0), (0.0, 0.0))}, 0.01)
    raw = _sample(0.01, (1.2, 0.1), (3.0, 1.0))
    (out,) = filt.filter({2: raw}, 0.01).values()
    assert (out.id, out.t, out.pose, out.motion.heading, out.motion.omega, out.motion.domega) == (
        raw.id, raw.t, raw.pose, raw.motion.heading, raw.motion.omega, raw.motion.domega)
    assert (out.motion.v_x, out.motion.dv_x) != (raw.motion.v_x, raw.motion.dv_x)


def test_a_dropped_neighbor_is_forgotten_and_restarts_fresh():
    filt, h = AccelerationLowPass(0.1), 0.01
    filt.filter({2: _sample(0.0, (1.0, 0.0), (0.0, 0.0))}, h)
    filt.filter({2: _sample(h, (1.0, 0.0), (5.0, 0.0))}, h)
    assert filt.filter({}, h) == {}
    back = _sample(3 * h, (0.5, 0.5), (5.0, 0.0))
    (out,) = filt.filter({2: back}, h).values()
    for filtered, raw in zip(world_motion(out.motion), world_motion(back.motion)):
        assert filtered == pytest.approx(raw, abs=1e-12)


@pytest.mark.parametrize("tau", [-0.1, math.nan, math.inf])
def test_bad_time_constant_is_rejected(tau):
    with pytest.raises(AccelerationFilterError):
        AccelerationLowPass(tau)
