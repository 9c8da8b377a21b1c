"""The agent node: one formation controller per vehicle (docs/design.md sections 1-3).

Node ``controller`` in namespace ``/agent_<id>``. It subscribes to its own ``motion`` and, per
neighbour j, only ``neighbors/agent_<j>/relative_pose`` and ``neighbors/agent_<j>/motion``
(the leader, agent 0, to ``/agent_0/gnss`` instead; its one neighbour is the virtual reference
of its ``path.*``); rclpy adds ``/clock`` (``use_sim_time`` is always true). Every step it
publishes ``cmd`` (ControlInput) and ``status`` (FormationStatus) stamped with the sensor
stamp t_k they answer. The maths is :class:`~hetform_agent.controller.FormationController`;
this module only buffers inputs and converts at the edge.

Lockstep mode (:class:`LockstepInbox`): inputs are buffered by stamp, step k is computed as
soon as the own motion for t_k and, for every neighbour in its ``links_up``, both link
messages stamped t_k are held (and the leader's GNSS for t_k), and it is answered exactly
once; a re-sent own motion of an answered stamp gets the cached command again. Realtime mode
(:class:`LatestInbox`): each new own motion (the simulator sends it last in every sample) steps
on the newest samples at once, as a sensor-triggered controller does: a timer of its own would
add up to a period of latency and drift against the simulator's clock (docs/realtime.md).
In both, a duplicate is ignored and a stale, out-of-order or non-finite input is rejected,
counted (FormationStatus.rejected_messages) and never used; the core holds, drops and takes
back neighbours by their sample stamps (``link_timeout_s``).
"""
from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass, fields
from typing import Any, Hashable, Iterable, Mapping, Sequence

import rclpy
import yaml
from geometry_msgs.msg import PointStamped
from hetform_msgs.msg import BodyMotion, ControlInput, FormationStatus, RelativePose
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.context import Context
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.task import Future

from . import topics
from .executors import make_executor, spin_until_done
from .controller import (
    CONTROLLER_PRESETS, DEFAULT_PRESET, REFERENCE_ID, ControllerConfig, ControllerConfigError, ControlOutput,
    FormationController, Mode, NeighbourSample, OwnMotion, controller_preset, leader_sample,
)
from .conversions import (
    Pose, body_motion, control_input, formation_status, gnss_xy, neighbour_sample, relative_pose, seconds,
    stamp_ns,
)
from .expression import ExpressionError
from .offsets import Offset
from .paths import Path, PathError, make_path
from .vehicles import VEHICLE_KINDS, Vehicle, VehicleParameterError, make_vehicle

NODE_NAME = "controller"
ROLES = ("follower", "leader")
LEADER_ID = 0

_ANSWER_CACHE = 8
"""Answered stamps whose command is kept for re-sends (the simulator re-sends only the open step)."""
_MAX_PENDING = 64
"""Lockstep: stamps kept per buffer while waiting for a step to complete; older ones are forgotten."""
_HALVES_KEPT = 8
"""Realtime: stamps per neighbour kept waiting for the other half of their pair."""
_MISSING = object()
"""Realtime: the half of a pair that has not arrived (None is one that arrived non-finite)."""
_LINK_TIMEOUT_PERIODS = 3.0
"""Default link_timeout_s in control periods (docs/design.md#lost-links)."""
_PHI_PERIODS, _PHI_MIN = 5.0, 0.01
"""Default phi = max(0.01, 5 h): 0.05 at 100 Hz, the paper's 0.01 at 1 kHz (docs/design.md#boundary-layer)."""


class AgentConfigError(ValueError):
    """Agent parameters that cannot make a working controller (one line, names the parameter)."""


# -- inputs ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StepInputs:
    """Everything one step computes from.

    stamp: t_k [ns], the stamp the answer carries; own: the own motion, None if it was not
    finite; samples: neighbour samples received for this step, by id; gnss: the leader's
    (sample time [s], world (x, y) [m]), None when there is no new one.
    """

    stamp: int
    own: OwnMotion | None
    samples: dict[int, NeighbourSample]
    gnss: tuple[float, tuple[float, float]] | None


class _Streams:
    """Per input stream, the newest stamp seen: a repeat is ignored, an older stamp is rejected."""

    def __init__(self, neighbour_ids: Iterable[int]) -> None:
        self._ids = frozenset(int(j) for j in neighbour_ids)
        self._newest: dict[Hashable, int] = {}
        self.rejected = 0
        """Inputs rejected so far: out of order, stale or not finite."""

    def _admit(self, stream: Hashable, stamp: int, value: Any) -> bool:
        """True for a message newer than any before on ``stream``; counts rejected ones.

        A non-finite value (None) is counted and still admitted, so that lockstep knows it arrived.
        """
        newest = self._newest.get(stream)
        if newest is not None and stamp <= newest:
            if stamp < newest:
                self.rejected += 1
            return False
        self._newest[stream] = stamp
        if value is None:
            self.rejected += 1
        return True


