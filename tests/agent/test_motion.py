"""The measurement records (motion.py): body <-> world motion by hand, a sample's stamp and finiteness."""
from __future__ import annotations

import math

import pytest

from hetform_agent.motion import Motion, NeighborSample, RelativePose, with_world_motion, world_motion

HALF_PI = 0.5 * math.pi
# Heading 90 deg: body x is world +y. v = (2, 0.5) -> world (-0.5, 2); body acceleration
# (dv_x - omega v_y, dv_y + omega v_x) = (0.1 - 0.2, -0.2 + 0.8) = (-0.1, 0.6) -> world (-0.6, -0.1).
TURNING = Motion(3.0, HALF_PI, 2.0, 0.5, 0.4, 0.1, -0.2, 0.7)


def test_world_motion_by_hand():
    pdot, pddot = world_motion(TURNING)
    assert pdot == pytest.approx((-0.5, 2.0))
    assert pddot == pytest.approx((-0.6, -0.1))


def test_with_world_motion_by_hand_keeps_time_heading_and_rates():
    still = Motion(3.0, HALF_PI, 0.0, 0.0, 0.4, 0.0, 0.0, 0.7)
    moved = with_world_motion(still, (-0.5, 2.0), (-0.6, -0.1))
    assert (moved.t, moved.heading, moved.omega, moved.domega) == (3.0, HALF_PI, 0.4, 0.7)
    assert (moved.v_x, moved.v_y, moved.dv_x, moved.dv_y) == pytest.approx((2.0, 0.5, 0.1, -0.2))


@pytest.mark.parametrize("heading", [-2.5, 0.0, 0.3, 3.1])
def test_with_world_motion_inverts_world_motion(heading):
    motion = TURNING._replace(heading=heading)
    back = with_world_motion(motion, *world_motion(motion))
    assert back == pytest.approx(motion, abs=1e-15)


def test_a_motion_at_rest_needs_no_accelerations():
    assert Motion(1.0, 0.2, 0.0, 0.0, 0.0) == (1.0, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def test_a_neighbor_sample_is_stamped_with_its_motion_and_finite_in_every_number():
    sample = NeighborSample(4, RelativePose(1.0, -2.0, 0.5), TURNING)
    assert sample.t == 3.0 and sample.is_finite()
    assert not sample._replace(pose=RelativePose(1.0, math.nan, 0.5)).is_finite()
    assert not sample._replace(motion=TURNING._replace(domega=math.inf)).is_finite()
    assert not sample._replace(motion=TURNING._replace(t=math.nan)).is_finite()
