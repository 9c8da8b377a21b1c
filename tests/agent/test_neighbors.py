"""Neighbor fusion, Eq. (6), and link bookkeeping (docs/design.md#lost-links) against hand numbers."""
from __future__ import annotations

import math

import pytest

from hetform_agent.neighbors import (
    FusionError,
    FusionTerm,
    LinkBook,
    LinkTimeoutError,
    extrapolate,
    fuse,
)
from hetform_agent.motion import Motion, NeighborSample, RelativePose

HALF_PI = 0.5 * math.pi


def sample(j, t, dx=1.0, dy=0.0, heading=0.0, v_x=0.0, v_y=0.0, omega=0.0, dv_x=0.0, dv_y=0.0):
    return NeighborSample(j, RelativePose(dx, dy, heading), Motion(t, heading, v_x, v_y, omega, dv_x, dv_y, 0.0))


def test_fusion_of_two_neighbors_in_rotated_frames_by_hand():
    # Own heading 90 deg. Neighbor 1 seen at (2, 0) in the body frame: world p1 - pi = (0, 2);
    # with d1 = (-1, 0): (-1, 2). Neighbor 2 at (0, 1): world (-1, 0); d2 = (0, -3): (-1, -3).
    # Weights 1:3 -> 0.25, 0.75: pbar - pi = (-1, -1.75); e_b = R(90)^T (1, 1.75) = (1.75, -1).
    n1 = sample(1, 0.0, dx=2.0, dy=0.0, heading=0.0, v_x=1.0)
    n2 = sample(2, 0.0, dx=0.0, dy=1.0, heading=HALF_PI, v_x=2.0, v_y=0.5, omega=0.4, dv_x=0.1, dv_y=-0.2)
    fusion = fuse(HALF_PI, [FusionTerm(1.0, n1, (-1.0, 0.0), (0.5, 0.0), (0.0, 0.2)),
                            FusionTerm(3.0, n2, (0.0, -3.0), (0.0, 0.0), (0.1, 0.0))])
    assert fusion.e_b == pytest.approx((1.75, -1.0))
    # pbar' = 0.25 ((1, 0) + (0.5, 0)) + 0.75 (-0.5, 2); pbar'' = 0.25 (0, 0.2) + 0.75 ((-0.6, -0.1) + (0.1, 0)).
    assert fusion.pbar_dot == pytest.approx((0.25 * 1.5 - 0.75 * 0.5, 1.5))
    assert fusion.pbar_ddot == pytest.approx((-0.375, 0.05 - 0.075))
    assert fusion.neighbors == (1, 2)
    assert fusion.weights == pytest.approx((0.25, 0.75))


def test_weights_are_renormalised_over_the_neighbors_in_use():
    n5 = sample(5, 0.0, dx=3.0, dy=-1.0)
    alone = fuse(0.0, [FusionTerm(0.6, n5, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))])
    assert alone.weights == (1.0,)
    assert alone.e_b == pytest.approx((-3.0, 1.0))


def test_fusion_needs_a_neighbor():
    with pytest.raises(FusionError):
        fuse(0.0, [])


def test_extrapolation_advances_the_relative_position_with_the_relative_velocity():
    # Own at rest heading 0; j moves along world +x at 1 m/s: after 0.02 s dx grew by 0.02.
    held = sample(1, 1.00, dx=2.0, dy=1.0, heading=0.0, v_x=1.0, omega=0.3)
    now = extrapolate(held, Motion(1.02, 0.0, 0.0, 0.0, 0.0))
    assert (now.t, now.pose.dx, now.pose.dy) == pytest.approx((1.02, 2.02, 1.0))
    assert now.motion.heading == pytest.approx(0.3 * 0.02)
    # Own turning at 1 rad/s in place: over 0.1 s its body frame turned by 0.1 rad, so a still
    # neighbor appears rotated by -0.1 rad.
    still = sample(1, 1.0, dx=2.0, dy=0.0)
    now = extrapolate(still, Motion(1.1, 0.1, 0.0, 0.0, 1.0))
    assert (now.pose.dx, now.pose.dy) == pytest.approx((2.0 * math.cos(0.1), -2.0 * math.sin(0.1)))
    assert now.pose.dtheta == pytest.approx(-0.1)


def test_a_fresh_sample_is_used_as_it_is():
    s = sample(1, 0.5, dx=2.0)
    assert extrapolate(s, Motion(0.5, 1.0, 3.0, 0.0, 2.0)) is s


def own(t):
    return Motion(t, 0.0, 0.0, 0.0, 0.0)


def test_stale_out_of_order_nan_and_unknown_samples_are_rejected_and_counted():
    book = LinkBook([1, 2], link_timeout_s=0.03)
    first = book.update(own(0.0), {1: sample(1, 0.0), 2: sample(2, 0.0)})
    assert (set(first.samples), first.changed, first.rejected) == ({1, 2}, True, 0)
    bad = sample(2, 0.01, dx=math.nan)
    step = book.update(own(0.01), {1: sample(1, 0.0), 2: bad, 7: sample(7, 0.01)})  # 1 stale, 2 NaN, 7 unknown
    assert step.rejected == 3
    assert set(step.samples) == {1, 2} and step.held == (1, 2) and not step.changed
    step = book.update(own(0.02), {1: sample(1, 0.02), 2: sample(2, 0.005)})  # 2: newer than its last accepted (0.0)
    assert step.rejected == 0
    step = book.update(own(0.03), {2: sample(2, 0.004)})  # older than the accepted 0.005
    assert step.rejected == 1
    mismatched = book.update(own(0.04), {1: sample(2, 0.04)})
    assert mismatched.rejected == 1
    assert book.rejected_total == {1: 2, 2: 2, 7: 1}


def test_a_silent_neighbor_is_held_then_dropped_then_taken_back():
    book = LinkBook([1, 2], link_timeout_s=0.03)
    book.update(own(0.0), {1: sample(1, 0.0, v_x=1.0), 2: sample(2, 0.0)})
    for k in (1, 2, 3):  # held up to the timeout, extrapolated with its velocity
        t = 0.01 * k
        step = book.update(own(t), {2: sample(2, t)})
        assert set(step.samples) == {1, 2} and step.held == (1,) and not step.changed
        assert step.samples[1].pose.dx == pytest.approx(1.0 + t)
    step = book.update(own(0.04), {2: sample(2, 0.04)})
    assert set(step.samples) == {2} and step.changed
    step = book.update(own(0.05), {2: sample(2, 0.05)})
    assert set(step.samples) == {2} and not step.changed
    step = book.update(own(0.06), {1: sample(1, 0.06), 2: sample(2, 0.06)})
    assert set(step.samples) == {1, 2} and step.changed and step.held == ()


def test_no_sample_ever_means_no_neighbor_in_use():
    book = LinkBook([3], link_timeout_s=0.03)
    step = book.update(own(0.0), {})
    assert step.samples == {} and step.changed
    with pytest.raises(LinkTimeoutError):
        LinkBook([3], link_timeout_s=-1.0)