def _put(buffer: dict[int, Any], stamp: int, value: Any) -> None:
    """Buffer ``value`` by stamp, forgetting the oldest entries beyond _MAX_PENDING (a step that never completes)."""
    buffer[stamp] = value
    while len(buffer) > _MAX_PENDING:
        del buffer[min(buffer)]


class LockstepInbox(_Streams):
    """Inputs buffered by stamp; a step is released once complete (docs/design.md#lockstep).

    Step t_k is complete when the own motion stamped t_k is held, the leader's GNSS stamped t_k
    too, and for every neighbour j in its ``links_up`` both of j's link messages with the stamp
    announced for j (t_k, or the older one of a delayed sample in ``links_stamps``), finite or
    not (a non-finite one completes the step but is not used). An own motion or GNSS stamped at
    or before the last step released is stale: rejected (a re-send of it is ignored); a link
    message is judged against its own stream only, since a delayed one is older than the step
    that uses it. A link message still buffered when its step is released and not used then
    (j was not listed in links_up) is rejected.
    """

    def __init__(self, neighbour_ids: Iterable[int], needs_gnss: bool) -> None:
        """:param neighbour_ids: N_i. :param needs_gnss: the leader waits for its GNSS too."""
        super().__init__(neighbour_ids)
        self._needs_gnss = needs_gnss
        self._own: dict[int, tuple[OwnMotion | None, dict[int, int]]] = {}
        self._poses: dict[int, dict[int, Pose | None]] = {j: {} for j in self._ids}
        self._motions: dict[int, dict[int, OwnMotion | None]] = {j: {} for j in self._ids}
        self._gnss: dict[int, tuple[float, float] | None] = {}
        self.last_step: int | None = None
        """Stamp of the last step released [ns]."""

    def _admit(self, stream: Hashable, stamp: int, value: Any) -> bool:
        if self.last_step is not None and stamp <= self.last_step and stream in ("own", "gnss"):
            if stamp != self._newest.get(stream):  # else a re-send of an input already used
                self.rejected += 1
            return False
        return super()._admit(stream, stamp, value)

    def add_own(self, stamp: int, motion: OwnMotion | None, links_up: Iterable[int],
                links_stamps: Sequence[int] = ()) -> None:
        """The own motion stamped ``stamp`` [ns] (None: not finite) with its links_up.

        :param links_stamps: the stamp [ns] of each links_up entry's messages; empty: all ``stamp``.
        """
        if self._admit("own", stamp, motion):
            up = [int(j) for j in links_up]
            stamps = [int(s) for s in links_stamps] if len(links_stamps) == len(up) else [stamp] * len(up)
            _put(self._own, stamp, (motion, {j: s for j, s in sorted(zip(up, stamps)) if j in self._ids}))

    def add_pose(self, j: int, stamp: int, pose: Pose | None) -> None:
        """Neighbour j's relative pose stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit(("pose", j), stamp, pose):
            _put(self._poses[j], stamp, pose)

    def add_motion(self, j: int, stamp: int, motion: OwnMotion | None) -> None:
        """Neighbour j's broadcast motion stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit(("motion", j), stamp, motion):
            _put(self._motions[j], stamp, motion)

    def add_gnss(self, stamp: int, xy: tuple[float, float] | None) -> None:
        """The leader's GNSS position stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit("gnss", stamp, xy):
            _put(self._gnss, stamp, xy)

    def _complete(self, stamp: int) -> bool:
        if self._needs_gnss and stamp not in self._gnss:
            return False
        return all(s in self._poses[j] and s in self._motions[j] for j, s in self._own[stamp][1].items())

    def take(self) -> StepInputs | None:
        """The oldest complete step (abandoning older incomplete ones), or None."""
        for stamp in sorted(self._own):
            if self._complete(stamp):
                return self._release(stamp)
        return None

    def _release(self, stamp: int) -> StepInputs:
        own, links_up = self._own[stamp]
        samples: dict[int, NeighbourSample] = {}
        for j, used in links_up.items():
            pose, motion = self._poses[j].pop(used), self._motions[j].pop(used)
            if pose is not None and motion is not None:
                samples[j] = neighbour_sample(j, pose, motion)
        xy = self._gnss.get(stamp) if self._needs_gnss else None
        for j in self._ids:
            for buffer in (self._poses[j], self._motions[j]):
                for s in [s for s in buffer if s <= stamp]:
                    if buffer.pop(s) is not None:  # valid but not announced for this step: never used
                        self.rejected += 1
        for buffer in (self._own, self._gnss):
            for s in [s for s in buffer if s <= stamp]:
                del buffer[s]
        self.last_step = stamp
        return StepInputs(stamp, own, samples, None if xy is None else (seconds(stamp), xy))


class LatestInbox(_Streams):
    """Realtime: the newest own motion, each neighbour's newest complete pair, the newest GNSS."""

    def __init__(self, neighbour_ids: Iterable[int]) -> None:
        """:param neighbour_ids: N_i."""
        super().__init__(neighbour_ids)
        self._own: tuple[int, OwnMotion] | None = None
        self._halves: dict[int, dict[int, list[Any]]] = {j: {} for j in self._ids}
        self._fresh: dict[int, NeighbourSample] = {}
        self._gnss: tuple[int, tuple[float, float]] | None = None
        self._gnss_used: int | None = None
        self._last_step: int | None = None

    def add_own(self, stamp: int, motion: OwnMotion | None, links_up: Iterable[int] = (),
                links_stamps: Sequence[int] = ()) -> None:
        """The own motion stamped ``stamp`` [ns] (None: not finite); links_up and links_stamps are lockstep fields."""
        if self._admit("own", stamp, motion) and motion is not None:
            self._own = (stamp, motion)

    def add_pose(self, j: int, stamp: int, pose: Pose | None) -> None:
        """Neighbour j's relative pose stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit(("pose", j), stamp, pose):
            self._half(j, stamp, 0, pose)

    def add_motion(self, j: int, stamp: int, motion: OwnMotion | None) -> None:
        """Neighbour j's broadcast motion stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit(("motion", j), stamp, motion):
            self._half(j, stamp, 1, motion)

    def _half(self, j: int, stamp: int, index: int, value: Any) -> None:
        """File one half of j's pair at ``stamp``; a completed pair supersedes every older half."""
        halves = self._halves[j]
        pair = halves.setdefault(stamp, [_MISSING, _MISSING])
        pair[index] = value
        if pair[0] is _MISSING or pair[1] is _MISSING:
            while len(halves) > _HALVES_KEPT:
                del halves[min(halves)]
            return
        for s in [s for s in halves if s <= stamp]:
            del halves[s]
        if pair[0] is not None and pair[1] is not None:
            self._fresh[j] = neighbour_sample(j, pair[0], pair[1])

    def add_gnss(self, stamp: int, xy: tuple[float, float] | None) -> None:
        """The leader's GNSS position stamped ``stamp`` [ns] (None: not finite)."""
        if self._admit("gnss", stamp, xy) and xy is not None:
            self._gnss = (stamp, xy)

    def take(self) -> StepInputs | None:
        """The newest inputs if the own motion is newer than the last step's, else None."""
        if self._own is None or (self._last_step is not None and self._own[0] <= self._last_step):
            return None
        stamp, own = self._own
        samples, self._fresh = self._fresh, {}
        gnss = None
        if self._gnss is not None and self._gnss[0] != self._gnss_used:
            self._gnss_used = self._gnss[0]
            gnss = (seconds(self._gnss[0]), self._gnss[1])
        self._last_step = stamp
        return StepInputs(stamp, own, samples, gnss)


