"""Leader reference paths and their body-motion representation.

The leader's motion (x_0, y_0) enters every follower through Eq. (6). A virtual leader moves
exactly along a path and broadcasts :func:`reference_motion` as its BodyMotion; a vehicle
leader runs the follower law with one virtual neighbor, the sample :func:`reference_sample`
builds from its GNSS position (docs/design.md#graph). Paths give position, velocity, acceleration
and jerk analytically: the heading of the reference point is along its velocity, so its yaw
rate needs the acceleration and its yaw acceleration needs the jerk.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from typing import Any, Protocol, Sequence

from hetform_agent.common import Vec2
from hetform_agent.motion import Motion, NeighborSample, RelativePose
from hetform_agent.expression import (
    Expression,
    ExpressionError,
    affine_text,
    scaled_text,
    shifted_text,
)

REFERENCE_ID = 0
"""Neighbor id of the vehicle leader's virtual reference point (docs/design.md#graph)."""
SPEED_FLOOR_MPS = 1e-3
"""Below this speed the heading of the reference point is taken from Path.rest_heading."""

_TINY = 1e-12


class PathError(ValueError):
    """A path description that cannot be built."""


class Path(Protocol):
    """A leader reference path p(t) in the world frame with analytic derivatives."""

    def position(self, t: float) -> Vec2:
        """p(t) [m]."""

    def velocity(self, t: float) -> Vec2:
        """p'(t) [m/s]."""

    def acceleration(self, t: float) -> Vec2:
        """p''(t) [m/s^2]."""

    def jerk(self, t: float) -> Vec2:
        """p'''(t) [m/s^3]."""

    def rest_heading(self, t: float) -> float:
        """Heading [rad] to use where the path is (nearly) at rest: its limiting direction of motion."""


def _direction(*vectors: Vec2) -> float:
    """Heading of the first vector that is not negligible, 0 if all are."""
    for vx, vy in vectors:
        if math.hypot(vx, vy) > _TINY:
            return math.atan2(vy, vx)
    return 0.0


