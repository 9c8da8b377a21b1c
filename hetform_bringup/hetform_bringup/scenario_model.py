"""The validated scenario: frozen dataclasses, the schema's names and defaults, and its problems.

A :class:`Scenario` is one run of the formation problem of Sec. 2.4: the vehicles (model (1)
kinds and their parameters), the leader and its path, the followers with their neighbors N_i,
weights w_ij and offsets d_ij(t) of Eq. (5), the gains of Theorem 1 / Remark 3, the disturbances
of model (1), link faults, timing and recording. :mod:`hetform_bringup.scenario` builds it from
YAML; ``docs/scenarios.md`` is the annotated reference.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Literal


from hetform_agent.common import LEADER_ID, Vec2
from hetform_agent.controller import (
    CONTROLLER_OPTIONS, DEFAULT_PRESET, ControllerConfig, controller_preset,
)
from hetform_agent.paths import WaypointPath, make_path
from hetform_agent.paths import Path as ReferencePath
from hetform_agent.vehicles import Vehicle
from hetform_sim.plant import MAX_SUBSTEP_S
from hetform_sim.world_config import NO_NOISE, SensorNoise

Level = Literal["error", "warning"]
Pose = tuple[float, float, float]

DEFAULT_MAX_SUBSTEP_S = MAX_SUBSTEP_S  # the plant's own default (one home)
DEFAULT_OMEGA_MAX_RAD_S = 2.0
"""omega_M of Sec. 4 (|omega_i| <= omega_M) for the k1 condition when a scenario gives none."""
DEFAULT_GAINS = {"lambda": ControllerConfig.lambda_, "k1": ControllerConfig.k1, "k2": ControllerConfig.k2,
                 "c": ControllerConfig.c, "omega_min": ControllerConfig.omega_min}
"""Gains used where a scenario gives none; phi is rate-aware (:func:`hetform_agent.common.default_phi`)."""
GAIN_KEYS = ("lambda", "k1", "k2", "c", "phi", "omega_min")
DISTURBANCE_KEYS = ("delta_x", "delta_y", "delta_omega")
CURRENT_KEY = "current_mps2"
"""``disturbance:`` key of a constant current: a sway force per unit mass on vessels [m/s^2]."""
LOS_KEYS = tuple(key for key in CONTROLLER_OPTIONS if key.startswith("los_"))
"""``controller:`` gains of the LOS guidance (docs/guidance.md)."""
NOISE_KEYS = ("heading_rad", "velocity_mps", "yaw_rate_rad_s", "acceleration_mps2", "yaw_acceleration_rad_s2",
              "relative_position_m", "relative_heading_rad")
"""``noise:`` keys besides ``preset``: standard deviations of :class:`hetform_sim.world_config.SensorNoise`."""
STOP_AGENT = "stop_agent"
FAULT_TYPES = ("link_break", "packet_loss", "delay", STOP_AGENT)
PATH_TYPES = ("line", "sine", "circle", "expression", "waypoints")


# ---------------------------------------------------------------------------------------------
# Problems


@dataclass(frozen=True)
class Problem:
    """One finding about a scenario: where in the file, how bad, and why."""

    level: Level
    where: str
    message: str

    def render(self, source: str) -> str:
        """One line, e.g. ``example.yaml: agents[3].vehicle: unknown vehicle 'vesel' (known: ...)``.

        :param source: file name shown first.
        """
        tag = "warning: " if self.level == "warning" else ""
        where = f"{self.where}: " if self.where else ""
        return f"{source}: {where}{tag}{self.message}"


class ScenarioError(Exception):
    """A scenario with at least one error; ``problems`` holds every error and warning found."""

    def __init__(self, source: str, problems: Iterable[Problem]) -> None:
        self.source = source
        self.problems = tuple(problems)
        super().__init__("\n".join(self.lines()))

    @property
    def errors(self) -> tuple[Problem, ...]:
        """The problems of level 'error'."""
        return tuple(p for p in self.problems if p.level == "error")

    def lines(self) -> list[str]:
        """Every problem rendered on one line."""
        return [p.render(self.source) for p in self.problems]



@dataclass(frozen=True)
class VehicleSpec:
    """A named vehicle definition: a model (1) kind with validated parameters and actuator limits
    (in ``model.actuator_names`` order; None = unlimited)."""

    name: str
    kind: str
    parameter_set: str | None
    model: Vehicle
    actuator_min: Vec2 | None
    actuator_max: Vec2 | None


@dataclass(frozen=True)
class Gains:
    """Controller gains of one agent: lambda of Eq. (8), k2 of Eq. (21), c of Eq. (22), k1 of
    Eq. (25) / Remark 3, the tanh layer width phi and the hybrid threshold omega_min [rad/s]."""

    lambda_: float
    k1: float
    k2: float
    c: float
    phi: float
    omega_min: float

    def value(self, key: str) -> float:
        """Gain by its scenario key (``lambda``, ``k1``, ...)."""
        return getattr(self, "lambda_" if key == "lambda" else key)


@dataclass(frozen=True)
class Disturbance:
    """delta_x, delta_y, delta_omega of model (1) as expression texts in t, and a constant
    current: ``current_mps2`` added to a vessel's delta_y (robots and PVTOL ignore it)."""

    delta_x: str
    delta_y: str
    delta_omega: str
    current_mps2: float = 0.0

    @property
    def texts(self) -> tuple[str, str, str]:
        """(delta_x, delta_y, delta_omega)."""
        return self.delta_x, self.delta_y, self.delta_omega


