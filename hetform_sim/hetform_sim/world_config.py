"""What a :class:`~hetform_sim.world.World` simulates: its configuration dataclasses and their check.

The simulator node (``hetform_sim.parameters``) and the ROS-free loop build a :class:`WorldConfig`
from the same parameters; scenarios name the sensor noise presets defined here.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, fields
from typing import Any, Callable, Literal

from hetform_agent.common import LEADER_ID
from hetform_agent.offsets import Offset
from hetform_agent.vehicles import Vehicle
from .plant import MAX_SUBSTEP_S

FAULT_KINDS = ("break", "loss", "delay")
COMMAND_TIMEOUT_ACTIONS = ("zero", "hold")
"""What the actuator watchdog does to a vehicle whose command is too old."""


class WorldConfigError(ValueError):
    """A world configuration that cannot be simulated."""


MAX_SPEED_MPS = 50.0
"""Default divergence guard: a body speed above this ends the run as diverged [m/s]."""


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations of the white noise on one agent's measurements (0 = exact).

    Own motion (the BodyMotion the agent senses and broadcasts): heading_rad on theta,
    velocity_mps on v_x and v_y, yaw_rate_rad_s on omega, acceleration_mps2 on dv_x and dv_y,
    yaw_acceleration_rad_s2 on domega. Its ranging of each neighbor (RelativePose):
    relative_position_m on dx and dy, relative_heading_rad on dtheta.
    """

    heading_rad: float = 0.0
    velocity_mps: float = 0.0
    yaw_rate_rad_s: float = 0.0
    acceleration_mps2: float = 0.0
    yaw_acceleration_rad_s2: float = 0.0
    relative_position_m: float = 0.0
    relative_heading_rad: float = 0.0

    @property
    def active(self) -> bool:
        """True when any standard deviation is nonzero."""
        return any(getattr(self, f.name) != 0.0 for f in fields(self))

    @property
    def motion_std(self) -> tuple[float, ...]:
        """Standard deviations of (heading, v_x, v_y, omega, dv_x, dv_y, domega)."""
        return (self.heading_rad, self.velocity_mps, self.velocity_mps, self.yaw_rate_rad_s,
                self.acceleration_mps2, self.acceleration_mps2, self.yaw_acceleration_rad_s2)


NO_NOISE = SensorNoise()
REALISTIC_NOISE = SensorNoise(heading_rad=0.002, velocity_mps=0.01, yaw_rate_rad_s=0.005, acceleration_mps2=0.05,
                              yaw_acceleration_rad_s2=0.05, relative_position_m=0.005, relative_heading_rad=0.002)
"""A small vessel's or robot's onboard sensing: 2 mrad compass, 1 cm/s speed log, 5 mrad/s gyro,
0.05 m/s^2 and 0.05 rad/s^2 accelerations; ranging 5 mm and 2 mrad (docs/design.md#noise)."""
NOISE_PRESETS: dict[str, SensorNoise] = {"none": NO_NOISE, "realistic": REALISTIC_NOISE}
"""Named noise settings (scenario key ``noise.preset``)."""


DisturbanceFn = Callable[[float], tuple[float, float, float]]
"""t -> (delta_x, delta_y, delta_omega) in the sense of model (1)."""


@dataclass(frozen=True)
class AgentConfig:
    """One vehicle with a plant: the leader 0 (when a vehicle) or a follower.

    :param id: agent id (0 is the leader).
    :param vehicle: its model.
    :param initial_pose: [x, y, theta] at t = 0 [m, m, rad]; every vehicle starts at rest.
    :param disturbance: (delta_x, delta_y, delta_omega) expression texts in t, model (1).
    :param actuator_min: lower limits of the physical inputs (``vehicle.actuator_names``), or None.
    :param actuator_max: upper limits, or None.
    :param noise: the noise on its measurements (none by default).
    :param current_mps2: a constant current: a sway force per unit mass added to delta_y of a
        vessel [m/s^2]; robots (no sway but d * delta_omega) and the PVTOL (not in water) ignore it.
    """

    id: int
    vehicle: Vehicle
    initial_pose: tuple[float, float, float]
    disturbance: tuple[str, str, str] = ("0", "0", "0")
    actuator_min: tuple[float, float] | None = None
    actuator_max: tuple[float, float] | None = None
    noise: SensorNoise = NO_NOISE
    current_mps2: float = 0.0


