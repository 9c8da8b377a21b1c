"""Leader reference paths, their derivatives and their body-motion representation."""
from __future__ import annotations

import math

import pytest

from hetform_agent.expression import Expression
from hetform_agent.paths import (
    REFERENCE_ID,
    ExpressionPath,
    PathError,
    WaypointPath,
    circle_path,
    line_path,
    make_path,
    reference_motion,
    reference_sample,
    sine_path,
    wrap_angle,
)

TIMES = (0.0, 0.4, 1.7, 5.2)


def _approx(vec, abs=1e-12):  # noqa: A002
    return pytest.approx(vec, abs=abs)


def test_line_closed_form():
    path = line_path(2.0, heading=math.pi / 6, start=(1.0, -1.0))
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    for t in TIMES:
        assert path.position(t) == _approx((1 + 2 * c * t, -1 + 2 * s * t))
        assert path.velocity(t) == _approx((2 * c, 2 * s))
        assert path.acceleration(t) == (0.0, 0.0)
        assert path.jerk(t) == (0.0, 0.0)


def test_sine_closed_form():
    path = sine_path(amplitude=2.0, frequency=0.5, speed=1.5)
    for t in TIMES:
        assert path.position(t) == _approx((1.5 * t, 2 * math.sin(0.5 * t)))
        assert path.velocity(t) == _approx((1.5, math.cos(0.5 * t)))
        assert path.acceleration(t) == _approx((0.0, -0.5 * math.sin(0.5 * t)))
        assert path.jerk(t) == _approx((0.0, -0.25 * math.cos(0.5 * t)))
    assert sine_path().x.text == "t" and sine_path().y.text == "sin(t)"


def test_circle_closed_form():
    path = circle_path(2.0, 0.5, center=(1.0, -3.0), phase=0.3)
    for t in TIMES:
        a = 0.5 * t + 0.3
        assert path.position(t) == _approx((1 + 2 * math.cos(a), -3 + 2 * math.sin(a)))
        assert path.velocity(t) == _approx((-math.sin(a), math.cos(a)))
        assert path.acceleration(t) == _approx((-0.5 * math.cos(a), -0.5 * math.sin(a)))
        assert path.jerk(t) == _approx((0.25 * math.sin(a), -0.25 * math.cos(a)))


POINTS = ((0.0, 0.0), (3.0, 4.0), (3.0, 0.0), (-1.0, 1.0))


def test_waypoints_pass_through_each_point_at_rest():
    path = WaypointPath(POINTS, speed=2.0)
    lengths = [5.0, 4.0, math.hypot(4.0, 1.0)]
    t = 0.0
    for k, point in enumerate(POINTS):
        assert path.position(t) == _approx(point)
        assert path.velocity(t) == _approx((0.0, 0.0))
        assert path.acceleration(t) == _approx((0.0, 0.0))
        if k < len(lengths):
            t += lengths[k] / 2.0
    assert path.duration == pytest.approx(t)
    assert path.position(path.duration + 10.0) == POINTS[-1]
    assert path.velocity(path.duration + 10.0) == (0.0, 0.0)
    assert path.jerk(path.duration + 10.0) == (0.0, 0.0)
    assert path.position(-1.0) == POINTS[0]


def test_waypoint_mean_speed_and_midpoint():
    path = WaypointPath(((0.0, 0.0), (4.0, 0.0)), speed=2.0)
    # Minimum-jerk timing: half way at half time, peak speed 1.875 times the mean.
    assert path.position(1.0) == _approx((2.0, 0.0))
    assert path.velocity(1.0) == _approx((3.75, 0.0))