# -- parameters --------------------------------------------------------------------------------

_T = Parameter.Type
_CONFIG_DEFAULTS = {f.name: f.default for f in fields(ControllerConfig)}
_PARAMETERS: tuple[tuple[str, Parameter.Type, Any, str], ...] = (
    ("role", _T.STRING, "follower", "'follower', or 'leader' (agent 0: tracks path.* with GNSS)"),
    ("vehicle.kind", _T.STRING, None, f"vehicle model: {', '.join(VEHICLE_KINDS)}"),
    ("neighbors", _T.INTEGER_ARRAY, None, "ids j of the neighbours N_i (a follower needs at least one)"),
    ("weights", _T.DOUBLE_ARRAY, None, "w_ij > 0 per neighbour, renormalised over those in use (Eq. 6)"),
    ("offsets_x", _T.STRING_ARRAY, None, "d^x_ij(t) per neighbour, an expression in t [m] (Eq. 5)"),
    ("offsets_y", _T.STRING_ARRAY, None, "d^y_ij(t) per neighbour, an expression in t [m] (Eq. 5)"),
    ("gains.lambda", _T.DOUBLE, _CONFIG_DEFAULTS["lambda_"], "lambda < 0 of the error transform, Eq. (8)"),
    ("gains.k1", _T.DOUBLE, _CONFIG_DEFAULTS["k1"], "k1 of u1, Eq. (25) / Remark 3"),
    ("gains.k2", _T.DOUBLE, _CONFIG_DEFAULTS["k2"], "k2 of u2, Eq. (21)"),
    ("gains.c", _T.DOUBLE, _CONFIG_DEFAULTS["c"], "c of the sliding variable, Eq. (22)"),
    ("gains.phi", _T.DOUBLE, None, "boundary layer of sat = tanh(./phi); unset: max(0.01, 5/control_rate_hz)"),
    ("gains.omega_min", _T.DOUBLE, _CONFIG_DEFAULTS["omega_min"],
     "linear_law 'paper': |omega| below which Remark 3 is used [rad/s]"),
    ("linear_law", _T.STRING, _CONFIG_DEFAULTS["linear_law"], "'remark3' (default) or 'paper' (Eq. 25)"),
    ("control_rate_hz", _T.DOUBLE, 100.0, "control rate [Hz] (h of the sampled laws)"),
    ("mode", _T.STRING, "lockstep", f"one of {', '.join(topics.MODES)} (docs/design.md#time)"),
    ("link_timeout_s", _T.DOUBLE, None, "hold time of a silent neighbour [s]; unset: 3 control periods"),
    ("limits.actuator_min", _T.DOUBLE_ARRAY, None, "lower physical input limits, 2 values or empty (none)"),
    ("limits.actuator_max", _T.DOUBLE_ARRAY, None, "upper physical input limits, 2 values or empty (none)"),
    ("controller.preset", _T.STRING, DEFAULT_PRESET,
     f"sampling options preset: {', '.join(CONTROLLER_PRESETS)}; the controller.* below override it"),
    ("controller.switching", _T.STRING, None, "'tanh' (tanh(./phi), the paper's) or 'implicit'; unset: the preset's"),
    ("controller.disturbance_estimate", _T.BOOL, None,
     "one-step estimate of delta_x, delta_omega; unset: the preset's"),
    ("controller.estimate_lowpass_s", _T.DOUBLE, None, "low-pass on the estimate [s], 0 = none; unset: the preset's"),
    ("controller.heading_corrector", _T.BOOL, None, "pbar'' interpolated over ODE (7)'s period; unset: the preset's"),
    ("controller.accel_lowpass_s", _T.DOUBLE, None,
     "low-pass on the neighbours' accelerations [s], 0 = none; unset: the preset's"),
    ("controller.implicit_periods", _T.DOUBLE, None,
     "horizon of the implicit term in control periods, >= 1 (1: deadbeat); unset: the preset's"),
    ("controller.guidance", _T.STRING, None,
     "'none' (ODE (7) on pbar', the paper's) or 'los' (line-of-sight corrected); unset: the preset's"),
    ("controller.los_k_l", _T.DOUBLE, None, "LOS lateral gain k_l > 0 [1/s]; unset: the preset's"),
    ("controller.los_c_max", _T.DOUBLE, None, "LOS largest lateral correction c_max > 0 [m/s]; unset: the preset's"),
    ("controller.los_t_max", _T.DOUBLE, None, "LOS tangent of the largest LOS angle t_max > 0; unset: the preset's"),
    ("controller.los_k_i", _T.DOUBLE, None, "LOS integral gain k_i >= 0 [1/s], 0 = none; unset: the preset's"),
    ("controller.los_e_i", _T.DOUBLE, None, "LOS integrand gate e_I > 0 [m]; unset: the preset's"),
    ("controller.los_i_max", _T.DOUBLE, None, "LOS bound on |k_i I| >= 0 [m]; unset: the preset's"),
)
_CONTROLLER_OPTIONS = ("switching", "disturbance_estimate", "estimate_lowpass_s", "heading_corrector",
                       "accel_lowpass_s", "implicit_periods", "guidance", "los_k_l", "los_c_max", "los_t_max",
                       "los_k_i", "los_e_i", "los_i_max")