CURRENT_KINDS = ("vessel_diagonal", "vessel_coupled")
"""Vehicle kinds a current acts on (:attr:`AgentConfig.current_mps2`)."""


def with_current(disturbance: DisturbanceFn, current_mps2: float) -> DisturbanceFn:
    """The disturbance with a constant sway term added to delta_y (a current on a vessel).

    :param disturbance: t -> (delta_x, delta_y, delta_omega).
    :param current_mps2: the added delta_y [m/s^2].
    :returns: t -> (delta_x, delta_y + current_mps2, delta_omega).
    """
    def disturbed(t: float) -> tuple[float, float, float]:
        d_x, d_y, d_omega = disturbance(t)
        return d_x, d_y + current_mps2, d_omega

    return disturbed


@dataclass(frozen=True)
class LeaderConfig:
    """The leader: a ``vehicle`` (agent 0 has a plant and a node) or ``virtual`` (moved along ``path``).

    :param type: ``vehicle`` or ``virtual``.
    :param path: a :mod:`hetform_agent.paths` path; required for a virtual leader.
    """

    type: Literal["vehicle", "virtual"] = "vehicle"
    path: Any = None


@dataclass(frozen=True)
class EdgeConfig:
    """Directed edge source j -> target i: i hears j with weight w_ij and offset d_ij(t), Eq. (5)."""

    source: int
    target: int
    weight: float
    offset: Offset


@dataclass(frozen=True)
class FaultConfig:
    """A link fault on edge source -> target, active for start_s <= t < end_s (end_s < 0: for ever).

    :param kind: ``break``, ``loss`` or ``delay``.
    :param value: loss probability in [0, 1], or delay [s] (rounded to whole control periods);
        unused for a break.
    """

    kind: Literal["break", "loss", "delay"]
    source: int
    target: int
    start_s: float = 0.0
    end_s: float = -1.0
    value: float = 0.0

    def active(self, t: float) -> bool:
        """True while the fault acts at time t [s]."""
        return self.start_s <= t and (self.end_s < 0.0 or t < self.end_s)


@dataclass(frozen=True)
class WorldConfig:
    """Everything the world simulates.

    :param agents: every vehicle with a plant (includes agent 0 for a vehicle leader).
    :param edges: the communication graph (Sec. 2.3).
    :param leader: vehicle or virtual leader.
    :param faults: link faults.
    :param control_period_s: sampling period of measurements and commands [s].
    :param max_substep_s: longest RK4 substep [s].
    :param max_speed_mps: a body speed above this is reported as divergence [m/s].
    :param seed: seed of the packet-loss and sensor-noise generators.
    :param command_timeout_s: the actuator watchdog fires when a vehicle's last valid command
        is older than this [s]; None: never (scripted worlds that step without commands).
    :param on_command_timeout: ``zero`` (every physical input 0) or ``hold`` (keep the last).
    """

    agents: tuple[AgentConfig, ...]
    edges: tuple[EdgeConfig, ...]
    leader: LeaderConfig = field(default_factory=LeaderConfig)
    faults: tuple[FaultConfig, ...] = ()
    control_period_s: float = 0.01
    max_substep_s: float = MAX_SUBSTEP_S
    max_speed_mps: float = MAX_SPEED_MPS
    seed: int = 0
    command_timeout_s: float | None = None
    on_command_timeout: Literal["zero", "hold"] = "zero"