def test_waypoint_derivatives_match_finite_differences():
    path = WaypointPath(POINTS, speed=2.0)
    h = 1e-6
    for t in (0.3, 1.1, 2.9, 4.2, 5.9):
        for lower, higher in ((path.position, path.velocity), (path.velocity, path.acceleration),
                              (path.acceleration, path.jerk)):
            minus, plus = lower(t - h), lower(t + h)
            central = ((plus[0] - minus[0]) / (2 * h), (plus[1] - minus[1]) / (2 * h))
            assert higher(t) == pytest.approx(central, rel=1e-5, abs=1e-5)


def test_waypoint_velocity_and_acceleration_are_continuous_at_joins():
    path = WaypointPath(POINTS, speed=2.0)
    eps = 1e-7
    for join in (2.5, 4.5):
        for f in (path.position, path.velocity, path.acceleration):
            before, after = f(join - eps), f(join + eps)
            assert before == pytest.approx(after, abs=1e-5)


def test_expression_path_derivatives():
    path = ExpressionPath(Expression.parse("t**3"), Expression.parse("exp(t)"))
    assert path.velocity(2.0) == _approx((12.0, math.exp(2.0)))
    assert path.acceleration(2.0) == _approx((12.0, math.exp(2.0)))
    assert path.jerk(2.0) == _approx((6.0, math.exp(2.0)))


def test_make_path_expression_and_waypoints():
    path = make_path("expression", x="t", y="sin(t)", waypoints=[], speed=None)
    assert path.position(1.0) == _approx((1.0, math.sin(1.0)))
    path = make_path("waypoints", waypoints=[0.0, 0.0, 3.0, 4.0], speed=1.0, x="", y="")
    assert isinstance(path, WaypointPath)
    assert path.points == ((0.0, 0.0), (3.0, 4.0)) and path.duration == 5.0


@pytest.mark.parametrize("kwargs,fragment", [
    ({"type": "spline"}, "unknown path.type 'spline'"),
    ({"type": "expression", "x": "t"}, "needs path.y"),
    ({"type": "expression", "x": "t", "y": "q"}, "path.y: expression 'q': name 'q' is not allowed"),
    ({"type": "expression", "x": "t", "y": "0", "speed": 2.0}, "takes no path.speed"),
    ({"type": "expression", "x": "t", "y": "0", "colour": 1}, "unknown path parameter(s): colour"),
    ({"type": "waypoints", "waypoints": [0, 0, 1], "speed": 1.0}, "flat list"),
    ({"type": "waypoints", "waypoints": [0, 0], "speed": 1.0}, "at least 2 points"),
    ({"type": "waypoints", "waypoints": [0, 0, 1, 1]}, "needs path.speed"),
    ({"type": "waypoints", "waypoints": [0, 0, 1, 1], "speed": -1.0}, "positive"),
    ({"type": "waypoints", "waypoints": [0, 0, 1, 1, 1, 1], "speed": 1.0}, "waypoints 1 and 2 coincide"),
])
def test_make_path_errors(kwargs, fragment):
    with pytest.raises(PathError) as info:
        make_path(**kwargs)
    assert fragment in str(info.value)


def test_reference_motion_on_a_circle():
    radius, rate = 2.0, 0.5
    path = circle_path(radius, rate, phase=0.3)
    for t in TIMES:
        motion = reference_motion(path, t)
        assert motion.omega == pytest.approx(rate)
        assert motion.v_x == pytest.approx(radius * rate)
        assert motion.v_y == 0.0 and motion.dv_y == 0.0
        assert motion.dv_x == pytest.approx(0.0, abs=1e-12)
        assert motion.domega == pytest.approx(0.0, abs=1e-12)
        assert wrap_angle(motion.heading - (rate * t + 0.3 + math.pi / 2)) == pytest.approx(0.0, abs=1e-12)
    clockwise = reference_motion(circle_path(radius, -rate), 1.0)
    assert clockwise.omega == pytest.approx(-rate) and clockwise.v_x == pytest.approx(radius * rate)