"""ControllerConfig fields set by ``controller.preset`` and overridable one by one as ``controller.<field>``."""
_PATH_PARAMETERS: tuple[tuple[str, Parameter.Type, Any, str], ...] = (
    ("path.type", _T.STRING, "expression", "leader reference path: 'expression' or 'waypoints'"),
    ("path.x", _T.STRING, None, "expression path: x(t) [m]"),
    ("path.y", _T.STRING, None, "expression path: y(t) [m]"),
    ("path.waypoints", _T.DOUBLE_ARRAY, None, "waypoint path: flat [x0, y0, x1, y1, ...] [m]"),
    ("path.speed", _T.DOUBLE, None, "waypoint path: mean speed [m/s]"),
)
_DEFAULTS = {name: default for name, _, default, _ in (*_PARAMETERS, *_PATH_PARAMETERS) if default is not None}
_CHECKED_PREFIXES = ("vehicle.", "gains.", "limits.", "path.", "controller.")
"""Parameter groups in which an undeclared name can only be a typo."""


@dataclass(frozen=True)
class AgentSetup:
    """A validated agent: what the node builds from its parameters.

    neighbour_ids: the neighbours whose links it subscribes to (empty for the leader, whose
    one neighbour, the path reference, is computed on board).
    """

    agent_id: int
    role: str
    vehicle: Vehicle
    config: ControllerConfig
    path: Path | None
    mode: str
    control_rate_hz: float
    neighbour_ids: tuple[int, ...]


