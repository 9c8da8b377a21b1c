"""The simulator node's ROS parameters (docs/architecture.md) -> a WorldConfig and run settings.

Beyond architecture.md: ``resend_s``, ``startup_timeout_s``, ``participant_window`` (lockstep
protocol) and ``agent_<i>.noise.<field>`` (the world's SensorNoise standard deviations, 0 = exact).

Every parameter is declared with dynamic typing and coerced here, so a YAML ``duration_s: 45``
or ``initial_pose: [0, 0, 0]`` (integers) is accepted; anything else that is wrong raises
:class:`SimulatorParameterError` naming the parameter, which the node's ``main`` turns into one
line and exit code 2.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any, Callable, Mapping

from rcl_interfaces.msg import ParameterDescriptor

from hetform_agent.common import (COMMAND_TIMEOUT_PERIODS, DEFAULT_AGENT_TIMEOUT_S, DEFAULT_CONTROL_RATE_HZ,
                                  DEFAULT_MARKERS_RATE_HZ, DEFAULT_RESEND_S, DEFAULT_STARTUP_TIMEOUT_S, LEADER_ID,
                                  LOCKSTEP_DELIVERIES, MODES, is_number)
from hetform_agent.expression import ExpressionError
from hetform_agent.offsets import Offset
from hetform_agent.paths import PathError, make_path
from hetform_agent.vehicles import VEHICLE_KINDS, VehicleParameterError, make_vehicle

from .plant import MAX_SUBSTEP_S
from .world_config import (COMMAND_TIMEOUT_ACTIONS, MAX_SPEED_MPS, AgentConfig, EdgeConfig, FaultConfig,
                           LeaderConfig, SensorNoise, WorldConfig)

if TYPE_CHECKING:  # the ROS-free loop reads a plain mapping and must not load rclpy's node
    from rclpy.node import Node

VIRTUAL_KIND = "virtual"
"""``agent_0.vehicle.kind`` of a virtual leader (it has no plant)."""

_PARTICIPANT_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_REQUIRED = object()
_DYNAMIC = ParameterDescriptor(dynamic_typing=True)


class SimulatorParameterError(ValueError):
    """A simulator ROS parameter that is missing, of the wrong type or inconsistent."""


@dataclass(frozen=True)
class RunSettings:
    """How the node runs the world (everything that is not the world itself).

    :param mode: ``lockstep`` or ``realtime``.
    :param lockstep_delivery: ``best_effort`` or ``reliable`` cmd readers in lockstep (docs/design.md#qos).
    :param duration_s: simulated time of the run [s].
    :param control_rate_hz: measurement and command rate [Hz].
    :param agent_timeout_s: lockstep: wall seconds before a silent agent is marked unresponsive.
    :param resend_s: lockstep: wall period of re-publishing an unanswered step [s].
    :param startup_timeout_s: wall seconds to wait for every agent and participant to appear.
    :param participant_window: steps the simulator may run ahead of a participant's progress.
    :param markers_rate_hz: ``/sim/markers`` rate in simulated time (0: none) [Hz].
    :param participants: extra lockstep participants (e.g. ``recorder``).
    """

    mode: str
    lockstep_delivery: str
    duration_s: float
    control_rate_hz: float
    agent_timeout_s: float
    resend_s: float
    startup_timeout_s: float
    participant_window: int
    markers_rate_hz: float
    participants: tuple[str, ...]

    @property
    def control_period_s(self) -> float:
        """1 / control_rate_hz [s]."""
        return 1.0 / self.control_rate_hz

    @property
    def steps(self) -> int:
        """Control periods in the run: the last sample is at t >= duration_s."""
        return max(1, math.ceil(self.duration_s * self.control_rate_hz - 1e-9))

    @property
    def markers_every(self) -> int:
        """Markers go out every this many steps (0: never)."""
        if self.markers_rate_hz <= 0.0:
            return 0
        return max(1, round(self.control_rate_hz / self.markers_rate_hz))


class _Reader:
    """Declares each parameter on first read (of a node) and coerces its value.

    The source is the node, or a plain mapping of the same names (the ROS-free runner of
    ``hetform_bringup.plain_loop`` builds the very same world from the parameter dictionary).
    List readers accept any empty array: an empty Python list override arrives typed as a
    byte array.
    """

    def __init__(self, source: Node | Mapping[str, Any]) -> None:
        self._source = source

    def _raw(self, name: str, default: Any) -> Any:
        if isinstance(self._source, Mapping):
            value = self._source.get(name)
        else:
            value = self._source.declare_parameter(name, None, _DYNAMIC).value
        if value is None:
            if default is _REQUIRED:
                raise SimulatorParameterError(f"parameter {name} is required")
            return default
        return value

    def _get(self, name: str, default: Any, check: Callable[[Any], bool], what: str,
             convert: Callable[[Any], Any]) -> Any:
        value = self._raw(name, default)
        if value is default:
            return default
        if not check(value):
            raise SimulatorParameterError(f"parameter {name} must be {what}, got {value!r}")
        return convert(value)

    def number(self, name: str, default: Any = _REQUIRED) -> float:
        return self._get(name, default, lambda v: is_number(v) and math.isfinite(v), "a finite number", float)

    def integer(self, name: str, default: Any = _REQUIRED) -> int:
        return self._get(name, default, lambda v: isinstance(v, int) and not isinstance(v, bool), "an integer", int)

    def text(self, name: str, default: Any = _REQUIRED) -> str:
        return self._get(name, default, lambda v: isinstance(v, str), "a string", str)

    def numbers(self, name: str, default: Any = ()) -> tuple[float, ...]:
        return self._get(name, default, lambda v: not isinstance(v, str) and all(
            is_number(x) and math.isfinite(x) for x in v), "a list of finite numbers",
            lambda v: tuple(float(x) for x in v))

    def integers(self, name: str, default: Any = ()) -> tuple[int, ...]:
        return self._get(name, default, lambda v: not isinstance(v, str) and all(
            isinstance(x, int) and not isinstance(x, bool) for x in v), "a list of integers",
            lambda v: tuple(int(x) for x in v))

    def texts(self, name: str, default: Any = ()) -> tuple[str, ...]:
        return self._get(name, default, lambda v: not isinstance(v, str) and all(
            isinstance(x, str) for x in v), "a list of strings", lambda v: tuple(str(x) for x in v))


def _positive(value: float, name: str) -> float:
    if value <= 0.0:
        raise SimulatorParameterError(f"parameter {name} must be positive, got {value:g}")
    return value


def read_settings(node: Node | Mapping[str, Any]) -> RunSettings:
    """Declare and read the run settings.

    :raises SimulatorParameterError: naming the parameter at fault.
    """
    read = _Reader(node)
    mode = read.text("mode", "lockstep")
    if mode not in MODES:
        raise SimulatorParameterError(f"parameter mode must be one of {', '.join(MODES)}, got {mode!r}")
    delivery = read.text("lockstep_delivery", LOCKSTEP_DELIVERIES[0])
    if delivery not in LOCKSTEP_DELIVERIES:
        raise SimulatorParameterError(f"parameter lockstep_delivery must be one of {', '.join(LOCKSTEP_DELIVERIES)},"
                                      f" got {delivery!r}")
    participants = read.texts("participants")
    for name in participants:
        if not _PARTICIPANT_NAME.match(name):
            raise SimulatorParameterError(f"parameter participants: {name!r} is not a valid name")
    if len(set(participants)) != len(participants):
        raise SimulatorParameterError(f"parameter participants has duplicates: {list(participants)}")
    window = read.integer("participant_window", 20)
    if window < 1:
        raise SimulatorParameterError(f"parameter participant_window must be at least 1, got {window}")
    markers_rate_hz = read.number("markers_rate_hz", DEFAULT_MARKERS_RATE_HZ)
    if markers_rate_hz < 0.0:
        raise SimulatorParameterError(f"parameter markers_rate_hz must not be negative, got {markers_rate_hz:g}")
    return RunSettings(
        mode=mode,
        lockstep_delivery=delivery,
        duration_s=_positive(read.number("duration_s"), "duration_s"),
        control_rate_hz=_positive(read.number("control_rate_hz", DEFAULT_CONTROL_RATE_HZ), "control_rate_hz"),
        agent_timeout_s=_positive(read.number("agent_timeout_s", DEFAULT_AGENT_TIMEOUT_S), "agent_timeout_s"),
        resend_s=_positive(read.number("resend_s", DEFAULT_RESEND_S), "resend_s"),
        startup_timeout_s=_positive(read.number("startup_timeout_s", DEFAULT_STARTUP_TIMEOUT_S), "startup_timeout_s"),
        participant_window=window,
        markers_rate_hz=markers_rate_hz,
        participants=participants)


def _limits(read: _Reader, name: str) -> tuple[float, float] | None:
    values = read.numbers(name)
    if not values:
        return None
    if len(values) != 2:
        raise SimulatorParameterError(f"parameter {name} must have 2 values (or none), got {len(values)}")
    return values[0], values[1]


def _agent(read: _Reader, agent_id: int) -> AgentConfig:
    prefix = f"agent_{agent_id}"
    kind = read.text(f"{prefix}.vehicle.kind")
    cls = VEHICLE_KINDS.get(kind)
    if kind == VIRTUAL_KIND:
        raise SimulatorParameterError(f"parameter {prefix}.vehicle.kind: only a virtual leader "
                                      f"(leader.type: virtual, agent {LEADER_ID}) has kind '{VIRTUAL_KIND}'")
    if cls is None:
        raise SimulatorParameterError(
            f"parameter {prefix}.vehicle.kind: unknown kind {kind!r} (known: {', '.join(sorted(VEHICLE_KINDS))})")
    params = {}
    for name in cls.parameter_names():
        value = read.number(f"{prefix}.vehicle.{name}", None)
        if value is not None:
            params[name] = value
    try:
        vehicle = make_vehicle(kind, params)
    except VehicleParameterError as err:
        raise SimulatorParameterError(f"parameters {prefix}.vehicle.*: {err}") from None
    pose = read.numbers(f"{prefix}.initial_pose", (0.0, 0.0, 0.0))
    if len(pose) != 3:
        raise SimulatorParameterError(f"parameter {prefix}.initial_pose must be [x, y, theta], got {list(pose)}")
    disturbance = read.texts(f"{prefix}.disturbance", ("0", "0", "0"))
    if len(disturbance) != 3:
        raise SimulatorParameterError(
            f"parameter {prefix}.disturbance must be 3 expressions (delta_x, delta_y, delta_omega)")
    noise = SensorNoise(**{f.name: read.number(f"{prefix}.noise.{f.name}", 0.0) for f in fields(SensorNoise)})
    return AgentConfig(agent_id, vehicle, (pose[0], pose[1], pose[2]), (disturbance[0], disturbance[1], disturbance[2]),
                       _limits(read, f"{prefix}.limits.actuator_min"), _limits(read, f"{prefix}.limits.actuator_max"),
                       noise, read.number(f"{prefix}.current_mps2", 0.0))


def _columns(read: _Reader, group: str, columns: dict[str, Callable[[str], tuple]]) -> list[tuple]:
    """Rows of a table given as parallel list parameters ``<group>.<column>`` of equal length."""
    values = {column: reader(f"{group}.{column}") for column, reader in columns.items()}
    lengths = {column: len(v) for column, v in values.items()}
    if len(set(lengths.values())) > 1:
        listing = ", ".join(f"{group}.{c} {n}" for c, n in lengths.items())
        raise SimulatorParameterError(f"parameters {group}.* must have equal lengths, got {listing}")
    return list(zip(*values.values()))


def read_world(node: Node | Mapping[str, Any], settings: RunSettings) -> WorldConfig:
    """Declare and read the world: agents, leader, path, edges, faults, seed, integration.

    :raises SimulatorParameterError: naming the parameter at fault.
    """
    read = _Reader(node)
    agent_ids = read.integers("agent_ids", _REQUIRED)
    if LEADER_ID not in agent_ids or len(set(agent_ids)) != len(agent_ids) or min(agent_ids) < 0:
        raise SimulatorParameterError(
            f"parameter agent_ids must list distinct non-negative ids including the leader 0, got {list(agent_ids)}")
    leader_type = read.text("leader.type", "vehicle")
    path = None
    if leader_type == "virtual":
        if read.text(f"agent_{LEADER_ID}.vehicle.kind", VIRTUAL_KIND) != VIRTUAL_KIND:
            raise SimulatorParameterError(
                f"parameter agent_{LEADER_ID}.vehicle.kind must be '{VIRTUAL_KIND}' for a virtual leader")
        try:
            path = make_path(read.text("path.type", "expression"), x=read.text("path.x", None),
                             y=read.text("path.y", None), waypoints=read.numbers("path.waypoints", None),
                             speed=read.number("path.speed", None))
        except PathError as err:
            raise SimulatorParameterError(f"parameters path.*: {err}") from None
    elif leader_type != "vehicle":
        raise SimulatorParameterError(f"parameter leader.type must be vehicle or virtual, got {leader_type!r}")
    plant_ids = sorted(i for i in agent_ids if not (i == LEADER_ID and leader_type == "virtual"))
    agents = tuple(_agent(read, i) for i in plant_ids)
    edges = []
    for source, target, weight, offset_x, offset_y in _columns(read, "edges", {
            "source": read.integers, "target": read.integers, "weight": read.numbers,
            "offset_x": read.texts, "offset_y": read.texts}):
        try:
            offset = Offset.from_strings(offset_x, offset_y)
        except ExpressionError as err:
            raise SimulatorParameterError(f"parameters edges.offset_*: edge {source}->{target}: {err}") from None
        edges.append(EdgeConfig(source, target, weight, offset))
    faults = tuple(FaultConfig(kind, source, target, start_s, end_s, value)
                   for kind, source, target, start_s, end_s, value in _columns(read, "faults", {
                       "kind": read.texts, "source": read.integers, "target": read.integers,
                       "start_s": read.numbers, "end_s": read.numbers, "value": read.numbers}))
    return WorldConfig(agents=agents, edges=tuple(edges), leader=LeaderConfig(leader_type, path), faults=faults,
                       control_period_s=settings.control_period_s,
                       max_substep_s=_positive(read.number("max_substep_s", MAX_SUBSTEP_S), "max_substep_s"),
                       max_speed_mps=_positive(read.number("max_speed_mps", MAX_SPEED_MPS), "max_speed_mps"),
                       seed=read.integer("seed", 0), **_watchdog(read, settings))


def _watchdog(read: _Reader, settings: RunSettings) -> dict[str, Any]:
    """``command_timeout_s`` (default COMMAND_TIMEOUT_PERIODS periods) and ``on_command_timeout``."""
    timeout = read.number("command_timeout_s", COMMAND_TIMEOUT_PERIODS * settings.control_period_s)
    if timeout < 0.0:
        raise SimulatorParameterError(f"parameter command_timeout_s must be >= 0, got {timeout:g}")
    action = read.text("on_command_timeout", "zero")
    if action not in COMMAND_TIMEOUT_ACTIONS:
        raise SimulatorParameterError(f"parameter on_command_timeout must be one of"
                                      f" {', '.join(COMMAND_TIMEOUT_ACTIONS)}, got {action!r}")
    return {"command_timeout_s": timeout, "on_command_timeout": action}