def test_reference_motion_on_a_line():
    path = line_path(1.5, heading=2.0, start=(1.0, 1.0))
    motion = reference_motion(path, 2.0)
    assert (motion.omega, motion.domega, motion.dv_x) == (0.0, 0.0, 0.0)
    assert motion.v_x == pytest.approx(1.5)
    assert motion.heading == pytest.approx(2.0)
    assert path.position(2.0) == _approx((1.0 + 3.0 * math.cos(2.0), 1.0 + 3.0 * math.sin(2.0)))


def test_reference_motion_rates_match_finite_differences_on_the_sine():
    path = sine_path()
    h = 1e-5
    for t in (0.5, 2.0, 4.0):
        minus, now, plus = (reference_motion(path, t + k * h) for k in (-1, 0, 1))
        assert now.omega == pytest.approx((plus.heading - minus.heading) / (2 * h), rel=1e-6)
        assert now.dv_x == pytest.approx((plus.v_x - minus.v_x) / (2 * h), rel=1e-6, abs=1e-9)
        assert now.domega == pytest.approx((plus.omega - minus.omega) / (2 * h), rel=1e-6, abs=1e-9)


def test_reference_motion_at_rest_takes_the_segment_direction():
    path = WaypointPath(((0.0, 0.0), (0.0, 2.0), (2.0, 2.0)), speed=1.0)
    for t, heading in ((0.0, math.pi / 2), (2.0, 0.0), (100.0, 0.0), (-1.0, math.pi / 2)):
        motion = reference_motion(path, t)
        assert motion.heading == pytest.approx(heading)
        assert (motion.v_x, motion.omega, motion.domega) == (0.0, 0.0, 0.0)
    moving = reference_motion(path, 1.0)
    assert moving.heading == pytest.approx(math.pi / 2) and moving.v_x == pytest.approx(1.875)


def test_reference_motion_at_rest_on_an_expression_path():
    # p = (t^2, 0): at rest at t = 0, moving along +x just after.
    motion = reference_motion(ExpressionPath(Expression.parse("t**2"), Expression.parse("0")), 0.0)
    assert motion.heading == 0.0 and motion.dv_x == pytest.approx(2.0)
    motion = reference_motion(ExpressionPath(Expression.parse("-t**2"), Expression.parse("0")), 0.0)
    assert motion.heading == pytest.approx(math.pi)


def test_reference_sample_geometry_by_hand():
    # Reference on the circle of radius 2 at t = 0: (2, 0), heading pi/2.
    path = circle_path(2.0, 0.5)
    sample = reference_sample(path, 0.0, own_heading=math.pi / 2, own_xy=(1.0, 0.0))
    # p_ref - p_own = (1, 0) in the world; seen facing +y it is on the right: body (0, -1).
    assert (sample.pose.dx, sample.pose.dy) == _approx((0.0, -1.0))
    assert sample.pose.dtheta == pytest.approx(0.0, abs=1e-15)
    assert sample.motion == reference_motion(path, 0.0)
    sample = reference_sample(path, 0.0, own_heading=-3.0, own_xy=(2.0, -1.0))
    # World (0, 1) seen from heading -3: R(-3)^T (0, 1) = (sin(-3), cos(-3)).
    assert (sample.pose.dx, sample.pose.dy) == _approx((math.sin(-3.0), math.cos(-3.0)))
    assert sample.pose.dtheta == pytest.approx(math.pi / 2 + 3.0 - 2 * math.pi)


def test_reference_sample_is_the_leader_s_neighbor_0_stamped_t():
    path = circle_path(5.0, 0.2)
    sample = reference_sample(path, 1.0, 0.3, (4.0, 1.5))
    ref = reference_motion(path, 1.0)
    assert sample.id == REFERENCE_ID == 0 and sample.t == 1.0
    assert (sample.motion.heading, sample.motion.v_x, sample.motion.omega, sample.motion.dv_x) == (
        ref.heading, ref.v_x, ref.omega, ref.dv_x)


def test_wrap_angle_range():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(0.25) == 0.25
