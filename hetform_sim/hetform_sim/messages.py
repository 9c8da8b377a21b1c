"""World samples <-> hetform_msgs (docs/design.md#interfaces), filled into pre-built messages.

The simulator builds every message object once and refills it each step (a publish
serialises at once, so reuse is safe); these functions do the refilling. Stamps are integer
nanoseconds of the sample time, so a command's stamp can be compared exactly.
"""
from __future__ import annotations

from typing import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from rosgraph_msgs.msg import Clock

from hetform_msgs.msg import BodyMotion, ControlInput, GroundTruth, RelativePose, RunStats, VehicleState

from hetform_agent.common import LEADER_ID, ns_to_stamp
from hetform_agent.motion import Motion, NeighborSample

from .markers import VehiclePose
from .timekeeping import AgentTiming, RunTiming
from .world import VehicleTruth

WORLD_FRAME = "world"

Stamp = tuple[int, int]
"""(sec, nanosec) of a builtin_interfaces/Time."""


def base_link(agent_id: int) -> str:
    """``agent_<id>/base_link``: the body frame of agent ``id`` (REP 103: x forward, y left)."""
    return f"agent_{int(agent_id)}/base_link"


def stamp_of(t: float) -> Stamp:
    """(sec, nanosec) of a sample time t >= 0 [s], rounded to the nearest nanosecond."""
    return ns_to_stamp(round(t * 1e9))


def set_stamp(stamp: Time, value: Stamp) -> None:
    """Write (sec, nanosec) into a message stamp in place."""
    stamp.sec, stamp.nanosec = value


def motion_message(agent_id: int) -> BodyMotion:
    """A BodyMotion of agent ``id`` in its body frame, to be refilled by :func:`fill_motion`."""
    msg = BodyMotion(id=agent_id)
    msg.header.frame_id = base_link(agent_id)
    return msg


def fill_motion(msg: BodyMotion, sample: Motion, stamp: Stamp) -> None:
    """Own or neighbor motion: heading, body velocity and its time derivative (BodyMotion).

    :param msg: a message from :func:`motion_message` for the vehicle whose motion this is.
    :param sample: the world's motion sample.
    :param stamp: its sample time.
    """
    set_stamp(msg.header.stamp, stamp)
    msg.heading = sample.heading
    msg.v_x, msg.v_y, msg.omega = sample.v_x, sample.v_y, sample.omega
    msg.dv_x, msg.dv_y, msg.domega = sample.dv_x, sample.dv_y, sample.domega


def relative_pose_message(observer_id: int, target_id: int) -> RelativePose:
    """A RelativePose of ``target_id`` as ``observer_id`` measures it, in the observer's body frame."""
    msg = RelativePose(observer_id=observer_id, target_id=target_id)
    msg.header.frame_id = base_link(observer_id)
    return msg


def fill_relative_pose(msg: RelativePose, link: NeighborSample, stamp: Stamp) -> None:
    """p_j - p_i in i's body frame and theta_j - theta_i (RelativePose) of one link sample.

    :param msg: a message from :func:`relative_pose_message` for this edge.
    :param link: the delivered sample.
    :param stamp: its sample time (older than now under a delay).
    """
    set_stamp(msg.header.stamp, stamp)
    msg.dx, msg.dy, msg.dtheta = link.pose


def gnss_message() -> PointStamped:
    """The vehicle leader's GNSS fix, in the world frame."""
    msg = PointStamped()
    msg.header.frame_id = WORLD_FRAME
    return msg


def fill_gnss(msg: PointStamped, position: tuple[float, float], stamp: Stamp) -> None:
    """The leader's world position (x, y) [m] at the sample time."""
    set_stamp(msg.header.stamp, stamp)
    msg.point.x, msg.point.y = position


def clock_message() -> Clock:
    """A ``/clock`` message."""
    return Clock()


def ground_truth_message(truths: Sequence[VehicleTruth]) -> GroundTruth:
    """A GroundTruth with one VehicleState per vehicle (ids and types fixed), leader first."""
    msg = GroundTruth(vehicles=[VehicleState(id=v.id, vehicle_type=v.vehicle_type) for v in truths])
    msg.header.frame_id = WORLD_FRAME
    return msg


def fill_ground_truth(msg: GroundTruth, truths: Sequence[VehicleTruth], stamp: Stamp) -> None:
    """Every vehicle's true state and its true formation error (Eq. 5) at the sample time.

    :param msg: a message from :func:`ground_truth_message` for the same vehicles, same order.
    :param truths: ``World.ground_truth()``.
    :param stamp: the sample time.
    """
    set_stamp(msg.header.stamp, stamp)
    for state, truth in zip(msg.vehicles, truths):
        state.x, state.y, state.theta = truth.x, truth.y, truth.theta
        state.v_x, state.v_y, state.omega = truth.v_x, truth.v_y, truth.omega
        state.actuators = truth.actuators
        state.formation_error[:] = truth.formation_error


def commanded_actuators(msg: ControlInput) -> tuple[float, ...]:
    """The physical inputs a command carries (the simulator applies these, not tau1/tau2)."""
    return tuple(msg.actuators)


def marker_poses(truths: Sequence[VehicleTruth]) -> list[VehiclePose]:
    """What ``/sim/markers`` shows of each vehicle; desired position p_i - e_i for followers (Eq. 5)."""
    poses = []
    for truth in truths:
        ex, ey, _ = truth.formation_error
        desired = None if truth.id == LEADER_ID else (truth.x - ex, truth.y - ey)
        poses.append(VehiclePose(truth.id, truth.vehicle_type, truth.x, truth.y, truth.theta, desired))
    return poses


def run_stats_message(timing: RunTiming, stamp: Stamp) -> RunStats:
    """``/sim/run_stats`` of a finished run (its end time as the header stamp)."""
    msg = RunStats(mode=timing.mode, steps=timing.steps, control_period_s=timing.control_period_s,
                   wall_s=timing.wall_s, real_time_factor=timing.real_time_factor, overruns=timing.overruns,
                   overrun_tolerance_s=timing.overrun_tolerance_s, max_lag_s=timing.max_lag_s,
                   unsent=timing.unsent, kept_up=timing.kept_up)
    set_stamp(msg.header.stamp, stamp)
    agents = timing.agents
    msg.ids = [a.id for a in agents]
    msg.on_time, msg.late, msg.missing = [a.on_time for a in agents], [a.late for a in agents], \
        [a.missing for a in agents]
    msg.latency_p50_s = [a.latency_p50_s for a in agents]
    msg.latency_p99_s = [a.latency_p99_s for a in agents]
    msg.latency_max_s = [a.latency_max_s for a in agents]
    return msg


def run_timing_of(msg: RunStats) -> RunTiming:
    """The :class:`RunTiming` a ``/sim/run_stats`` message carries (``kept_up`` is recomputed).

    ``msg`` may also be a message decoded by its recorded definition (``hetform report``): one
    recorded before RunStats had ``unsent`` counts none.
    """
    agents = tuple(AgentTiming(int(i), int(a), int(b), int(c), float(p50), float(p99), float(m))
                   for i, a, b, c, p50, p99, m in zip(msg.ids, msg.on_time, msg.late, msg.missing,
                                                      msg.latency_p50_s, msg.latency_p99_s, msg.latency_max_s))
    return RunTiming(msg.mode, int(msg.steps), float(msg.control_period_s), float(msg.wall_s),
                     float(msg.real_time_factor), int(msg.overruns), float(msg.overrun_tolerance_s),
                     float(msg.max_lag_s), agents, int(getattr(msg, "unsent", 0)))