def _limit(values: dict[str, Any], name: str) -> tuple[float, float] | None:
    limit = values.get(name)
    if not limit:
        return None
    if len(limit) != 2:
        raise AgentConfigError(f"{name} must have 2 values (or none), got {len(limit)}")
    return (float(limit[0]), float(limit[1]))


def _neighbours(agent_id: int, values: dict[str, Any]) -> dict[int, tuple[float, Offset]]:
    """N_i with weights and offsets from the per-neighbour parameter arrays."""
    ids = [int(j) for j in values.get("neighbors") or ()]
    if not ids:
        raise AgentConfigError("neighbors is empty: a follower needs at least one neighbour")
    if len(set(ids)) != len(ids) or agent_id in ids or min(ids) < 0:
        raise AgentConfigError(f"neighbors {ids} must be distinct ids >= 0 other than the agent's own {agent_id}")
    arrays = {name: list(values.get(name) or ()) for name in ("weights", "offsets_x", "offsets_y")}
    for name, array in arrays.items():
        if len(array) != len(ids):
            raise AgentConfigError(f"{name} has {len(array)} entries for {len(ids)} neighbors")
    neighbours = {}
    for j, weight, x_text, y_text in zip(ids, arrays["weights"], arrays["offsets_x"], arrays["offsets_y"]):
        try:
            neighbours[j] = (float(weight), Offset.from_strings(x_text, y_text))
        except ExpressionError as err:
            raise AgentConfigError(f"offset of neighbour {j}: {err}") from None
    return neighbours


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
    if mode not in topics.MODES:
        raise AgentConfigError(f"mode must be one of {', '.join(topics.MODES)}, got {mode!r}")
    rate = values.get("control_rate_hz")
    if isinstance(rate, bool) or not isinstance(rate, (int, float)) or not (math.isfinite(rate) and rate > 0.0):
        raise AgentConfigError(f"control_rate_hz must be positive and finite, got {rate!r}")
    rate = float(rate)
    period = 1.0 / rate
    kind = values.get("vehicle.kind")
    prefix = "vehicle."
    try:
        vehicle = make_vehicle(kind, {k[len(prefix):]: v for k, v in values.items()
                                      if k.startswith(prefix) and k != "vehicle.kind" and v is not None})
    except VehicleParameterError as err:
        raise AgentConfigError(f"vehicle: {err}") from None
    path = None
    if role == "leader":
        if values.get("neighbors"):
            raise AgentConfigError("a leader takes no neighbors: its one neighbour is its path reference")
        try:
            path = make_path(values.get("path.type"), **{k[len("path."):]: v for k, v in values.items()
                                                        if k.startswith("path.") and k != "path.type"})
        except PathError as err:
            raise AgentConfigError(str(err)) from None
        neighbours = {REFERENCE_ID: (1.0, Offset.constant(0.0, 0.0))}
        neighbour_ids: tuple[int, ...] = ()
    else:
        neighbours = _neighbours(agent_id, values)
        neighbour_ids = tuple(sorted(neighbours))
    phi = values.get("gains.phi")
    timeout = values.get("link_timeout_s")
    try:
        options = controller_preset(values["controller.preset"])
    except ControllerConfigError as err:
        raise AgentConfigError(f"controller.preset: {err}") from None
    options.update({name: values[f"controller.{name}"] for name in _CONTROLLER_OPTIONS
                    if values.get(f"controller.{name}") is not None})
    try:
        config = ControllerConfig(
            neighbours=neighbours, lambda_=values["gains.lambda"], k1=values["gains.k1"], k2=values["gains.k2"],
            c=values["gains.c"], phi=max(_PHI_MIN, _PHI_PERIODS * period) if phi is None else phi,
            linear_law=values["linear_law"], omega_min=values["gains.omega_min"], control_period_s=period,
            link_timeout_s=_LINK_TIMEOUT_PERIODS * period if timeout is None else timeout,
            actuator_min=_limit(values, "limits.actuator_min"), actuator_max=_limit(values, "limits.actuator_max"),
            **options)
    except ControllerConfigError as err:
        raise AgentConfigError(f"controller: {err}") from None
    return AgentSetup(agent_id, role, vehicle, config, path, mode, rate, neighbour_ids)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _as_parameter(name: str, value: Any, expected: Parameter.Type | None) -> Parameter | None:
    """An in-process override as a typed Parameter: ints become floats where doubles are declared.

    Empty lists give None (an unset array), because rclpy types an empty list as a byte array.
    """
    if isinstance(value, Parameter):
        return value
    if isinstance(value, (list, tuple)):
        if not value:
            return None
        if expected is _T.DOUBLE_ARRAY and all(_is_number(v) for v in value):
            value = [float(v) for v in value]
        return Parameter(name, value=list(value))
    if expected is _T.DOUBLE and _is_number(value):
        value = float(value)
    return Parameter(name, value=value)