@dataclass(frozen=True)
class ControllerSpec:
    """The sampling options of an agent's controller (docs/design.md#sampling-safe): a preset of
    :data:`hetform_agent.controller.CONTROLLER_PRESETS` and the options set explicitly over it."""

    preset: str = DEFAULT_PRESET
    overrides: tuple[tuple[str, bool | float | str], ...] = ()

    def options(self) -> dict[str, bool | float | str]:
        """The resolved ControllerConfig options (the preset's, then the overrides)."""
        options = controller_preset(self.preset)
        options.update(self.overrides)
        return options  # type: ignore[return-value]


@dataclass(frozen=True)
class OffsetSpec:
    """Offset d_ij(t) of Eq. (5) as two expression texts, and the form it was written in."""

    form: Literal["constant", "linear", "expression", "pattern"]
    x: str
    y: str


@dataclass(frozen=True)
class Neighbor:
    """One edge j -> i: neighbor j of agent i with weight w_ij and offset d_ij (Eqs. (5)-(6))."""

    id: int
    weight: float
    offset: OffsetSpec


@dataclass(frozen=True)
class Agent:
    """A follower i >= 1: its vehicle, initial pose [x, y, theta], N_i, gains and disturbance,
    its controller's sampling options and the noise on its sensors.

    ``gain_overrides`` names the gains set in the agent's own entry (the rest are defaults).
    """

    id: int
    vehicle: str
    initial_pose: Pose
    neighbors: tuple[Neighbor, ...]
    gains: Gains
    gain_overrides: frozenset[str]
    disturbance: Disturbance
    controller: ControllerSpec = ControllerSpec()
    noise: SensorNoise = NO_NOISE


@dataclass(frozen=True)
class PathSpec:
    """The leader's reference path as the ROS parameters carry it.

    ``form`` is what the file says (line, sine, circle, expression, waypoints); ``type`` is
    ``expression`` (texts ``x``, ``y`` in t) or ``waypoints`` (``waypoints``, mean ``speed_mps``).
    """

    form: str
    type: Literal["expression", "waypoints"]
    x: str
    y: str
    waypoints: tuple[Vec2, ...]
    speed_mps: float

    def build(self) -> ReferencePath:
        """The path object (``hetform_agent.paths``)."""
        if self.type == "expression":
            return make_path("expression", x=self.x, y=self.y)
        return WaypointPath(self.waypoints, self.speed_mps)


@dataclass(frozen=True)
class Leader:
    """Agent 0: a ``vehicle`` tracking ``path`` with its own plant, or ``virtual`` (moved along it).

    vehicle, initial_pose, gains, disturbance and controller are None for a virtual leader
    (whose broadcast is exact: its noise is NO_NOISE).
    """

    type: Literal["vehicle", "virtual"]
    path: PathSpec
    vehicle: str | None
    initial_pose: Pose | None
    gains: Gains | None
    gain_overrides: frozenset[str]
    disturbance: Disturbance | None
    controller: ControllerSpec | None = None
    noise: SensorNoise = NO_NOISE


@dataclass(frozen=True)
class Pattern:
    """A rigidly rotating pattern D_i(t) = R(rate t + phase) P_i, so d_ij = D_i - D_j (Eq. (5))."""

    rate_rad_s: float
    phase_rad: float
    vertices: tuple[tuple[int, Vec2], ...]

    def vertex(self, agent_id: int) -> Vec2 | None:
        """P_i of an agent; the leader sits at the origin unless given."""
        for vid, position in self.vertices:
            if vid == agent_id:
                return position
        return (0.0, 0.0) if agent_id == LEADER_ID else None


