"""The section parsers of a scenario document: ``timing``, ``vehicles``, ``leader``, ``agents`` ...

:class:`SectionParser` turns the YAML document into a :class:`~hetform_bringup.scenario_model.Scenario`
with the typed reads of :class:`~hetform_bringup.scenario_reader.Reader`; every method records
its problems and returns None (or a fallback) on bad input.
"""
from __future__ import annotations

import difflib
import math
from typing import Any, Callable, Mapping


from hetform_agent.common import (
    COMMAND_TIMEOUT_PERIODS, DEFAULT_AGENT_TIMEOUT_S, DEFAULT_CONTROL_RATE_HZ, DEFAULT_MARKERS_RATE_HZ,
    DEFAULT_RESEND_S, DEFAULT_STARTUP_TIMEOUT_S, LEADER_ID, LINK_TIMEOUT_PERIODS, LOCKSTEP_DELIVERIES, MODES, Vec2,
    default_phi, is_number,
)
from hetform_agent.controller import (
    CONTROLLER_OPTIONS, CONTROLLER_PRESETS, DEFAULT_PRESET, LINEAR_LAWS, ControllerConfig,
)
from hetform_agent.guidance import GUIDANCE_KINDS
from hetform_agent.expression import ExpressionError, format_number
from hetform_agent.offsets import linear_offset_texts, rotating_offset_texts
from hetform_agent.paths import PathError, WaypointPath, circle_path, line_path, sine_path
from hetform_agent.switching import SWITCHING_KINDS
from hetform_agent.vehicles import VEHICLE_KINDS, VehicleParameterError, make_vehicle
from hetform_sim.world_config import COMMAND_TIMEOUT_ACTIONS, MAX_SPEED_MPS, NOISE_PRESETS, SensorNoise

from .scenario_model import (
    Agent, Bounds, CURRENT_KEY, ControllerSpec, DEFAULT_GAINS, DEFAULT_MAX_SUBSTEP_S, DEFAULT_OMEGA_MAX_RAD_S,
    DISTURBANCE_KEYS, Disturbance, FAULT_TYPES, Fault, GAIN_KEYS, Gains, Leader, NOISE_KEYS, Neighbor,
    OffsetSpec, PATH_TYPES, PathSpec, Pattern, Pose, Record, STOP_AGENT, Scenario, Simulation, Timing,
    VehicleSpec,
)
from .scenario_reader import Reader, describe_ids, is_id, item_at, key_at, shown

_LOS_POSITIVE_KEYS = ("los_k_l", "los_c_max", "los_t_max", "los_e_i")
_MISSING: Any = object()
"""Default of an absent ``offset:`` key, which differs from a given null."""


def _listed_ids(agents: object) -> dict[int, int]:
    """Integer ids of a raw ``agents`` list -> index of their first entry."""
    ids: dict[int, int] = {}
    for k, entry in enumerate(agents if isinstance(agents, list) else ()):
        if isinstance(entry, dict) and is_id(entry.get("id")):
            ids.setdefault(entry["id"], k)
    return ids


