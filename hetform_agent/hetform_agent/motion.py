"""What a vehicle senses and hears: a body motion, a relative pose and a neighbor sample of the two.

The same three records carry the measurements from the simulator's world to the controller, in
the ROS nodes (:mod:`hetform_agent.conversions` makes them from the messages) and in the plain
loop alike (docs/design.md#interfaces):

- :class:`Motion`, the BodyMotion message: a vehicle's heading theta and the body-frame
  velocities v_x, v_y, omega of model (1) with their time derivatives, at a sample time t;
- :class:`RelativePose`, the RelativePose message: neighbor j's pose in agent i's body frame,
  the rel_j of Eq. (6);
- :class:`NeighborSample`: agent i's ranging of j with j's broadcast motion, the pair Eq. (6)
  takes per neighbor.

They are NamedTuples: built several times per control step and per link, they must be cheap
to make, and they check nothing on construction (finiteness is judged where a sample is used,
:meth:`NeighborSample.is_finite`).
"""
from __future__ import annotations

import math
from typing import NamedTuple

from .common import Vec2


class Motion(NamedTuple):
    """A vehicle's motion at time t (the BodyMotion message).

    t: sample time [s]; heading: theta in the world frame [rad]; v_x, v_y [m/s], omega [rad/s]:
    the body-frame velocities of model (1); dv_x, dv_y [m/s^2], domega [rad/s^2]: their time
    derivatives.
    """

    t: float
    heading: float
    v_x: float
    v_y: float
    omega: float
    dv_x: float = 0.0
    dv_y: float = 0.0
    domega: float = 0.0


class RelativePose(NamedTuple):
    """Neighbor j's pose as agent i measures it (the RelativePose message), rel_j of Eq. (6).

    dx, dy = R(theta_i)^T (p_j - p_i) [m]; dtheta = theta_j - theta_i wrapped to (-pi, pi] [rad].
    """

    dx: float
    dy: float
    dtheta: float


class NeighborSample(NamedTuple):
    """What agent i knows of neighbor j at one instant: its ranging of j and j's broadcast motion.

    id: j; pose: j relative to i; motion: j's motion. Both are taken at ``motion.t``, the stamp
    the two messages share (older than the delivery instant under a link delay).
    """

    id: int
    pose: RelativePose
    motion: Motion

    @property
    def t(self) -> float:
        """The sample time [s], ``motion.t``."""
        return self.motion.t

    def is_finite(self) -> bool:
        """True when every number of the pose and the motion is finite."""
        return all(map(math.isfinite, self.pose)) and all(map(math.isfinite, self.motion))


def world_motion(motion: Motion) -> tuple[Vec2, Vec2]:
    """World velocity and acceleration of a vehicle from its body motion (the pdot_j, pddot_j of Eq. (6)).

    pdot = R(theta) (v_x, v_y);  pddot = R(theta) (dv_x - omega v_y, dv_y + omega v_x),
    the derivative of R(theta) v with theta' = omega.

    :param motion: heading and body motion.
    :returns: (pdot, pddot) in the world frame [m/s, m/s^2].
    """
    c, s = math.cos(motion.heading), math.sin(motion.heading)
    a_x = motion.dv_x - motion.omega * motion.v_y
    a_y = motion.dv_y + motion.omega * motion.v_x
    return ((c * motion.v_x - s * motion.v_y, s * motion.v_x + c * motion.v_y),
            (c * a_x - s * a_y, s * a_x + c * a_y))


def with_world_motion(motion: Motion, velocity: Vec2, acceleration: Vec2) -> Motion:
    """The motion with the body velocities whose world velocity and acceleration are the given ones.

    The inverse of :func:`world_motion` at the same heading and omega: v = R(theta)^T pdot,
    (dv_x, dv_y) = R(theta)^T pddot + omega (v_y, -v_x). t, heading, omega and domega are kept.

    :param motion: the motion to change.
    :param velocity: pdot in the world frame [m/s].
    :param acceleration: pddot in the world frame [m/s^2].
    :returns: the changed motion.
    """
    c, s = math.cos(motion.heading), math.sin(motion.heading)
    v_x, v_y = c * velocity[0] + s * velocity[1], -s * velocity[0] + c * velocity[1]
    a_x, a_y = c * acceleration[0] + s * acceleration[1], -s * acceleration[0] + c * acceleration[1]
    return Motion(motion.t, motion.heading, v_x, v_y, motion.omega, a_x + motion.omega * v_y,
                  a_y - motion.omega * v_x, motion.domega)