def validate(config: WorldConfig) -> None:
    """Raise WorldConfigError with a short reason for an inconsistent configuration."""
    def finite(value: float, what: str) -> None:
        if not isinstance(value, numbers.Real) or isinstance(value, bool) or not math.isfinite(value):
            raise WorldConfigError(f"{what} must be a finite number, got {value!r}")

    for value, what in ((config.control_period_s, "control_period_s"), (config.max_substep_s, "max_substep_s"),
                        (config.max_speed_mps, "max_speed_mps")):
        finite(value, what)
        if value <= 0:
            raise WorldConfigError(f"{what} must be positive, got {value}")
    ids = [a.id for a in config.agents]
    if len(set(ids)) != len(ids):
        raise WorldConfigError(f"duplicate agent ids in {sorted(ids)}")
    if any(i < 0 for i in ids):
        raise WorldConfigError(f"agent ids must be non-negative, got {sorted(ids)}")
    leader = config.leader
    if leader.type == "vehicle":
        if LEADER_ID not in ids:
            raise WorldConfigError("a vehicle leader needs agent 0 among the agents")
    elif leader.type == "virtual":
        if LEADER_ID in ids:
            raise WorldConfigError("a virtual leader has no plant: agent 0 must not be among the agents")
        if leader.path is None:
            raise WorldConfigError("a virtual leader needs a path")
    else:
        raise WorldConfigError(f"unknown leader type {leader.type!r} (known: vehicle, virtual)")
    for agent in config.agents:
        if not isinstance(agent.vehicle, Vehicle):
            raise WorldConfigError(f"agent {agent.id}: vehicle must be a Vehicle, got {type(agent.vehicle).__name__}")
        if len(agent.initial_pose) != 3:
            raise WorldConfigError(f"agent {agent.id}: initial_pose must be [x, y, theta]")
        for value in agent.initial_pose:
            finite(value, f"agent {agent.id}: initial_pose")
        finite(agent.current_mps2, f"agent {agent.id}: current_mps2")
        if len(agent.disturbance) != 3:
            raise WorldConfigError(
                f"agent {agent.id}: disturbance must be 3 expressions (delta_x, delta_y, delta_omega)")
        for limits, what in ((agent.actuator_min, "actuator_min"), (agent.actuator_max, "actuator_max")):
            if limits is None:
                continue
            if len(limits) != 2:
                raise WorldConfigError(f"agent {agent.id}: {what} must have 2 values")
            for value in limits:
                finite(value, f"agent {agent.id}: {what}")
        if agent.actuator_min is not None and agent.actuator_max is not None and any(
                low > high for low, high in zip(agent.actuator_min, agent.actuator_max)):
            raise WorldConfigError(f"agent {agent.id}: actuator_min exceeds actuator_max")
        if not isinstance(agent.noise, SensorNoise):
            raise WorldConfigError(f"agent {agent.id}: noise must be a SensorNoise, got {type(agent.noise).__name__}")
        for f in fields(agent.noise):
            value = getattr(agent.noise, f.name)
            finite(value, f"agent {agent.id}: noise {f.name}")
            if value < 0:
                raise WorldConfigError(f"agent {agent.id}: noise {f.name} must be >= 0, got {value}")
    known = set(ids) | {LEADER_ID}
    edges = set()
    for edge in config.edges:
        key = (edge.source, edge.target)
        if edge.source not in known or edge.target not in known:
            raise WorldConfigError(f"edge {edge.source}->{edge.target}: unknown agent")
        if edge.target == LEADER_ID:
            raise WorldConfigError(f"edge {edge.source}->0: the leader receives from nobody (Assumption 2)")
        if edge.source == edge.target:
            raise WorldConfigError(f"edge {edge.source}->{edge.target}: self-loop")
        if key in edges:
            raise WorldConfigError(f"edge {edge.source}->{edge.target}: duplicate")
        finite(edge.weight, f"edge {edge.source}->{edge.target}: weight")
        if edge.weight <= 0:
            raise WorldConfigError(f"edge {edge.source}->{edge.target}: weight must be positive, got {edge.weight}")
        edges.add(key)
    for fault in config.faults:
        where = f"fault {fault.kind} on {fault.source}->{fault.target}"
        if fault.kind not in FAULT_KINDS:
            raise WorldConfigError(f"unknown fault kind {fault.kind!r} (known: {', '.join(FAULT_KINDS)})")
        if (fault.source, fault.target) not in edges:
            raise WorldConfigError(f"{where}: no such edge")
        for value, what in ((fault.start_s, "start_s"), (fault.end_s, "end_s"), (fault.value, "value")):
            finite(value, f"{where}: {what}")
        if fault.kind == "loss" and not 0.0 <= fault.value <= 1.0:
            raise WorldConfigError(f"{where}: loss probability must be in [0, 1], got {fault.value}")
        if fault.kind == "delay" and fault.value < 0.0:
            raise WorldConfigError(f"{where}: delay must be non-negative, got {fault.value}")
    if config.command_timeout_s is not None:
        finite(config.command_timeout_s, "command_timeout_s")
        if config.command_timeout_s < 0.0:
            raise WorldConfigError(f"command_timeout_s must be >= 0, got {config.command_timeout_s}")
    if config.on_command_timeout not in COMMAND_TIMEOUT_ACTIONS:
        raise WorldConfigError(f"on_command_timeout must be one of {', '.join(COMMAND_TIMEOUT_ACTIONS)},"
                               f" got {config.on_command_timeout!r}")