class SectionParser(Reader):
    """Turns the YAML document into a :class:`Scenario`, collecting every problem."""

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
        default_law = ControllerConfig.linear_law
        linear_law = self.string(top.get("linear_law", default_law), "linear_law", LINEAR_LAWS) or default_law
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
            "on_command_timeout", "startup_timeout_s", "lockstep_delivery", "resend_s"))
        if m is None:
            return None
        duration = self.number(m["duration_s"], "timing.duration_s", positive=True) if "duration_s" in m else None
        rate = self.optional_number(m, "control_rate_hz", "timing", DEFAULT_CONTROL_RATE_HZ, positive=True)
        mode = self.string(m.get("mode", "lockstep"), "timing.mode", MODES) or "lockstep"
        link_timeout = self.optional_number(m, "link_timeout_s", "timing",
                                            LINK_TIMEOUT_PERIODS / rate, positive=True)
        substep = self.optional_number(m, "max_substep_s", "timing", DEFAULT_MAX_SUBSTEP_S, positive=True)
        agent_timeout = self.optional_number(m, "agent_timeout_s", "timing", DEFAULT_AGENT_TIMEOUT_S,
                                             positive=True)
        command_timeout = self.optional_number(m, "command_timeout_s", "timing",
                                               COMMAND_TIMEOUT_PERIODS / rate, positive=True)
        on_timeout = self.string(m.get("on_command_timeout", "zero"), "timing.on_command_timeout",
                                 COMMAND_TIMEOUT_ACTIONS) or "zero"
        startup_timeout = self.optional_number(m, "startup_timeout_s", "timing", DEFAULT_STARTUP_TIMEOUT_S,
                                               positive=True)
        delivery = self.string(m.get("lockstep_delivery", LOCKSTEP_DELIVERIES[0]), "timing.lockstep_delivery",
                               LOCKSTEP_DELIVERIES) or LOCKSTEP_DELIVERIES[0]
        resend = self.optional_number(m, "resend_s", "timing", DEFAULT_RESEND_S, positive=True)
        if duration is None:
            return None
        return Timing(duration, rate, mode, link_timeout, substep, agent_timeout,  # type: ignore[arg-type]
                      command_timeout, on_timeout, startup_timeout, delivery, resend)

    def vehicles(self, value: object) -> dict[str, VehicleSpec] | None:
        if not isinstance(value, dict) or not value:
            self.error("vehicles", f"must be a non-empty mapping of vehicle names, got {shown(value)}")
            return None
        specs: dict[str, VehicleSpec] = {}
        ok = True
        for name, entry in value.items():
            where = f"vehicles.{name}"
            if not isinstance(name, str):
                self.error("vehicles", f"vehicle name {shown(name)} must be a string")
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
                self.error(f"{where}.parameters.{key}", f"must be a number, got {shown(params[key])}")
            if bad:
                return None
        elif "parameters" in m:
            self.error(f"{where}.parameters",
                       f"must be a parameter set name or a mapping of parameters, got {shown(params)}")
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
        readers: dict[str, Callable[[object, str], Any]] = {
            "preset": lambda item, at: self.string(item, at, tuple(CONTROLLER_PRESETS))}
        for key in CONTROLLER_OPTIONS:
            if key == "switching":
                readers[key] = lambda item, at: self.string(item, at, SWITCHING_KINDS)
            elif key in ("disturbance_estimate", "heading_corrector"):
                readers[key] = self.flag
            elif key == "guidance":
                readers[key] = lambda item, at: self.string(item, at, GUIDANCE_KINDS)
            elif key in _LOS_POSITIVE_KEYS:
                readers[key] = lambda item, at: self.number(item, at, positive=True)
            elif key == "implicit_periods":
                readers[key] = self.implicit_periods
            else:
                readers[key] = lambda item, at: self.number(item, at, nonnegative=True)
        return self.options(value, where, readers)

    def flag(self, value: object, where: str) -> bool | None:
        if isinstance(value, bool):
            return value
        self.error(where, f"must be true or false, got {shown(value)}")
        return None

    def implicit_periods(self, value: object, where: str) -> float | None:
        number = self.number(value, where)
        if number is not None and number < 1.0:
            self.error(where, f"must be at least 1 (1: deadbeat), got {format_number(number)}")
            return None
        return number

    def noise_keys(self, value: object, where: str) -> dict[str, Any]:
        """The valid keys of a ``noise:`` section (merged over the enclosing one by the caller)."""
        readers: dict[str, Callable[[object, str], Any]] = {
            "preset": lambda item, at: self.string(item, at, tuple(NOISE_PRESETS))}
        readers.update({key: lambda item, at: self.number(item, at, nonnegative=True) for key in NOISE_KEYS})
        return self.options(value, where, readers)

    def options(self, value: object, where: str, readers: Mapping[str, Callable[[object, str], Any]]) -> dict[str, Any]:
        """A mapping of optional keys, each read by its reader; the keys read without a problem."""
        m = self.mapping(value, where, optional=tuple(readers))
        if m is None:
            return {}
        given: dict[str, Any] = {}
        for key, item in m.items():
            if key in readers:
                read = readers[key](item, key_at(where, key))
                if read is not None:
                    given[key] = read
        return given

    def pose(self, value: object, where: str) -> Pose | None:
        vector = self.vector(value, where, 3)
        return None if vector is None else (vector[0], vector[1], vector[2])

    def vehicle_ref(self, value: object, where: str, vehicles: dict[str, VehicleSpec] | None) -> str | None:
        if not isinstance(value, str):
            self.error(where, f"must be the name of a vehicle, got {shown(value)}")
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
            self.error(where, f"must be a mapping with a type ({', '.join(PATH_TYPES)}), got {shown(value)}")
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
                           f"must be a list of at least 2 [x, y] points, got {shown(points_value)}")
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
                self.error("pattern.vertices", f"must be a mapping of agent id -> position, got {shown(raw)}")
            return None
        vertices = []
        for vid, spec in raw.items():
            where = f"pattern.vertices.{vid}"
            if not is_id(vid) or vid < 0:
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
        self.error(where, f"must be [x, y] or {{radius, angle_deg}}, got {shown(value)}")
        return None

    def agents(self, value: object, vehicles: dict[str, VehicleSpec] | None, gains: Gains,
               disturbance: Disturbance, pattern: Pattern | None, controller: dict[str, Any],
               noise: dict[str, Any]) -> tuple[Agent, ...] | None:
        if not isinstance(value, list) or not value:
            self.error("agents", f"must be a non-empty list of followers, got {shown(value)}")
            return None
        ids = _listed_ids(value)
        for k, entry in enumerate(value):
            if isinstance(entry, dict) and is_id(entry.get("id")) and ids[entry["id"]] != k:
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
            entries = [(item_at(where, k), e if isinstance(e, dict) else {"id": e}) for k, e in enumerate(value)]
        else:
            self.error(where, f"must be a mapping {{id: weight}} or a list of neighbors, got {shown(value)}")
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
        if not is_id(j):
            self.error(where, f"neighbor must be an agent id (integer), got {shown(j)}")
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
            x, y = self.expression(value[0], item_at(where, 0)), self.expression(value[1], item_at(where, 1))
            if x is None or y is None:
                return None
            form = "constant" if is_number(value[0]) and is_number(value[1]) else "expression"
            return OffsetSpec(form, x, y)
        if not isinstance(value, dict):
            self.error(where, f"must be [x, y] or a mapping with a type, got {shown(value)}")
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
            self.error("faults", f"must be a list, got {shown(value)}")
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
            self.error(where, f"must be a mapping with a type ({', '.join(FAULT_TYPES)}), got {shown(value)}")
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
        if pair is None or not all(is_id(p) for p in pair):
            self.error(where, f"must be \"source->target\" or [source, target], got {shown(value)}")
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
        max_speed = self.optional_number(m, "max_speed_mps", "simulation", MAX_SPEED_MPS, positive=True)
        markers = self.optional_number(m, "markers_rate_hz", "simulation", DEFAULT_MARKERS_RATE_HZ,
                                       nonnegative=True)
        return None if seed is None else Simulation(seed, max_speed, markers)

    def record(self, value: object) -> Record | None:
        m = self.mapping(value, "record", optional=("enabled", "topics"))
        if m is None:
            return None
        enabled = m.get("enabled", True)
        if not isinstance(enabled, bool):
            self.error("record.enabled", f"must be true or false, got {shown(enabled)}")
            return None
        topics = m.get("topics", [])
        if not isinstance(topics, list):
            self.error("record.topics", f"must be a list of topic names, got {shown(topics)}")
            return None
        for k, topic in enumerate(topics):
            if not isinstance(topic, str) or not topic.startswith("/"):
                self.error(f"record.topics[{k}]",
                           f"must be an absolute topic name like '/sim/ground_truth', got {shown(topic)}")
                return None
        return Record(enabled, tuple(topics))


_FAULT_AMOUNTS = {"link_break": None, "packet_loss": "probability", "delay": "seconds"}
"""The key of each link fault's amount (Fault.value)."""

_PATH_READERS: dict[str, Callable[[SectionParser, dict, str], PathSpec | None]] = {
    "line": SectionParser.line, "sine": SectionParser.sine, "circle": SectionParser.circle,
    "expression": SectionParser.expression_path, "waypoints": SectionParser.waypoints,
}


def _controller_spec(keys: Mapping[str, Any]) -> ControllerSpec:
    """A ``controller:`` section (global keys merged with an agent's) as a ControllerSpec."""
    return ControllerSpec(keys.get("preset", DEFAULT_PRESET),
                          tuple((key, keys[key]) for key in CONTROLLER_OPTIONS if key in keys))


def _sensor_noise(keys: Mapping[str, Any]) -> SensorNoise:
    """A ``noise:`` section (global keys merged with an agent's): the preset's deviations, then the given ones."""
    base = NOISE_PRESETS[keys.get("preset", "none")]
    return SensorNoise(**{key: float(keys.get(key, getattr(base, key))) for key in NOISE_KEYS})