@dataclass(frozen=True)
class ExpressionPath:
    """p(t) = (x(t), y(t)) given by two expressions in t, derivatives symbolic."""

    x: Expression
    y: Expression
    _derivatives: tuple[tuple[Expression, Expression], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        derivatives = [(self.x, self.y)]
        for _ in range(3):
            dx, dy = derivatives[-1]
            derivatives.append((dx.derivative(), dy.derivative()))
        object.__setattr__(self, "_derivatives", tuple(derivatives))

    def _at(self, t: float, order: int) -> Vec2:
        ex, ey = self._derivatives[order]
        return ex.value(t), ey.value(t)

    def position(self, t: float) -> Vec2:
        """p(t) [m]."""
        return self._at(t, 0)

    def velocity(self, t: float) -> Vec2:
        """p'(t) [m/s]."""
        return self._at(t, 1)

    def acceleration(self, t: float) -> Vec2:
        """p''(t) [m/s^2]."""
        return self._at(t, 2)

    def jerk(self, t: float) -> Vec2:
        """p'''(t) [m/s^3]."""
        return self._at(t, 3)

    def rest_heading(self, t: float) -> float:
        """Direction of the velocity, or where it vanishes of the first nonzero higher derivative.

        Near a stop p'(t + h) ~ p''(t) h + p'''(t) h^2/2, so that is the direction of motion just after t.
        """
        return _direction(self.velocity(t), self.acceleration(t), self.jerk(t))


def line_path(speed: float, heading: float = 0.0, start: Vec2 = (0.0, 0.0)) -> ExpressionPath:
    """Straight line p(t) = start + speed t (cos heading, sin heading).

    :param speed: [m/s]; :param heading: [rad]; :param start: p(0) [m].
    """
    return ExpressionPath(
        Expression.parse(affine_text(start[0], speed * math.cos(heading))),
        Expression.parse(affine_text(start[1], speed * math.sin(heading))),
    )


def sine_path(amplitude: float = 1.0, frequency: float = 1.0, speed: float = 1.0) -> ExpressionPath:
    """p(t) = (speed t, A sin(w t)); Example 2 uses the defaults, (t, sin t).

    :param amplitude: A [m]; :param frequency: w [rad/s]; :param speed: along x [m/s].
    """
    return ExpressionPath(
        Expression.parse(affine_text(0.0, speed)),
        Expression.parse(scaled_text(amplitude, f"sin({affine_text(0.0, frequency)})")),
    )


def circle_path(radius: float, rate: float, center: Vec2 = (0.0, 0.0), phase: float = 0.0) -> ExpressionPath:
    """p(t) = center + radius (cos(rate t + phase), sin(rate t + phase)), counter-clockwise for rate > 0.

    :param radius: [m]; :param rate: [rad/s]; :param center: [m]; :param phase: angle at t = 0 [rad].
    """
    angle = affine_text(phase, rate)
    return ExpressionPath(
        Expression.parse(shifted_text(center[0], scaled_text(radius, f"cos({angle})"))),
        Expression.parse(shifted_text(center[1], scaled_text(radius, f"sin({angle})"))),
    )


def _min_jerk(tau: float, order: int) -> float:
    """order-th derivative of the minimum-jerk time scaling s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5."""
    if order == 0:
        return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
    if order == 1:
        return 30.0 * tau * tau * (1.0 - tau) ** 2
    if order == 2:
        return 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
    return 60.0 * (1.0 + tau * (-6.0 + 6.0 * tau))


@dataclass(frozen=True)
class WaypointPath:
    """Polyline through ``points``, each segment rest to rest with a minimum-jerk (quintic) timing.

    Segment k lasts T_k = |P_{k+1} - P_k| / speed, so ``speed`` is the mean speed (the peak is
    1.875 times it). Velocity and acceleration are zero at every waypoint, hence continuous
    across the joins; the jerk jumps there. The path holds the first point for t < 0 and the
    last one after the end.
    """

    points: tuple[Vec2, ...]
    speed: float
    _starts: tuple[float, ...] = field(init=False, repr=False, compare=False)
    _durations: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        points = tuple((float(x), float(y)) for x, y in self.points)
        if len(points) < 2:
            raise PathError(f"a waypoint path needs at least 2 points, got {len(points)}")
        if not all(math.isfinite(c) for p in points for c in p):
            raise PathError("waypoints must be finite")
        if not (math.isfinite(self.speed) and self.speed > 0.0):
            raise PathError(f"waypoint speed must be positive and finite, got {self.speed!r}")
        durations = []
        for k in range(len(points) - 1):
            length = math.dist(points[k], points[k + 1])
            if length == 0.0:
                raise PathError(f"waypoints {k} and {k + 1} coincide at {points[k]}")
            durations.append(length / self.speed)
        starts = [0.0]
        for duration in durations[:-1]:
            starts.append(starts[-1] + duration)
        object.__setattr__(self, "points", points)
        object.__setattr__(self, "speed", float(self.speed))
        object.__setattr__(self, "_starts", tuple(starts))
        object.__setattr__(self, "_durations", tuple(durations))

    @property
    def duration(self) -> float:
        """Time at which the last point is reached [s]."""
        return self._starts[-1] + self._durations[-1]

    def _locate(self, t: float) -> tuple[int, float, bool]:
        """Segment index, its phase tau in [0, 1], and whether the path is moving at t."""
        if t <= 0.0:
            return 0, 0.0, False
        if t >= self.duration:
            return len(self._durations) - 1, 1.0, False
        k = bisect.bisect_right(self._starts, t) - 1
        return k, min(1.0, (t - self._starts[k]) / self._durations[k]), True

    def _derivative(self, t: float, order: int) -> Vec2:
        k, tau, moving = self._locate(t)
        (x0, y0), (x1, y1) = self.points[k], self.points[k + 1]
        if order == 0:
            s = _min_jerk(tau, 0)
            return x0 + (x1 - x0) * s, y0 + (y1 - y0) * s
        if not moving:
            return 0.0, 0.0
        scale = _min_jerk(tau, order) / self._durations[k] ** order
        return (x1 - x0) * scale, (y1 - y0) * scale

    def position(self, t: float) -> Vec2:
        """p(t) [m]."""
        return self._derivative(t, 0)

    def velocity(self, t: float) -> Vec2:
        """p'(t) [m/s]."""
        return self._derivative(t, 1)

    def acceleration(self, t: float) -> Vec2:
        """p''(t) [m/s^2]."""
        return self._derivative(t, 2)

    def jerk(self, t: float) -> Vec2:
        """p'''(t) [m/s^3]."""
        return self._derivative(t, 3)

    def rest_heading(self, t: float) -> float:
        """Direction of the segment in progress (the next one at a waypoint, the last one after the end)."""
        k, _, _ = self._locate(t)
        (x0, y0), (x1, y1) = self.points[k], self.points[k + 1]
        return math.atan2(y1 - y0, x1 - x0)


_PATH_PARAMETERS = {"expression": ("x", "y"), "waypoints": ("waypoints", "speed")}


def _unset(value: Any) -> bool:
    return value is None or (hasattr(value, "__len__") and len(value) == 0)


def make_path(type: str, **kwargs: Any) -> Path:  # noqa: A002 - the ROS parameter is path.type
    """Path from ROS-parameter style values (``path.type``, ``path.x``, ...).

    ``expression`` takes ``x`` and ``y`` (texts in t); ``waypoints`` takes ``waypoints`` (flat
    [x0, y0, x1, y1, ...]) and ``speed`` (mean speed, m/s). Parameters of the other type may be
    passed only unset (None or empty), as ROS declares them.

    :returns: an :class:`ExpressionPath` or a :class:`WaypointPath`.
    :raises PathError: naming the parameter at fault.
    """
    if type not in _PATH_PARAMETERS:
        raise PathError(f"unknown path.type '{type}' (known: {', '.join(_PATH_PARAMETERS)})")
    known = {name for names in _PATH_PARAMETERS.values() for name in names}
    unknown = sorted(set(kwargs) - known)
    if unknown:
        raise PathError(f"unknown path parameter(s): {', '.join(unknown)}")
    needed = _PATH_PARAMETERS[type]
    foreign = sorted(k for k, v in kwargs.items() if k not in needed and not _unset(v))
    if foreign:
        raise PathError(f"path.type '{type}' takes no path.{', path.'.join(foreign)}"
                        f" (it takes path.{' and path.'.join(needed)})")
    missing = [k for k in needed if _unset(kwargs.get(k))]
    if missing:
        raise PathError(f"path.type '{type}' needs path.{' and path.'.join(missing)}")
    if type == "expression":
        axes = []
        for name in needed:
            try:
                axes.append(Expression.parse(kwargs[name]))
            except ExpressionError as err:
                raise PathError(f"path.{name}: {err}") from None
        return ExpressionPath(*axes)
    flat = [float(v) for v in kwargs["waypoints"]]
    if len(flat) % 2 or len(flat) < 4:
        raise PathError("path.waypoints must be a flat list [x0, y0, x1, y1, ...] of at least"
                        f" 2 points, got {len(flat)} numbers")
    try:
        speed = float(kwargs["speed"])
    except (TypeError, ValueError):
        raise PathError(f"path.speed must be a number, got {kwargs['speed']!r}") from None
    return WaypointPath(tuple(zip(flat[0::2], flat[1::2])), speed)


def reference_motion(path: Path, t: float, speed_floor: float = SPEED_FLOOR_MPS) -> Motion:
    """Body motion of the reference point at t: the leader's heading and rates in Eq. (6).

    The reference point moves along the path (its position is ``path.position(t)``) with its
    heading along the velocity, so v_x is the speed, v_y = 0 and omega the path's turn rate.

    With p' = (xd, yd), p'' = (xdd, ydd), p''' = (xddd, yddd) and v = |p'|:
    heading = atan2(yd, xd), v_x = v, omega = (xd ydd - yd xdd)/v^2, dv_x = (p' . p'')/v,
    domega = (xd yddd - yd xddd)/v^2 - 2 omega (p' . p'')/v^2.
    Below ``speed_floor`` (a waypoint at rest, a start from rest) omega is ill-conditioned:
    the heading is ``path.rest_heading(t)`` (the limiting direction of motion; for a
    :class:`WaypointPath` the segment direction), omega = domega = 0, and dv_x is the
    acceleration along that heading.

    :param path: the reference path.
    :param t: time [s].
    :param speed_floor: [m/s].
    :returns: the reference motion, stamped t.
    """
    xd, yd = path.velocity(t)
    xdd, ydd = path.acceleration(t)
    speed = math.hypot(xd, yd)
    if speed < speed_floor:
        heading = path.rest_heading(t)
        dv_x = xdd * math.cos(heading) + ydd * math.sin(heading)
        return Motion(t, heading, speed, 0.0, 0.0, dv_x, 0.0, 0.0)
    xddd, yddd = path.jerk(t)
    speed2 = speed * speed
    along = xd * xdd + yd * ydd
    omega = (xd * ydd - yd * xdd) / speed2
    domega = (xd * yddd - yd * xddd) / speed2 - 2.0 * omega * along / speed2
    return Motion(t, math.atan2(yd, xd), speed, 0.0, omega, along / speed, 0.0, domega)


def wrap_angle(angle: float) -> float:
    """angle wrapped to (-pi, pi] [rad]."""
    wrapped = math.remainder(angle, math.tau)
    return math.pi if wrapped == -math.pi else wrapped


def reference_sample(path: Path, t: float, own_heading: float, own_xy: Sequence[float],
                     speed_floor: float = SPEED_FLOOR_MPS) -> NeighborSample:
    """The vehicle leader's one neighbor, :data:`REFERENCE_ID`: the reference point of its path at t.

    Its pose relative to the leader, dx, dy = R(own_heading)^T (p_ref - p_own) and
    dtheta = heading_ref - own_heading wrapped to (-pi, pi], with p_own from GNSS and the
    heading from the leader's own motion sensing (docs/design.md#graph); its motion is
    :func:`reference_motion`.

    :param path: the reference path.
    :param t: time [s].
    :param own_heading: leader heading theta_0 [rad].
    :param own_xy: leader world position (GNSS) [m].
    :param speed_floor: see :func:`reference_motion`.
    :returns: the sample, stamped t.
    """
    x, y = path.position(t)
    motion = reference_motion(path, t, speed_floor)
    ex, ey = x - own_xy[0], y - own_xy[1]
    c, s = math.cos(own_heading), math.sin(own_heading)
    return NeighborSample(REFERENCE_ID, RelativePose(c * ex + s * ey, -s * ex + c * ey,
                                                     wrap_angle(motion.heading - own_heading)), motion)