def _declared_type(name: str) -> Parameter.Type | None:
    for entry in (*_PARAMETERS, *_PATH_PARAMETERS):
        if entry[0] == name:
            return entry[1]
    if name == "id":
        return _T.INTEGER
    return _T.DOUBLE if name.startswith("vehicle.") and name != "vehicle.kind" else None


# -- the node ----------------------------------------------------------------------------------


class AgentNode(Node):
    """Agent i's controller node: own motion and its neighbours' links in, cmd and status out.

    :param agent_id: i; the node is ``/agent_<i>/controller``.
    :param parameter_overrides: parameter name -> value (or rclpy Parameters), applied over
        the command line's ``--ros-args`` (tests and the in-process launcher use this).
    :param context: the rclpy context (default: the global one).
    :param cli_args: node-local ROS arguments.
    :raises AgentConfigError: invalid parameters (the node is destroyed again).
    """

    def __init__(self, agent_id: int, *, parameter_overrides: Mapping[str, Any] | Sequence[Parameter] | None = None,
                 context: Context | None = None, cli_args: list[str] | None = None) -> None:
        if isinstance(agent_id, bool) or not isinstance(agent_id, int) or agent_id < 0:
            raise AgentConfigError(f"agent id must be an integer >= 0, got {agent_id!r}")
        items = parameter_overrides.items() if isinstance(parameter_overrides, Mapping) else \
            ((p.name, p) for p in parameter_overrides or ())
        overrides = [p for p in (_as_parameter(n, v, _declared_type(n)) for n, v in items) if p is not None]
        overrides.append(Parameter("use_sim_time", value=True))
        super().__init__(NODE_NAME, namespace=topics.agent_namespace(agent_id), context=context,
                         cli_args=cli_args, parameter_overrides=overrides)
        try:
            self.setup = build_setup(agent_id, self._declare_all(agent_id))
        except Exception:
            self.destroy_node()
            raise
        self._id = agent_id
        setup = self.setup
        self._vehicle = setup.vehicle
        self._controller = FormationController(setup.vehicle, setup.config)
        self._path = setup.path
        lockstep = setup.mode == "lockstep"
        self._inbox = LockstepInbox(setup.neighbour_ids, setup.path is not None) if lockstep \
            else LatestInbox(setup.neighbour_ids)
        self._carry: dict[int, NeighbourSample] = {}
        self._last_output: ControlOutput | None = None
        self._answers: dict[int, Any] = {}
        self._core_rejected = 0
        self._cmd_pub = self.create_publisher(ControlInput, "cmd", topics.command_qos(setup.mode),
                                              event_callbacks=topics.NO_PUBLISHER_EVENTS)
        self._status_pub = self.create_publisher(FormationStatus, "status", topics.record_qos(),
                                                 event_callbacks=topics.NO_PUBLISHER_EVENTS)
        qos, quiet = topics.sensor_qos(setup.mode), topics.NO_SUBSCRIPTION_EVENTS
        for j in setup.neighbour_ids:
            self.create_subscription(RelativePose, topics.relative_pose_topic(agent_id, j),
                                     lambda msg, j=j: self._on_relative_pose(j, msg), qos, event_callbacks=quiet)
            self.create_subscription(BodyMotion, topics.neighbour_motion_topic(agent_id, j),
                                     lambda msg, j=j: self._on_neighbour_motion(j, msg), qos, event_callbacks=quiet)
        if setup.path is not None:
            self.create_subscription(PointStamped, topics.GNSS_TOPIC, self._on_gnss, qos, event_callbacks=quiet)
        # Last: an executor that finds several inputs ready takes them in creation order, so a
        # realtime step triggered by the own motion sees that sample's link messages first.
        self.create_subscription(BodyMotion, topics.motion_topic(agent_id), self._on_own_motion, qos,
                                 event_callbacks=quiet)
        self.get_logger().info(
            f"agent {agent_id}: {setup.role} {setup.vehicle.kind}, {setup.mode} at {setup.control_rate_hz:g} Hz, "
            f"neighbours {list(setup.neighbour_ids) or ['path reference']}")

    @property
    def rejected_messages(self) -> int:
        """Inputs rejected so far (stale, out of order, non-finite), as FormationStatus reports them."""
        return self._inbox.rejected + self._core_rejected

    def _declare_all(self, agent_id: int) -> dict[str, Any]:
        """Declare every parameter (typed, described, read-only) and return name -> value (None: unset)."""
        values = {"id": self._declare("id", _T.INTEGER, agent_id, "this agent's id i (its namespace /agent_<i>)")}
        if values["id"] != agent_id:
            raise AgentConfigError(f"parameter id = {values['id']} does not match the node's agent id {agent_id}")
        for name, type_, default, description in _PARAMETERS:
            values[name] = self._declare(name, type_, default, description)
        kind = values["vehicle.kind"]
        cls = VEHICLE_KINDS.get(kind)
        if cls is None:
            raise AgentConfigError(f"vehicle.kind must be one of {', '.join(VEHICLE_KINDS)}, "
                                   + ("but it is not set" if kind is None else f"got {kind!r}"))
        required = cls.required_parameter_names()
        for name in cls.parameter_names():
            values[f"vehicle.{name}"] = self._declare(
                f"vehicle.{name}", _T.DOUBLE, None,
                f"{cls.kind} parameter {name}" + ("" if name in required else " (optional)"))
        if values["role"] == "leader":
            for name, type_, default, description in _PATH_PARAMETERS:
                values[name] = self._declare(name, type_, default, description)
        # rclpy silently ignores overrides nobody declares; in these groups that is a typo.
        unknown = sorted(name for name in self._parameter_overrides
                         if name.startswith(_CHECKED_PREFIXES) and not self.has_parameter(name))
        if unknown:
            raise AgentConfigError(f"unknown parameter(s) {', '.join(unknown)}")
        return values

    def _declare(self, name: str, type_: Parameter.Type, default: Any, description: str) -> Any:
        descriptor = ParameterDescriptor(description=description, read_only=True)
        try:
            return self.declare_parameter(name, type_ if default is None else default, descriptor).value
        except ParameterException:
            override = self._parameter_overrides.get(name)
            got = override.value if override is not None else None
            hint = ""
            if type_ is _T.DOUBLE and isinstance(got, int):
                hint = f" (write {float(got)!r})"
            elif type_ is _T.DOUBLE_ARRAY and isinstance(got, list):
                hint = " (write floats, e.g. 1.0 for 1)"
            raise AgentConfigError(
                f"parameter {name} must be of type {type_.name.lower()}, got {got!r}{hint}") from None

    # -- callbacks: convert at the edge, buffer, step when complete

    def _on_own_motion(self, msg: BodyMotion) -> None:
        stamp = stamp_ns(msg.header.stamp)
        cached = self._answers.get(stamp)
        if cached is not None:
            self._cmd_pub.publish(cached)
            return
        self._inbox.add_own(stamp, body_motion(msg) if msg.id == self._id else None, msg.links_up,
                            [stamp_ns(s) for s in msg.links_stamps])
        if isinstance(self._inbox, LockstepInbox):
            self._drain()
        elif (inputs := self._inbox.take()) is not None:
            self._step(inputs)

    def _on_relative_pose(self, j: int, msg: RelativePose) -> None:
        valid = msg.observer_id == self._id and msg.target_id == j
        self._inbox.add_pose(j, stamp_ns(msg.header.stamp), relative_pose(msg) if valid else None)
        self._drain()

    def _on_neighbour_motion(self, j: int, msg: BodyMotion) -> None:
        self._inbox.add_motion(j, stamp_ns(msg.header.stamp), body_motion(msg) if msg.id == j else None)
        self._drain()

    def _on_gnss(self, msg: PointStamped) -> None:
        self._inbox.add_gnss(stamp_ns(msg.header.stamp), gnss_xy(msg))
        self._drain()

    def _drain(self) -> None:
        if isinstance(self._inbox, LockstepInbox):
            while (inputs := self._inbox.take()) is not None:
                self._step(inputs)

    def _step(self, inputs: StepInputs) -> None:
        """Run the core on one step's inputs and publish its answer."""
        samples = {**self._carry, **inputs.samples}
        own = inputs.own
        if own is None:
            # No own motion to compute with: repeat the last answer (the plant's zero-order
            # hold) and keep the neighbours' samples for the next step.
            self._carry = samples
            output = self._held()
        else:
            self._carry = {}
            if self._path is not None and inputs.gnss is not None:
                t_gnss, xy = inputs.gnss
                samples[REFERENCE_ID] = leader_sample(self._path, t_gnss, own.heading, xy)
            try:
                output = self._controller.step(own, samples)
            except (ValueError, ArithmeticError) as err:
                self.get_logger().error(f"step at t = {own.t:.3f} s failed, command held: {err}",
                                        throttle_duration_sec=5.0)
                output = self._held()
            else:
                self._core_rejected += output.rejected
                self._last_output = output
        cmd = control_input(self._id, inputs.stamp, output, self._vehicle.actuator_names)
        self._cmd_pub.publish(cmd)
        self._status_pub.publish(formation_status(self._id, inputs.stamp, output, self.rejected_messages))
        self._answers[inputs.stamp] = cmd
        if len(self._answers) > _ANSWER_CACHE:
            del self._answers[next(iter(self._answers))]

    def _held(self) -> ControlOutput:
        """The last output, or before any a zero command in HOLD."""
        if self._last_output is not None:
            return self._last_output
        nan3 = (math.nan, math.nan, math.nan)
        return ControlOutput(0.0, 0.0, self._vehicle.to_physical(0.0, 0.0), nan3, nan3, math.nan, Mode.HOLD,
                             (), (), False, 0, math.nan, math.nan)