@dataclass(frozen=True)
class Fault:
    """A fault: on edge source -> target (link_break, packet_loss, delay) active over
    [start_s, end_s) (end_s None = for good), or stop_agent of ``agent`` at start_s.

    value: loss probability (packet_loss) or extra delay [s] (delay), else 0. where: the
    fault's place in the file (``faults[k]``), for problem lines.
    """

    kind: Literal["link_break", "packet_loss", "delay", "stop_agent"]
    where: str
    start_s: float
    end_s: float | None = None
    source: int | None = None
    target: int | None = None
    agent: int | None = None
    value: float = 0.0


@dataclass(frozen=True)
class Bounds:
    """Known bounds Delta_x, Delta_y, Delta_omega of Eq. (2) and omega_M of Sec. 4."""

    delta_x: float
    delta_y: float
    delta_omega: float
    omega_max_rad_s: float


@dataclass(frozen=True)
class Timing:
    """Run length, control rate, lockstep/realtime (docs/design.md#time) and timeouts."""

    duration_s: float
    control_rate_hz: float
    mode: Literal["lockstep", "realtime"]
    link_timeout_s: float
    max_substep_s: float
    agent_timeout_s: float
    command_timeout_s: float
    on_command_timeout: Literal["zero", "hold"]
    startup_timeout_s: float
    lockstep_delivery: Literal["best_effort", "reliable"]
    resend_s: float

    @property
    def period_s(self) -> float:
        """Control period h [s]."""
        return 1.0 / self.control_rate_hz


@dataclass(frozen=True)
class Simulation:
    """Simulator options: RNG seed for packet loss, divergence bound [m/s], /sim/markers rate [Hz] (0 = none)."""

    seed: int
    max_speed_mps: float
    markers_rate_hz: float


@dataclass(frozen=True)
class Record:
    """Recording options; an empty ``topics`` means every hetform topic."""

    enabled: bool
    topics: tuple[str, ...]


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (see ``docs/scenarios.md``).

    ``gains``, ``disturbance``, ``controller`` and ``noise`` are the defaults (each agent holds its
    own, overrides applied); ``warnings`` holds the warnings of ``hetform_bringup.check.load_checked``.
    """

    name: str
    description: str
    source: str
    vehicles: tuple[VehicleSpec, ...]
    leader: Leader
    agents: tuple[Agent, ...]
    pattern: Pattern | None
    gains: Gains
    disturbance: Disturbance
    linear_law: Literal["remark3", "paper"]
    bounds: Bounds
    faults: tuple[Fault, ...]
    timing: Timing
    simulation: Simulation
    record: Record
    warnings: tuple[Problem, ...] = ()
    controller: ControllerSpec = ControllerSpec()
    noise: SensorNoise = NO_NOISE

    @property
    def ids(self) -> tuple[int, ...]:
        """Every agent id, the leader 0 first, followers in file order."""
        return (LEADER_ID,) + tuple(a.id for a in self.agents)

    def vehicle(self, name: str) -> VehicleSpec:
        """A vehicle definition by name.

        :raises KeyError: if there is none.
        """
        for spec in self.vehicles:
            if spec.name == name:
                return spec
        raise KeyError(name)

    def agent(self, agent_id: int) -> Agent:
        """A follower by id.

        :raises KeyError: if there is none (the leader is :attr:`leader`).
        """
        for agent in self.agents:
            if agent.id == agent_id:
                return agent
        raise KeyError(agent_id)

    def vehicle_of(self, agent_id: int) -> VehicleSpec | None:
        """The vehicle of an agent; None for a virtual leader.

        :raises KeyError: for an unknown id.
        """
        if agent_id == LEADER_ID:
            return None if self.leader.vehicle is None else self.vehicle(self.leader.vehicle)
        return self.vehicle(self.agent(agent_id).vehicle)

    @property
    def node_ids(self) -> tuple[int, ...]:
        """Agents that run a controller node: the followers, and the leader if it is a vehicle."""
        return self.ids if self.leader.type == "vehicle" else tuple(a.id for a in self.agents)

    def edges(self) -> tuple[tuple[int, int, Neighbor], ...]:
        """Every edge as (source j, target i, neighbor entry), in file order."""
        return tuple((n.id, a.id, n) for a in self.agents for n in a.neighbors)

    def agent_stops(self) -> dict[int, float]:
        """Agent id -> start [s] of its ``stop_agent`` fault: when its process is to end."""
        return {f.agent: f.start_s for f in self.faults if f.kind == STOP_AGENT}
