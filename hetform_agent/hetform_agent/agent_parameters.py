"""The agent's parameters (docs/architecture.md) and the agent they build; no ROS import.

:data:`PARAMETERS` is the table the node declares (name, ROS parameter type name, default,
description); :func:`build_setup` validates the values, whoever supplies them: the node
(``hetform_agent.node``) or the ROS-free loop (``hetform_bringup.plain_loop``), so both build
the very same controller.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any, Mapping

from .common import DEFAULT_CONTROL_RATE_HZ, LEADER_ID, LINK_TIMEOUT_PERIODS, LOCKSTEP_DELIVERIES, MODES, default_phi
from .controller import (
    CONTROLLER_OPTIONS, CONTROLLER_PRESETS, DEFAULT_PRESET, ControllerConfig, ControllerConfigError, controller_preset,
)
from .expression import ExpressionError
from .offsets import Offset
from .paths import REFERENCE_ID, Path, PathError, make_path
from .vehicles import VEHICLE_KINDS, Vehicle, VehicleParameterError, make_vehicle

ROLES = ("follower", "leader")


class AgentConfigError(ValueError):
    """Agent parameters that cannot make a working controller (one line, names the parameter)."""


_CONFIG_DEFAULTS = {f.name: f.default for f in fields(ControllerConfig)}
PARAMETERS: tuple[tuple[str, str, Any, str], ...] = (
    ("role", "string", "follower", "'follower', or 'leader' (agent 0: tracks path.* with GNSS)"),
    ("vehicle.kind", "string", None, f"vehicle model: {', '.join(VEHICLE_KINDS)}"),
    ("neighbors", "integer_array", None, "ids j of the neighbors N_i (a follower needs at least one)"),
    ("weights", "double_array", None, "w_ij > 0 per neighbor, renormalised over those in use (Eq. 6)"),
    ("offsets_x", "string_array", None, "d^x_ij(t) per neighbor, an expression in t [m] (Eq. 5)"),
    ("offsets_y", "string_array", None, "d^y_ij(t) per neighbor, an expression in t [m] (Eq. 5)"),
    ("gains.lambda", "double", _CONFIG_DEFAULTS["lambda_"], "lambda < 0 of the error transform, Eq. (8)"),
    ("gains.k1", "double", _CONFIG_DEFAULTS["k1"], "k1 of u1, Eq. (25) / Remark 3"),
    ("gains.k2", "double", _CONFIG_DEFAULTS["k2"], "k2 of u2, Eq. (21)"),
    ("gains.c", "double", _CONFIG_DEFAULTS["c"], "c of the sliding variable, Eq. (22)"),
    ("gains.phi", "double", None, "boundary layer of sat = tanh(./phi); unset: max(0.01, 5/control_rate_hz)"),
    ("gains.omega_min", "double", _CONFIG_DEFAULTS["omega_min"],
     "linear_law 'paper': |omega| below which Remark 3 is used [rad/s]"),
    ("linear_law", "string", _CONFIG_DEFAULTS["linear_law"], "'remark3' (default) or 'paper' (Eq. 25)"),
    ("control_rate_hz", "double", DEFAULT_CONTROL_RATE_HZ, "control rate [Hz] (h of the sampled laws)"),
    ("mode", "string", "lockstep", f"one of {', '.join(MODES)} (docs/design.md#time)"),
    ("lockstep_delivery", "string", LOCKSTEP_DELIVERIES[0],
     f"sensor and link readers in lockstep: {', '.join(LOCKSTEP_DELIVERIES)} (docs/design.md#qos)"),
    ("link_timeout_s", "double", None, "hold time of a silent neighbor [s]; unset: 3 control periods"),
    ("limits.actuator_min", "double_array", None, "lower physical input limits, 2 values or empty (none)"),
    ("limits.actuator_max", "double_array", None, "upper physical input limits, 2 values or empty (none)"),
    ("controller.preset", "string", DEFAULT_PRESET,
     f"sampling options preset: {', '.join(CONTROLLER_PRESETS)}; the controller.* below override it"),
    ("controller.switching", "string", None, "'tanh' (tanh(./phi), the paper's) or 'implicit'; unset: the preset's"),
    ("controller.disturbance_estimate", "bool", None,
     "one-step estimate of delta_x, delta_omega; unset: the preset's"),
    ("controller.estimate_lowpass_s", "double", None, "low-pass on the estimate [s], 0 = none; unset: the preset's"),
    ("controller.heading_corrector", "bool", None, "pbar'' interpolated over ODE (7)'s period; unset: the preset's"),
    ("controller.accel_lowpass_s", "double", None,
     "low-pass on the neighbors' accelerations [s], 0 = none; unset: the preset's"),
    ("controller.implicit_periods", "double", None,
     "horizon of the implicit term in control periods, >= 1 (1: deadbeat); unset: the preset's"),
    ("controller.guidance", "string", None,
     "'none' (ODE (7) on pbar', the paper's) or 'los' (line-of-sight corrected); unset: the preset's"),
    ("controller.los_k_l", "double", None, "LOS lateral gain k_l > 0 [1/s]; unset: the preset's"),
    ("controller.los_c_max", "double", None, "LOS largest lateral correction c_max > 0 [m/s]; unset: the preset's"),
    ("controller.los_t_max", "double", None, "LOS tangent of the largest LOS angle t_max > 0; unset: the preset's"),
    ("controller.los_k_i", "double", None, "LOS integral gain k_i >= 0 [1/s], 0 = none; unset: the preset's"),
    ("controller.los_e_i", "double", None, "LOS integrand gate e_I > 0 [m]; unset: the preset's"),
    ("controller.los_i_max", "double", None, "LOS bound on |k_i I| >= 0 [m]; unset: the preset's"),
)
PATH_PARAMETERS: tuple[tuple[str, str, Any, str], ...] = (
    ("path.type", "string", "expression", "leader reference path: 'expression' or 'waypoints'"),
    ("path.x", "string", None, "expression path: x(t) [m]"),
    ("path.y", "string", None, "expression path: y(t) [m]"),
    ("path.waypoints", "double_array", None, "waypoint path: flat [x0, y0, x1, y1, ...] [m]"),
    ("path.speed", "double", None, "waypoint path: mean speed [m/s]"),
)
_DEFAULTS = {name: default for name, _, default, _ in (*PARAMETERS, *PATH_PARAMETERS) if default is not None}
CHECKED_PREFIXES = ("vehicle.", "gains.", "limits.", "path.", "controller.")
"""Parameter groups in which an undeclared name can only be a typo."""


@dataclass(frozen=True)
class AgentSetup:
    """A validated agent: what the node builds from its parameters.

    neighbor_ids: the neighbors whose links it subscribes to (empty for the leader, whose
    one neighbor, the path reference, is computed on board).
    """

    agent_id: int
    role: str
    vehicle: Vehicle
    config: ControllerConfig
    path: Path | None
    mode: str
    control_rate_hz: float
    neighbor_ids: tuple[int, ...]
    lockstep_delivery: str


def _limit(values: dict[str, Any], name: str) -> tuple[float, float] | None:
    limit = values.get(name)
    if not limit:
        return None
    if len(limit) != 2:
        raise AgentConfigError(f"{name} must have 2 values (or none), got {len(limit)}")
    return (float(limit[0]), float(limit[1]))


def _neighbors(agent_id: int, values: dict[str, Any]) -> dict[int, tuple[float, Offset]]:
    """N_i with weights and offsets from the per-neighbor parameter arrays."""
    ids = [int(j) for j in values.get("neighbors") or ()]
    if not ids:
        raise AgentConfigError("neighbors is empty: a follower needs at least one neighbor")
    if len(set(ids)) != len(ids) or agent_id in ids or min(ids) < 0:
        raise AgentConfigError(f"neighbors {ids} must be distinct ids >= 0 other than the agent's own {agent_id}")
    arrays = {name: list(values.get(name) or ()) for name in ("weights", "offsets_x", "offsets_y")}
    for name, array in arrays.items():
        if len(array) != len(ids):
            raise AgentConfigError(f"{name} has {len(array)} entries for {len(ids)} neighbors")
    neighbors = {}
    for j, weight, x_text, y_text in zip(ids, arrays["weights"], arrays["offsets_x"], arrays["offsets_y"]):
        try:
            neighbors[j] = (float(weight), Offset.from_strings(x_text, y_text))
        except ExpressionError as err:
            raise AgentConfigError(f"offset of neighbor {j}: {err}") from None
    return neighbors


def build_setup(agent_id: int, values: Mapping[str, Any]) -> AgentSetup:
    """Validate parameter values (name -> value, None when unset) and build the agent.

    :param agent_id: the agent's id (its namespace).
    :param values: the node's parameters, as in docs/architecture.md (a missing one takes its default).
    :returns: the vehicle model, controller configuration and path.
    :raises AgentConfigError: naming the parameter at fault.
    """
    values = {**_DEFAULTS, **values}
    role = values.get("role")
    if role not in ROLES:
        raise AgentConfigError(f"role must be one of {', '.join(ROLES)}, got {role!r}")
    if (role == "leader") != (agent_id == LEADER_ID):
        raise AgentConfigError(f"agent {agent_id} cannot be a {role}: the leader is agent {LEADER_ID}, only it")
    mode = values.get("mode")
    if mode not in MODES:
        raise AgentConfigError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    delivery = values.get("lockstep_delivery")
    if delivery not in LOCKSTEP_DELIVERIES:
        raise AgentConfigError(f"lockstep_delivery must be one of {', '.join(LOCKSTEP_DELIVERIES)}, got {delivery!r}")
    rate = values.get("control_rate_hz")
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not (math.isfinite(rate) and rate > 0.0):
        raise AgentConfigError(f"control_rate_hz must be positive and finite, got {rate!r}")
    rate = float(rate)
    period = 1.0 / rate
    kind: Any = values.get("vehicle.kind")  # None: make_vehicle names the missing kind
    prefix = "vehicle."
    try:
        vehicle = make_vehicle(kind, {k[len(prefix):]: v for k, v in values.items()
                                      if k.startswith(prefix) and k != "vehicle.kind" and v is not None})
    except VehicleParameterError as err:
        raise AgentConfigError(f"vehicle: {err}") from None
    path = None
    if role == "leader":
        if values.get("neighbors"):
            raise AgentConfigError("a leader takes no neighbors: its one neighbor is its path reference")
        try:
            path = make_path(values["path.type"], **{k[len("path."):]: v for k, v in values.items()
                                                        if k.startswith("path.") and k != "path.type"})
        except PathError as err:
            raise AgentConfigError(str(err)) from None
        neighbors = {REFERENCE_ID: (1.0, Offset.constant(0.0, 0.0))}
        neighbor_ids: tuple[int, ...] = ()
    else:
        neighbors = _neighbors(agent_id, values)
        neighbor_ids = tuple(sorted(neighbors))
    phi = values.get("gains.phi")
    timeout = values.get("link_timeout_s")
    try:
        options: dict[str, Any] = controller_preset(values["controller.preset"])
    except ControllerConfigError as err:
        raise AgentConfigError(f"controller.preset: {err}") from None
    options.update({name: values[f"controller.{name}"] for name in CONTROLLER_OPTIONS
                    if values.get(f"controller.{name}") is not None})
    try:
        config = ControllerConfig(
            neighbors=neighbors, lambda_=values["gains.lambda"], k1=values["gains.k1"], k2=values["gains.k2"],
            c=values["gains.c"], phi=default_phi(rate) if phi is None else phi,
            linear_law=values["linear_law"], omega_min=values["gains.omega_min"], control_period_s=period,
            link_timeout_s=LINK_TIMEOUT_PERIODS * period if timeout is None else timeout,
            actuator_min=_limit(values, "limits.actuator_min"), actuator_max=_limit(values, "limits.actuator_max"),
            **options)
    except ControllerConfigError as err:
        raise AgentConfigError(f"controller: {err}") from None
    return AgentSetup(agent_id, role, vehicle, config, path, mode, rate, neighbor_ids, delivery)


def declared_type(name: str) -> str | None:
    """The ROS parameter type name a parameter is declared with, None for one not in the table."""
    for entry in (*PARAMETERS, *PATH_PARAMETERS):
        if entry[0] == name:
            return entry[1]
    if name == "id":
        return "integer"
    return "double" if name.startswith("vehicle.") and name != "vehicle.kind" else None