# -- process entry point -----------------------------------------------------------------------

_AGENT_KEY = re.compile(r"^/?agent_(\d+)/" + NODE_NAME + "$")


def _params_files(argv: Sequence[str]) -> list[str]:
    """The ``--params-file`` paths inside ``--ros-args`` sections of ``argv``."""
    files, inside = [], False
    for k, arg in enumerate(argv):
        if arg == "--ros-args":
            inside = True
        elif arg == "--":
            inside = False
        elif inside and arg == "--params-file" and k + 1 < len(argv):
            files.append(argv[k + 1])
    return files


def bootstrap_agent_id(argv: Sequence[str], context: Context | None = None) -> int:
    """The agent id from the ``id`` parameter, read before the node whose namespace it fixes.

    A probe node ``controller`` (in the namespace of any ``__ns`` remapping) reads ``-p id:=<n>``,
    ``/**`` and its own section; failing that, a params file with exactly one
    ``/agent_<n>/controller`` section gives its ``id``.

    :param argv: the process arguments (with ``--ros-args``).
    :param context: the initialised rclpy context.
    :raises AgentConfigError: no id, or an ambiguous one.
    """
    probe = Node(NODE_NAME, context=context, start_parameter_services=False, enable_rosout=False)
    try:
        agent_id = probe.declare_parameter("id", _T.INTEGER).value
    except ParameterException:
        raise AgentConfigError("parameter id must be an integer") from None
    finally:
        probe.destroy_node()
    if agent_id is not None:
        return agent_id
    found = set()
    for path in _params_files(argv):
        try:
            with open(path, encoding="utf-8") as handle:
                document = yaml.safe_load(handle) or {}
        except (OSError, yaml.YAMLError) as err:
            raise AgentConfigError(f"cannot read params file {path}: {err}") from None
        for key, section in document.items() if isinstance(document, dict) else ():
            parameters = section.get("ros__parameters") if isinstance(section, dict) else None
            if _AGENT_KEY.match(str(key)) and isinstance(parameters, dict) and "id" in parameters:
                found.add(parameters["id"])
    if len(found) != 1:
        raise AgentConfigError("parameter id is not set (pass -p id:=<n> or a params file with one agent)"
                               if not found else f"params files give several ids: {sorted(found)}")
    agent_id = found.pop()
    if isinstance(agent_id, bool) or not isinstance(agent_id, int):
        raise AgentConfigError(f"parameter id must be an integer, got {agent_id!r}")
    return agent_id


def main(args: list[str] | None = None) -> int:
    """Entry point ``hetform_agent``: ``hetform_agent --ros-args --params-file agent_3.yaml``.

    :param args: process arguments (default ``sys.argv``).
    :returns: the exit code: 0 after a clean shutdown, 2 for bad parameters (one line on stderr).
    """
    argv = list(sys.argv if args is None else args)
    rclpy.init(args=argv)
    node = None
    try:
        node = AgentNode(bootstrap_agent_id(argv))
        executor = make_executor()
        executor.add_node(node)
        spin_until_done(executor, Future())  # until shutdown (SIGINT/SIGTERM)
    except AgentConfigError as err:
        print(f"hetform_agent: error: {err}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
