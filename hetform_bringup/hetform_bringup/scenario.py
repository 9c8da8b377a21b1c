"""Scenario files: YAML -> validated, frozen dataclasses.

A scenario is one run of the formation problem of Sec. 2.4: the vehicles (model (1) kinds and
their parameters), the leader and its path, the followers with their neighbors N_i, weights
w_ij and offsets d_ij(t) of Eq. (5), the gains of Theorem 1 / Remark 3, the disturbances of
model (1), link faults, timing and recording. ``docs/scenarios.md`` is the annotated reference.

This module checks the schema: structure, types, names and ids, and that every expression
parses (``hetform_agent.expression``, whitelisted names only). Whether the scenario satisfies
the paper's assumptions and gain conditions is :mod:`hetform_bringup.check`'s business.
Every problem found is collected (not just the first) as a :class:`Problem`; any error raises
:class:`ScenarioError` carrying them all.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Iterable, Literal, Mapping

import yaml

from hetform_agent.common import LEADER_ID, LINK_TIMEOUT_PERIODS, MODES, PHI_FLOOR, PHI_PERIODS, Vec2, is_number
from hetform_agent.controller import (
    CONTROLLER_OPTIONS, CONTROLLER_PRESETS, DEFAULT_PRESET, LINEAR_LAWS, ControllerConfig, controller_preset,
)
from hetform_agent.guidance import GUIDANCE_KINDS
from hetform_agent.expression import Expression, ExpressionError, format_number
from hetform_agent.offsets import linear_offset_texts, rotating_offset_texts
from hetform_agent.paths import PathError, WaypointPath, circle_path, line_path, make_path, sine_path
from hetform_agent.paths import Path as ReferencePath
from hetform_agent.switching import SWITCHING_KINDS
from hetform_agent.vehicles import VEHICLE_KINDS, Vehicle, VehicleParameterError, make_vehicle
from hetform_sim.plant import MAX_SUBSTEP_S
from hetform_sim.world_config import NO_NOISE, NOISE_PRESETS, SensorNoise

Level = Literal["error", "warning"]
Pose = tuple[float, float, float]

DEFAULT_CONTROL_RATE_HZ = 100.0
DEFAULT_AGENT_TIMEOUT_S = 5.0
DEFAULT_COMMAND_TIMEOUT_PERIODS = 5.0
"""command_timeout_s (the actuator watchdog, docs/faults.md) defaults to this many control periods."""
ON_COMMAND_TIMEOUT = ("zero", "hold")
DEFAULT_OMEGA_MAX_RAD_S = 2.0
"""omega_M of Sec. 4 (|omega_i| <= omega_M) for the k1 condition when a scenario gives none."""
DEFAULT_GAINS = {"lambda": ControllerConfig.lambda_, "k1": ControllerConfig.k1, "k2": ControllerConfig.k2,
                 "c": ControllerConfig.c, "omega_min": ControllerConfig.omega_min}
"""Gains used where a scenario gives none; phi is rate-aware (see :func:`default_phi`)."""
GAIN_KEYS = ("lambda", "k1", "k2", "c", "phi", "omega_min")
DISTURBANCE_KEYS = ("delta_x", "delta_y", "delta_omega")
CURRENT_KEY = "current_mps2"
"""``disturbance:`` key of a constant current: a sway force per unit mass on vessels [m/s^2]."""
LOS_KEYS = tuple(key for key in CONTROLLER_OPTIONS if key.startswith("los_"))
"""``controller:`` gains of the LOS guidance (docs/guidance.md)."""
_LOS_POSITIVE_KEYS = ("los_k_l", "los_c_max", "los_t_max", "los_e_i")
NOISE_KEYS = ("heading_rad", "velocity_mps", "yaw_rate_rad_s", "acceleration_mps2", "yaw_acceleration_rad_s2",
              "relative_position_m", "relative_heading_rad")
"""``noise:`` keys besides ``preset``: standard deviations of :class:`hetform_sim.world_config.SensorNoise`."""
STOP_AGENT = "stop_agent"
FAULT_TYPES = ("link_break", "packet_loss", "delay", STOP_AGENT)
PATH_TYPES = ("line", "sine", "circle", "expression", "waypoints")
SCENARIO_SUFFIXES = (".yaml", ".yml")


def default_phi(control_rate_hz: float) -> float:
    """Rate-aware default width phi of the tanh(./phi) layer replacing sign() in Eq. (21) and Remark 3.

    The sampled layer is stable only for h*k/phi < 2 (docs/design.md#boundary-layer).

    :param control_rate_hz: control rate 1/h [Hz].
    :returns: phi = max(0.01, 5 h).
    """
    return max(PHI_FLOOR, PHI_PERIODS / control_rate_hz)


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


# ---------------------------------------------------------------------------------------------
# The validated scenario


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


# ---------------------------------------------------------------------------------------------
# Loading


class _StrictLoader(yaml.SafeLoader):
    """yaml.SafeLoader that rejects a key given twice in one mapping (safe_load keeps the last)."""

    def construct_mapping(self, node: yaml.Node, deep: bool = False) -> dict:
        if isinstance(node, yaml.MappingNode):
            self.flatten_mapping(node)
            seen: set = set()
            for key_node, _ in node.value:
                key = self.construct_object(key_node, deep=True)
                try:
                    duplicate = key in seen
                except TypeError:
                    continue  # unhashable: the base constructor reports it
                if duplicate:
                    raise yaml.constructor.ConstructorError(
                        "while constructing a mapping", node.start_mark,
                        f"found duplicate key {key!r}", key_node.start_mark)
                seen.add(key)
        return super().construct_mapping(node, deep)


def shipped_scenarios() -> dict[str, Path]:
    """The scenarios shipped in ``hetform_bringup/scenarios``, by name."""
    folder = resources.files("hetform_bringup") / "scenarios"
    return {Path(str(f)).stem: Path(str(f)) for f in sorted(folder.iterdir(), key=lambda f: f.name)
            if f.name.endswith(SCENARIO_SUFFIXES)}


def resolve(name_or_path: str | Path) -> Path:
    """A scenario file: an existing path, or the name of a shipped scenario.

    :raises ScenarioError: if it is neither.
    """
    path = Path(name_or_path)
    if path.exists():
        return path
    shipped = shipped_scenarios()
    stem = path.stem if path.suffix in SCENARIO_SUFFIXES and path.parent == Path(".") else str(path)
    if stem in shipped:
        return shipped[stem]
    raise ScenarioError(str(name_or_path), [Problem(
        "error", "", f"no such file, nor a shipped scenario (shipped: {', '.join(shipped)})")])


def load(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    :param path: a YAML file.
    :returns: the scenario, with any schema warnings in ``warnings``.
    :raises ScenarioError: if the file cannot be read, is not YAML, or has schema errors.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        raise ScenarioError(path.name, [Problem("error", "", f"cannot read the file: {reason}")]) from None
    return loads(text, source=path.name, name=path.stem)


def loads(text: str, source: str = "<scenario>", name: str = "scenario") -> Scenario:
    """Validate a scenario given as YAML text.

    :param text: the YAML document.
    :param source: file name used in problem lines.
    :param name: scenario name if the document gives none.
    :returns: the scenario.
    :raises ScenarioError: on a YAML syntax error (with line and column) or schema errors.
    """
    try:
        document = yaml.load(text, Loader=_StrictLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        message = f"invalid YAML: {err.problem or err.context}"
        raise ScenarioError(source, [Problem("error", where, message)]) from None
    except yaml.YAMLError as err:
        raise ScenarioError(source, [Problem("error", "", f"invalid YAML: {err}")]) from None
    parser = _Parser()
    scenario = parser.scenario(document, source, name)
    if scenario is None or any(p.level == "error" for p in parser.problems):
        raise ScenarioError(source, parser.problems)
    return scenario


# ---------------------------------------------------------------------------------------------
# The parser: every method records problems and returns None (or a fallback) on bad input


_MISSING: Any = object()


def _at(where: str, key: object) -> str:
    """Path of a mapping child, ``where.key``."""
    return f"{where}.{key}" if where else str(key)


def _item(where: str, index: int) -> str:
    """Path of a list element, ``where[index]``."""
    return f"{where}[{index}]"


def _show(value: object) -> str:
    """A short rendering of a YAML value for messages."""
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _is_id(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _listed_ids(agents: object) -> dict[int, int]:
    """Integer ids of a raw ``agents`` list -> index of their first entry."""
    ids: dict[int, int] = {}
    for k, entry in enumerate(agents if isinstance(agents, list) else ()):
        if isinstance(entry, dict) and _is_id(entry.get("id")):
            ids.setdefault(entry["id"], k)
    return ids


def describe_ids(ids: Iterable[int]) -> str:
    """Compact text of a set of ids, e.g. ``'0-5, 7'``."""
    ordered = sorted(set(ids))
    runs: list[str] = []
    start = prev = None
    for i in ordered + [None]:
        if start is not None and i is not None and i == prev + 1:
            prev = i
            continue
        if start is not None:
            runs.append(str(start) if start == prev else f"{start}-{prev}")
        start = prev = i
    return ", ".join(runs)


class _Parser:
    """Turns the YAML document into a :class:`Scenario`, collecting every problem."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def error(self, where: str, message: str) -> None:
        self.problems.append(Problem("error", where, message))

    # -- generic typed reads --------------------------------------------------------------------

    def mapping(self, value: object, where: str, required: Iterable[str] = (),
                optional: Iterable[str] = ()) -> dict | None:
        """``value`` if it is a mapping; unknown keys and missing required ones are reported
        (a missing key already suggested for a misspelt one is not reported twice)."""
        if not isinstance(value, dict):
            self.error(where, f"must be a mapping, got {_show(value)}")
            return None
        required = tuple(required)
        known = required + tuple(optional)
        suggested = set()
        for key in value:
            if key not in known:
                message, hint = _unknown_key(key, known)
                suggested.add(hint)
                self.error(_at(where, key) if isinstance(key, str) else where, message)
        for key in required:
            if key not in value and key not in suggested:
                self.error(_at(where, key), "missing (required)")
        return value

    def number(self, value: object, where: str, *, positive: bool = False,
               nonnegative: bool = False) -> float | None:
        if not is_number(value):
            self.error(where, f"must be a number, got {_show(value)}")
            return None
        number = float(value)
        if not math.isfinite(number):
            self.error(where, f"must be finite, got {_show(value)}")
        elif positive and number <= 0.0:
            self.error(where, f"must be positive, got {format_number(number)}")
        elif nonnegative and number < 0.0:
            self.error(where, f"must not be negative, got {format_number(number)}")
        else:
            return number
        return None

    def optional_number(self, m: dict, key: str, where: str, default: float, **kwargs: bool) -> float:
        if key not in m:
            return default
        number = self.number(m[key], _at(where, key), **kwargs)
        return default if number is None else number

    def integer(self, value: object, where: str, minimum: int | None = None) -> int | None:
        if not _is_id(value):
            self.error(where, f"must be an integer, got {_show(value)}")
            return None
        if minimum is not None and value < minimum:
            self.error(where, f"must be at least {minimum}, got {value}")
            return None
        return value

    def string(self, value: object, where: str, choices: tuple[str, ...] | None = None) -> str | None:
        if not isinstance(value, str):
            self.error(where, f"must be a string, got {_show(value)}")
            return None
        if choices is not None and value not in choices:
            hint = difflib.get_close_matches(value, choices, n=1)
            guess = f"did you mean '{hint[0]}'? " if hint else ""
            self.error(where, f"unknown value '{value}' ({guess}known: {', '.join(choices)})")
            return None
        return value

    def vector(self, value: object, where: str, size: int) -> tuple[float, ...] | None:
        if not isinstance(value, list) or len(value) != size:
            self.error(where, f"must be a list of {size} numbers, got {_show(value)}")
            return None
        numbers = [self.number(v, _item(where, k)) for k, v in enumerate(value)]
        return None if any(n is None for n in numbers) else tuple(numbers)  # type: ignore[arg-type]

    def expression(self, value: object, where: str) -> str | None:
        """An expression text in t (a number becomes its text)."""
        if is_number(value):
            try:
                return format_number(value)  # type: ignore[arg-type]
            except ExpressionError as err:
                self.error(where, str(err))
                return None
        if not isinstance(value, str):
            self.error(where, f"must be a number or an expression in t, got {_show(value)}")
            return None
        try:
            Expression.parse(value)
        except ExpressionError as err:
            self.error(where, str(err))
            return None
        return value.strip()

    # -- sections ------------------------------------------------------------------------------

    def scenario(self, doc: object, source: str, default_name: str) -> Scenario | None:
        if doc is None:
            self.error("", "the file is empty")
            return None
        top = self.mapping(doc, "", required=("vehicles", "leader", "agents", "timing"), optional=(
            "name", "description", "pattern", "gains", "linear_law", "bounds", "disturbance",
            "faults", "simulation", "record", "controller", "noise"))
        if top is None:
            return None
        name = self.string(top.get("name", default_name), "name") or default_name
        description = self.string(top.get("description", ""), "description") or ""
        timing = self.timing(top["timing"]) if "timing" in top else None
        vehicles = self.vehicles(top["vehicles"]) if "vehicles" in top else None
        gains = self.gains_defaults(top.get("gains", {}), timing)
        disturbance = self.disturbance(top.get("disturbance", {}), "disturbance",
                                       Disturbance("0", "0", "0"))
        linear_law = self.string(top.get("linear_law", "remark3"), "linear_law", LINEAR_LAWS) or "remark3"
        controller = self.controller_keys(top.get("controller", {}), "controller")
        noise = self.noise_keys(top.get("noise", {}), "noise")
        pattern = self.pattern(top["pattern"]) if "pattern" in top else None
        leader = (self.leader(top["leader"], vehicles, gains, disturbance, controller, noise)
                  if "leader" in top else None)
        agents = (self.agents(top["agents"], vehicles, gains, disturbance, pattern, controller, noise)
                  if "agents" in top else None)
        if pattern is not None:
            ids = {LEADER_ID} | set(_listed_ids(top.get("agents")))
            for vid, _ in pattern.vertices:
                if vid not in ids:
                    self.error(f"pattern.vertices.{vid}", f"unknown agent {vid} (agents: {describe_ids(ids)})")
        bounds = self.bounds(top.get("bounds", {}))
        faults = self.faults(top.get("faults", []), leader, agents or ())
        simulation = self.simulation(top.get("simulation", {}))
        record = self.record(top.get("record", {}))
        if None in (timing, vehicles, leader, agents, bounds, faults, simulation, record):
            return None
        return Scenario(name=name, description=description.strip(), source=source,
                        vehicles=tuple(vehicles.values()), leader=leader, agents=agents,
                        pattern=pattern, gains=gains, disturbance=disturbance, linear_law=linear_law,
                        bounds=bounds, faults=faults, timing=timing, simulation=simulation,
                        record=record, warnings=tuple(p for p in self.problems if p.level == "warning"),
                        controller=_controller_spec(controller), noise=_sensor_noise(noise))

    def timing(self, value: object) -> Timing | None:
        m = self.mapping(value, "timing", required=("duration_s",), optional=(
            "control_rate_hz", "mode", "link_timeout_s", "max_substep_s", "agent_timeout_s", "command_timeout_s",
            "on_command_timeout"))
        if m is None:
            return None
        duration = self.number(m["duration_s"], "timing.duration_s", positive=True) if "duration_s" in m else None
        rate = self.optional_number(m, "control_rate_hz", "timing", DEFAULT_CONTROL_RATE_HZ, positive=True)
        mode = self.string(m.get("mode", "lockstep"), "timing.mode", MODES) or "lockstep"
        link_timeout = self.optional_number(m, "link_timeout_s", "timing",
                                            LINK_TIMEOUT_PERIODS / rate, positive=True)
        substep = self.optional_number(m, "max_substep_s", "timing", MAX_SUBSTEP_S, positive=True)
        agent_timeout = self.optional_number(m, "agent_timeout_s", "timing", DEFAULT_AGENT_TIMEOUT_S,
                                             positive=True)
        command_timeout = self.optional_number(m, "command_timeout_s", "timing",
                                               DEFAULT_COMMAND_TIMEOUT_PERIODS / rate, positive=True)
        on_timeout = self.string(m.get("on_command_timeout", "zero"), "timing.on_command_timeout",
                                 ON_COMMAND_TIMEOUT) or "zero"
        if duration is None:
            return None
        return Timing(duration, rate, mode, link_timeout, substep, agent_timeout,  # type: ignore[arg-type]
                      command_timeout, on_timeout)

    def vehicles(self, value: object) -> dict[str, VehicleSpec] | None:
        if not isinstance(value, dict) or not value:
            self.error("vehicles", f"must be a non-empty mapping of vehicle names, got {_show(value)}")
            return None
        specs: dict[str, VehicleSpec] = {}
        ok = True
        for name, entry in value.items():
            where = f"vehicles.{name}"
            if not isinstance(name, str):
                self.error("vehicles", f"vehicle name {_show(name)} must be a string")
                ok = False
                continue
            spec = self.vehicle(name, entry, where)
            if spec is None:
                ok = False
            else:
                specs[name] = spec
        return specs if ok else None

    def vehicle(self, name: str, value: object, where: str) -> VehicleSpec | None:
        m = self.mapping(value, where, required=("kind", "parameters"), optional=("limits",))
        if m is None:
            return None
        kind = self.string(m.get("kind"), f"{where}.kind", tuple(sorted(VEHICLE_KINDS))) if "kind" in m else None
        params = m.get("parameters")
        set_name: str | None = None
        if isinstance(params, str):
            set_name = params
        elif isinstance(params, dict):
            bad = [k for k, v in params.items() if not is_number(v)]
            for key in bad:
                self.error(f"{where}.parameters.{key}", f"must be a number, got {_show(params[key])}")
            if bad:
                return None
        elif "parameters" in m:
            self.error(f"{where}.parameters",
                       f"must be a parameter set name or a mapping of parameters, got {_show(params)}")
            return None
        if kind is None or params is None:
            return None
        try:
            model = make_vehicle(kind, params)
        except VehicleParameterError as err:
            self.error(f"{where}.parameters", str(err))
            return None
        limits = self.limits(m.get("limits", {}), f"{where}.limits")
        if limits is None:
            return None
        return VehicleSpec(name, kind, set_name, model, *limits)

    def limits(self, value: object, where: str) -> tuple[Vec2 | None, Vec2 | None] | None:
        m = self.mapping(value, where, optional=("actuator_min", "actuator_max"))
        if m is None:
            return None
        low = self.vector(m["actuator_min"], f"{where}.actuator_min", 2) if "actuator_min" in m else None
        high = self.vector(m["actuator_max"], f"{where}.actuator_max", 2) if "actuator_max" in m else None
        if ("actuator_min" in m and low is None) or ("actuator_max" in m and high is None):
            return None
        if low is not None and high is not None and any(lo >= hi for lo, hi in zip(low, high)):
            self.error(where, f"actuator_min {list(low)} must be below actuator_max {list(high)}")
            return None
        return (None if low is None else (low[0], low[1])), (None if high is None else (high[0], high[1]))

    def gains_defaults(self, value: object, timing: Timing | None) -> Gains:
        rate = timing.control_rate_hz if timing is not None else DEFAULT_CONTROL_RATE_HZ
        base = Gains(DEFAULT_GAINS["lambda"], DEFAULT_GAINS["k1"], DEFAULT_GAINS["k2"],
                     DEFAULT_GAINS["c"], default_phi(rate), DEFAULT_GAINS["omega_min"])
        return self.gains(value, "gains", base)[0]

    def gains(self, value: object, where: str, base: Gains) -> tuple[Gains, frozenset[str]]:
        m = self.mapping(value, where, optional=GAIN_KEYS)
        if m is None:
            return base, frozenset()
        values = {key: base.value(key) for key in GAIN_KEYS}
        given = set()
        for key in GAIN_KEYS:
            if key in m:
                number = self.number(m[key], f"{where}.{key}")
                if number is not None:
                    values[key] = number
                    given.add(key)
        return Gains(values["lambda"], values["k1"], values["k2"], values["c"], values["phi"],
                     values["omega_min"]), frozenset(given)

    def disturbance(self, value: object, where: str, base: Disturbance) -> Disturbance:
        m = self.mapping(value, where, optional=DISTURBANCE_KEYS + (CURRENT_KEY,))
        if m is None:
            return base
        texts = dict(zip(DISTURBANCE_KEYS, base.texts))
        for key in DISTURBANCE_KEYS:
            if key in m:
                text = self.expression(m[key], f"{where}.{key}")
                if text is not None:
                    texts[key] = text
        current = base.current_mps2
        if CURRENT_KEY in m:
            number = self.number(m[CURRENT_KEY], f"{where}.{CURRENT_KEY}")
            if number is not None:
                current = number
        return Disturbance(texts["delta_x"], texts["delta_y"], texts["delta_omega"], current)

    def controller_keys(self, value: object, where: str) -> dict[str, Any]:
        """The valid keys of a ``controller:`` section (merged over the enclosing one by the caller)."""
        m = self.mapping(value, where, optional=("preset",) + CONTROLLER_OPTIONS)
        if m is None:
            return {}
        given: dict[str, Any] = {}
        for key, item in m.items():
            at = _at(where, key)
            if key in ("preset", "switching"):
                choice = self.string(item, at, tuple(CONTROLLER_PRESETS) if key == "preset" else SWITCHING_KINDS)
                if choice is not None:
                    given[key] = choice
            elif key in ("disturbance_estimate", "heading_corrector"):
                if isinstance(item, bool):
                    given[key] = item
                else:
                    self.error(at, f"must be true or false, got {_show(item)}")
            elif key == "guidance":
                choice = self.string(item, at, GUIDANCE_KINDS)
                if choice is not None:
                    given[key] = choice
            elif key in _LOS_POSITIVE_KEYS:
                number = self.number(item, at, positive=True)
                if number is not None:
                    given[key] = number
            elif key == "implicit_periods":
                number = self.number(item, at)
                if number is not None and number < 1.0:
                    self.error(at, f"must be at least 1 (1: deadbeat), got {format_number(number)}")
                elif number is not None:
                    given[key] = number
            elif key in CONTROLLER_OPTIONS:
                number = self.number(item, at, nonnegative=True)
                if number is not None:
                    given[key] = number
        return given

    def noise_keys(self, value: object, where: str) -> dict[str, Any]:
        """The valid keys of a ``noise:`` section (merged over the enclosing one by the caller)."""
        m = self.mapping(value, where, optional=("preset",) + NOISE_KEYS)
        if m is None:
            return {}
        given: dict[str, Any] = {}
        for key, item in m.items():
            if key == "preset":
                choice = self.string(item, _at(where, key), tuple(NOISE_PRESETS))
                if choice is not None:
                    given[key] = choice
            elif key in NOISE_KEYS:
                number = self.number(item, _at(where, key), nonnegative=True)
                if number is not None:
                    given[key] = number
        return given

    def pose(self, value: object, where: str) -> Pose | None:
        vector = self.vector(value, where, 3)
        return None if vector is None else (vector[0], vector[1], vector[2])

    def vehicle_ref(self, value: object, where: str, vehicles: dict[str, VehicleSpec] | None) -> str | None:
        if not isinstance(value, str):
            self.error(where, f"must be the name of a vehicle, got {_show(value)}")
            return None
        if vehicles is not None and value not in vehicles:
            hint = difflib.get_close_matches(value, list(vehicles), n=1)
            guess = f"did you mean '{hint[0]}'? " if hint else ""
            self.error(where, f"unknown vehicle '{value}' ({guess}known: {', '.join(vehicles)})")
            return None
        return value

    def leader(self, value: object, vehicles: dict[str, VehicleSpec] | None, gains: Gains,
               disturbance: Disturbance, controller: dict[str, Any], noise: dict[str, Any]) -> Leader | None:
        m = self.mapping(value, "leader", required=("type", "path"), optional=(
            "vehicle", "initial_pose", "gains", "disturbance", "neighbors", "controller", "noise"))
        if m is None:
            return None
        if "neighbors" in m:
            self.error("leader.neighbors", "the leader receives no information from other agents"
                       " (Assumption 2); remove its neighbors")
        kind = self.string(m["type"], "leader.type", ("vehicle", "virtual")) if "type" in m else None
        path = self.path(m["path"]) if "path" in m else None
        if kind == "virtual":
            for key in ("vehicle", "initial_pose", "gains", "disturbance", "controller", "noise"):
                if key in m:
                    self.error(f"leader.{key}", "a virtual leader has no plant or controller"
                               " (use type: vehicle)")
            if path is None:
                return None
            return Leader("virtual", path, None, None, None, frozenset(), None)
        if kind is None:
            return None
        for key in ("vehicle", "initial_pose"):
            if key not in m:
                self.error(f"leader.{key}", "missing (required for a vehicle leader)")
        name = self.vehicle_ref(m["vehicle"], "leader.vehicle", vehicles) if "vehicle" in m else None
        pose = self.pose(m["initial_pose"], "leader.initial_pose") if "initial_pose" in m else None
        own_gains, overrides = self.gains(m.get("gains", {}), "leader.gains", gains)
        own_disturbance = self.disturbance(m.get("disturbance", {}), "leader.disturbance", disturbance)
        own_controller = {**controller, **self.controller_keys(m.get("controller", {}), "leader.controller")}
        own_noise = {**noise, **self.noise_keys(m.get("noise", {}), "leader.noise")}
        if path is None or name is None or pose is None:
            return None
        return Leader("vehicle", path, name, pose, own_gains, overrides, own_disturbance,
                      _controller_spec(own_controller), _sensor_noise(own_noise))

    def path(self, value: object) -> PathSpec | None:
        where = "leader.path"
        if not isinstance(value, dict):
            self.error(where, f"must be a mapping with a type ({', '.join(PATH_TYPES)}), got {_show(value)}")
            return None
        form = self.string(value.get("type"), f"{where}.type", PATH_TYPES) if "type" in value else None
        if "type" not in value:
            self.error(f"{where}.type", f"missing (one of {', '.join(PATH_TYPES)})")
        if form is None:
            return None
        return _PATH_READERS[form](self, value, where)

    def _expression_path(self, form: str, build: Callable[[], Any]) -> PathSpec | None:
        try:
            path = build()
        except (ExpressionError, PathError) as err:
            self.error("leader.path", str(err))
            return None
        return PathSpec(form, "expression", path.x.text, path.y.text, (), 0.0)

    def line(self, m: dict, where: str) -> PathSpec | None:
        if self.mapping(m, where, required=("type", "speed_mps"), optional=("heading_rad", "start")) is None:
            return None
        speed = self.number(m["speed_mps"], f"{where}.speed_mps") if "speed_mps" in m else None
        heading = self.optional_number(m, "heading_rad", where, 0.0)
        start = self.vector(m["start"], f"{where}.start", 2) if "start" in m else (0.0, 0.0)
        if speed is None or start is None:
            return None
        return self._expression_path("line", lambda: line_path(speed, heading, (start[0], start[1])))

    def sine(self, m: dict, where: str) -> PathSpec | None:
        if self.mapping(m, where, required=("type",),
                        optional=("amplitude_m", "frequency_rad_s", "speed_mps")) is None:
            return None
        amplitude = self.optional_number(m, "amplitude_m", where, 1.0)
        frequency = self.optional_number(m, "frequency_rad_s", where, 1.0)
        speed = self.optional_number(m, "speed_mps", where, 1.0)
        return self._expression_path("sine", lambda: sine_path(amplitude, frequency, speed))

    def circle(self, m: dict, where: str) -> PathSpec | None:
        if self.mapping(m, where, required=("type", "radius_m", "rate_rad_s"),
                        optional=("center", "phase_rad")) is None:
            return None
        radius = self.number(m["radius_m"], f"{where}.radius_m", positive=True) if "radius_m" in m else None
        rate = self.number(m["rate_rad_s"], f"{where}.rate_rad_s") if "rate_rad_s" in m else None
        center = self.vector(m["center"], f"{where}.center", 2) if "center" in m else (0.0, 0.0)
        phase = self.optional_number(m, "phase_rad", where, 0.0)
        if radius is None or rate is None or center is None:
            return None
        return self._expression_path("circle", lambda: circle_path(radius, rate, (center[0], center[1]), phase))

    def expression_path(self, m: dict, where: str) -> PathSpec | None:
        if self.mapping(m, where, required=("type", "x", "y")) is None:
            return None
        x = self.expression(m["x"], f"{where}.x") if "x" in m else None
        y = self.expression(m["y"], f"{where}.y") if "y" in m else None
        if x is None or y is None:
            return None
        return PathSpec("expression", "expression", x, y, (), 0.0)

    def waypoints(self, m: dict, where: str) -> PathSpec | None:
        if self.mapping(m, where, required=("type", "points", "speed_mps")) is None:
            return None
        points_value = m.get("points")
        points: list[Vec2] = []
        if not isinstance(points_value, list) or len(points_value) < 2:
            if "points" in m:
                self.error(f"{where}.points",
                           f"must be a list of at least 2 [x, y] points, got {_show(points_value)}")
            return None
        for k, p in enumerate(points_value):
            vector = self.vector(p, f"{where}.points[{k}]", 2)
            if vector is not None:
                points.append((vector[0], vector[1]))
        speed = self.number(m["speed_mps"], f"{where}.speed_mps", positive=True) if "speed_mps" in m else None
        if len(points) != len(points_value) or speed is None:
            return None
        try:
            WaypointPath(tuple(points), speed)
        except PathError as err:
            self.error(where, str(err))
            return None
        return PathSpec("waypoints", "waypoints", "", "", tuple(points), speed)

    def pattern(self, value: object) -> Pattern | None:
        m = self.mapping(value, "pattern", required=("vertices",), optional=("rate_rad_s", "phase_rad"))
        if m is None:
            return None
        rate = self.optional_number(m, "rate_rad_s", "pattern", 0.0)
        phase = self.optional_number(m, "phase_rad", "pattern", 0.0)
        raw = m.get("vertices")
        if not isinstance(raw, dict) or not raw:
            if "vertices" in m:
                self.error("pattern.vertices", f"must be a mapping of agent id -> position, got {_show(raw)}")
            return None
        vertices = []
        for vid, spec in raw.items():
            where = f"pattern.vertices.{vid}"
            if not _is_id(vid) or vid < 0:
                self.error(where, "vertex keys must be agent ids (integers)")
                continue
            position = self.vertex(spec, where)
            if position is not None:
                vertices.append((vid, position))
        return Pattern(rate, phase, tuple(vertices))

    def vertex(self, value: object, where: str) -> Vec2 | None:
        """A pattern position: [x, y], or {radius, angle_deg} measured CCW from the x axis."""
        if isinstance(value, dict):
            m = self.mapping(value, where, required=("radius", "angle_deg"))
            if m is None or "radius" not in m or "angle_deg" not in m:
                return None
            radius = self.number(m["radius"], f"{where}.radius", nonnegative=True)
            angle = self.number(m["angle_deg"], f"{where}.angle_deg")
            if radius is None or angle is None:
                return None
            return radius * math.cos(math.radians(angle)), radius * math.sin(math.radians(angle))
        if isinstance(value, list):
            vector = self.vector(value, where, 2)
            return None if vector is None else (vector[0], vector[1])
        self.error(where, f"must be [x, y] or {{radius, angle_deg}}, got {_show(value)}")
        return None

    def agents(self, value: object, vehicles: dict[str, VehicleSpec] | None, gains: Gains,
               disturbance: Disturbance, pattern: Pattern | None, controller: dict[str, Any],
               noise: dict[str, Any]) -> tuple[Agent, ...] | None:
        if not isinstance(value, list) or not value:
            self.error("agents", f"must be a non-empty list of followers, got {_show(value)}")
            return None
        ids = _listed_ids(value)
        for k, entry in enumerate(value):
            if isinstance(entry, dict) and _is_id(entry.get("id")) and ids[entry["id"]] != k:
                self.error(f"agents[{k}].id", f"agent {entry['id']} is already agents[{ids[entry['id']]}]")
        known = {LEADER_ID} | set(ids)
        agents = [self.agent(entry, f"agents[{k}]", vehicles, gains, disturbance, pattern, known, controller, noise)
                  for k, entry in enumerate(value)]
        if any(a is None for a in agents):
            return None
        return tuple(agents)  # type: ignore[arg-type]

    def agent(self, value: object, where: str, vehicles: dict[str, VehicleSpec] | None, gains: Gains,
              disturbance: Disturbance, pattern: Pattern | None, known: set[int], controller: dict[str, Any],
              noise: dict[str, Any]) -> Agent | None:
        m = self.mapping(value, where, required=("id", "vehicle", "initial_pose", "neighbors"),
                         optional=("gains", "disturbance", "controller", "noise"))
        if m is None:
            return None
        agent_id = self.integer(m["id"], f"{where}.id") if "id" in m else None
        if agent_id == LEADER_ID:
            self.error(f"{where}.id", "id 0 is the leader; followers are numbered from 1")
            agent_id = None
        elif agent_id is not None and agent_id < 0:
            self.error(f"{where}.id", f"must be a positive integer, got {agent_id}")
            agent_id = None
        name = self.vehicle_ref(m["vehicle"], f"{where}.vehicle", vehicles) if "vehicle" in m else None
        pose = self.pose(m["initial_pose"], f"{where}.initial_pose") if "initial_pose" in m else None
        own_gains, overrides = self.gains(m.get("gains", {}), f"{where}.gains", gains)
        own_disturbance = self.disturbance(m.get("disturbance", {}), f"{where}.disturbance", disturbance)
        own_controller = {**controller, **self.controller_keys(m.get("controller", {}), f"{where}.controller")}
        own_noise = {**noise, **self.noise_keys(m.get("noise", {}), f"{where}.noise")}
        neighbors = (self.neighbors(m["neighbors"], f"{where}.neighbors", agent_id, pattern, known)
                     if "neighbors" in m else None)
        if agent_id is None or name is None or pose is None or neighbors is None:
            return None
        return Agent(agent_id, name, pose, neighbors, own_gains, overrides, own_disturbance,
                     _controller_spec(own_controller), _sensor_noise(own_noise))

    def neighbors(self, value: object, where: str, agent_id: int | None, pattern: Pattern | None,
                  known: set[int]) -> tuple[Neighbor, ...] | None:
        """N_i as ``{j: w_ij}`` or a list of ``j`` / ``{id, weight, offset}`` (weights default to equal)."""
        if isinstance(value, dict):
            entries = [(f"{where}.{j}", {"id": j, "weight": w}) for j, w in value.items()]
        elif isinstance(value, list):
            entries = [(_item(where, k), e if isinstance(e, dict) else {"id": e}) for k, e in enumerate(value)]
        else:
            self.error(where, f"must be a mapping {{id: weight}} or a list of neighbors, got {_show(value)}")
            return None
        result: list[Neighbor] = []
        seen: set[int] = set()
        ok = True
        for entry_where, entry in entries:
            neighbor = self.neighbor(entry, entry_where, agent_id, pattern, known, len(entries))
            if neighbor is None:
                ok = False
                continue
            if neighbor.id in seen:
                self.error(entry_where, f"neighbor {neighbor.id} is listed twice")
                ok = False
            seen.add(neighbor.id)
            result.append(neighbor)
        return tuple(result) if ok else None

    def neighbor(self, m: dict, where: str, agent_id: int | None, pattern: Pattern | None,
                 known: set[int], count: int) -> Neighbor | None:
        if self.mapping(m, where, required=("id",), optional=("weight", "offset")) is None:
            return None
        j = m.get("id")
        if not _is_id(j):
            self.error(where, f"neighbor must be an agent id (integer), got {_show(j)}")
            return None
        if j not in known:
            self.error(where, f"unknown agent {j} (agents: {describe_ids(known)})")
            return None
        weight = self.number(m["weight"], f"{where}.weight") if "weight" in m else 1.0 / count
        offset = self.offset(m.get("offset", _MISSING), f"{where}.offset", agent_id, j, pattern)
        if weight is None or offset is None:
            return None
        return Neighbor(j, weight, offset)

    def offset(self, value: object, where: str, i: int | None, j: int, pattern: Pattern | None) -> OffsetSpec | None:
        """d_ij: from the pattern, [x, y] (numbers or expressions), or {type: constant|linear|expression|pattern}."""
        if value is _MISSING or (isinstance(value, dict) and value.get("type") == "pattern"):
            if isinstance(value, dict):
                self.mapping(value, where, required=("type",))
            return self.pattern_offset(where, i, j, pattern)
        if isinstance(value, list):
            if len(value) != 2:
                self.error(where, f"must be [x, y], got a list of {len(value)}")
                return None
            x, y = self.expression(value[0], _item(where, 0)), self.expression(value[1], _item(where, 1))
            if x is None or y is None:
                return None
            form = "constant" if is_number(value[0]) and is_number(value[1]) else "expression"
            return OffsetSpec(form, x, y)
        if not isinstance(value, dict):
            self.error(where, f"must be [x, y] or a mapping with a type, got {_show(value)}")
            return None
        form = self.string(value.get("type"), f"{where}.type", ("constant", "linear", "expression", "pattern"))
        if form == "constant":
            if self.mapping(value, where, required=("type", "value")) is None or "value" not in value:
                return None
            vector = self.vector(value["value"], f"{where}.value", 2)
            if vector is None:
                return None
            return OffsetSpec("constant", format_number(vector[0]), format_number(vector[1]))
        if form == "linear":
            if self.mapping(value, where, required=("type", "initial", "rate")) is None:
                return None
            a = self.vector(value["initial"], f"{where}.initial", 2) if "initial" in value else None
            b = self.vector(value["rate"], f"{where}.rate", 2) if "rate" in value else None
            if a is None or b is None:
                return None
            return OffsetSpec("linear", *linear_offset_texts((a[0], a[1]), (b[0], b[1])))
        if form == "expression":
            if self.mapping(value, where, required=("type", "x", "y")) is None:
                return None
            x = self.expression(value["x"], f"{where}.x") if "x" in value else None
            y = self.expression(value["y"], f"{where}.y") if "y" in value else None
            return None if x is None or y is None else OffsetSpec("expression", x, y)
        return None

    def pattern_offset(self, where: str, i: int | None, j: int, pattern: Pattern | None) -> OffsetSpec | None:
        if pattern is None:
            self.error(where, "no offset given and the scenario has no pattern")
            return None
        if i is None:
            return None
        p_i, p_j = pattern.vertex(i), pattern.vertex(j)
        for agent, position in ((i, p_i), (j, p_j)):
            if position is None:
                self.error(where, f"no offset given and pattern.vertices has no vertex for agent {agent}")
        if p_i is None or p_j is None:
            return None
        return OffsetSpec("pattern", *rotating_offset_texts(p_i, p_j, pattern.rate_rad_s, pattern.phase_rad))

    def bounds(self, value: object) -> Bounds | None:
        m = self.mapping(value, "bounds", optional=DISTURBANCE_KEYS + ("omega_max_rad_s",))
        if m is None:
            return None
        values = [self.optional_number(m, key, "bounds", 0.0, nonnegative=True) for key in DISTURBANCE_KEYS]
        omega_max = self.optional_number(m, "omega_max_rad_s", "bounds", DEFAULT_OMEGA_MAX_RAD_S, positive=True)
        return Bounds(values[0], values[1], values[2], omega_max)

    def faults(self, value: object, leader: Leader | None, agents: tuple[Agent, ...]) -> tuple[Fault, ...] | None:
        if not isinstance(value, list):
            self.error("faults", f"must be a list, got {_show(value)}")
            return None
        edges = {(n.id, a.id) for a in agents for n in a.neighbors}
        processes = {a.id for a in agents}
        if leader is not None and leader.type == "vehicle":
            processes.add(LEADER_ID)
        faults = [self.fault(entry, f"faults[{k}]", edges, processes, agents) for k, entry in enumerate(value)]
        return None if any(f is None for f in faults) else tuple(faults)  # type: ignore[arg-type]

    def fault(self, value: object, where: str, edges: set[tuple[int, int]], processes: set[int],
              agents: tuple[Agent, ...]) -> Fault | None:
        if not isinstance(value, dict) or "type" not in value:
            self.error(where, f"must be a mapping with a type ({', '.join(FAULT_TYPES)}), got {_show(value)}")
            return None
        kind = self.string(value["type"], f"{where}.type", FAULT_TYPES)
        if kind is None:
            return None
        if kind == STOP_AGENT:
            if self.mapping(value, where, required=("type", "id", "at_s")) is None:
                return None
            agent = self.integer(value["id"], f"{where}.id") if "id" in value else None
            start = self.number(value["at_s"], f"{where}.at_s", nonnegative=True) if "at_s" in value else None
            if agent is not None and agent not in processes:
                self.error(f"{where}.id", f"agent {agent} runs no process (processes: {describe_ids(processes)})")
                return None
            if agent is None or start is None:
                return None
            return Fault(STOP_AGENT, where, start, agent=agent)
        amount_key = _FAULT_AMOUNTS[kind]
        required = ("type", "edge") + (("at_s",) if kind == "link_break" else ()) + tuple(
            k for k in (amount_key,) if k)
        optional = ("until_s",) if kind == "link_break" else ("at_s", "until_s")
        if self.mapping(value, where, required=required, optional=optional) is None:
            return None
        edge = self.edge(value["edge"], f"{where}.edge", edges, agents) if "edge" in value else None
        start = self.optional_number(value, "at_s", where, 0.0, nonnegative=True)
        end = self.number(value["until_s"], f"{where}.until_s") if "until_s" in value else None
        if end is not None and end <= start:
            self.error(f"{where}.until_s", f"must be after at_s = {format_number(start)}, got {format_number(end)}")
            return None
        amount = self.fault_amount(value, where, amount_key) if amount_key else 0.0
        if edge is None or amount is None or not all(k in value for k in required):
            return None
        return Fault(kind, where, start, end, source=edge[0], target=edge[1], value=amount)  # type: ignore[arg-type]

    def fault_amount(self, value: dict, where: str, key: str) -> float | None:
        """A packet loss probability in [0, 1] or a delay in seconds."""
        if key not in value:
            return None
        amount = self.number(value[key], f"{where}.{key}", nonnegative=True)
        if key == "probability" and amount is not None and amount > 1.0:
            self.error(f"{where}.{key}", f"must be at most 1, got {format_number(amount)}")
            return None
        return amount

    def edge(self, value: object, where: str, edges: set[tuple[int, int]],
             agents: tuple[Agent, ...]) -> tuple[int, int] | None:
        """An edge j -> i as ``"j->i"`` or ``[j, i]``; it must be one of the graph's edges."""
        pair: list[object] | None = None
        if isinstance(value, str) and value.count("->") == 1:
            left, right = (part.strip() for part in value.split("->"))
            if left.isdigit() and right.isdigit():
                pair = [int(left), int(right)]
        elif isinstance(value, list) and len(value) == 2:
            pair = value
        if pair is None or not all(_is_id(p) for p in pair):
            self.error(where, f"must be \"source->target\" or [source, target], got {_show(value)}")
            return None
        source, target = pair  # type: ignore[misc]
        if (source, target) not in edges:
            inputs = next((a.neighbors for a in agents if a.id == target), None)
            listens = (f"agent {target} listens to {', '.join(str(n.id) for n in inputs)}" if inputs
                       else f"agent {target} has no neighbors" if inputs is not None
                       else f"there is no follower {target}")
            self.error(where, f"no edge {source}->{target} in the graph ({listens})")
            return None
        return source, target  # type: ignore[return-value]

    def simulation(self, value: object) -> Simulation | None:
        m = self.mapping(value, "simulation", optional=("seed", "max_speed_mps", "markers_rate_hz"))
        if m is None:
            return None
        seed = self.integer(m["seed"], "simulation.seed", minimum=0) if "seed" in m else 0
        max_speed = self.optional_number(m, "max_speed_mps", "simulation", 50.0, positive=True)
        markers = self.optional_number(m, "markers_rate_hz", "simulation", 5.0, nonnegative=True)
        return None if seed is None else Simulation(seed, max_speed, markers)

    def record(self, value: object) -> Record | None:
        m = self.mapping(value, "record", optional=("enabled", "topics"))
        if m is None:
            return None
        enabled = m.get("enabled", True)
        if not isinstance(enabled, bool):
            self.error("record.enabled", f"must be true or false, got {_show(enabled)}")
            return None
        topics = m.get("topics", [])
        if not isinstance(topics, list):
            self.error("record.topics", f"must be a list of topic names, got {_show(topics)}")
            return None
        for k, topic in enumerate(topics):
            if not isinstance(topic, str) or not topic.startswith("/"):
                self.error(f"record.topics[{k}]",
                           f"must be an absolute topic name like '/sim/ground_truth', got {_show(topic)}")
                return None
        return Record(enabled, tuple(topics))


_FAULT_AMOUNTS = {"link_break": None, "packet_loss": "probability", "delay": "seconds"}
"""The key of each link fault's amount (Fault.value)."""

_PATH_READERS: dict[str, Callable[[_Parser, dict, str], PathSpec | None]] = {
    "line": _Parser.line, "sine": _Parser.sine, "circle": _Parser.circle,
    "expression": _Parser.expression_path, "waypoints": _Parser.waypoints,
}


def _controller_spec(keys: Mapping[str, Any]) -> ControllerSpec:
    """A ``controller:`` section (global keys merged with an agent's) as a ControllerSpec."""
    return ControllerSpec(keys.get("preset", DEFAULT_PRESET),
                          tuple((key, keys[key]) for key in CONTROLLER_OPTIONS if key in keys))


def _sensor_noise(keys: Mapping[str, Any]) -> SensorNoise:
    """A ``noise:`` section (global keys merged with an agent's): the preset's deviations, then the given ones."""
    base = NOISE_PRESETS[keys.get("preset", "none")]
    return SensorNoise(**{key: float(keys.get(key, getattr(base, key))) for key in NOISE_KEYS})


def _unknown_key(key: object, known: tuple[str, ...]) -> tuple[str, str | None]:
    """Message for a key the schema does not know, and the known key it probably meant."""
    if not isinstance(key, str):
        return f"unexpected key {_show(key)} (known: {', '.join(known)})", None
    hint = difflib.get_close_matches(key, known, n=1)
    if hint:
        return f"unknown key '{key}' (did you mean '{hint[0]}'?)", hint[0]
    return f"unknown key '{key}' (known: {', '.join(known)})", None


__all__ = [
    "Agent", "Bounds", "ControllerSpec", "Disturbance", "Fault", "Gains", "Leader", "Neighbor",
    "OffsetSpec", "PathSpec", "Pattern", "Problem", "Record", "Scenario", "ScenarioError",
    "Simulation", "Timing", "VehicleSpec", "default_phi", "describe_ids", "load", "loads",
    "resolve", "shipped_scenarios",
]
