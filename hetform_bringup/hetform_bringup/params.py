"""Validated scenario -> per-node ``ros__parameters`` (names and types: docs/architecture.md).

Every value is ROS-typed: bool, int, double, string, or a homogeneous list of one of them.
Real quantities are always doubles (``100.0``, never ``100``); ids and the seed are integers.

ROS cannot carry an empty list (a params file with ``[]`` leaves the parameter unset, and an
empty Python default is typed BYTE_ARRAY), so **an empty or unset value is omitted**: no
actuator limits (architecture: "empty = none"), no faults, no extra lockstep participants, and
the ``path.*`` parameters of the other path type. Nodes declare such parameters with a None
default and dynamic typing and read a missing one as empty, as ``hetform_sim.parameters`` does.

Offsets and disturbances are expression texts in t; a rotating pattern has already been turned
into such texts by the scenario layer (``hetform_agent.offsets.rotating_offset_texts``).
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Sequence

import yaml

from hetform_agent.common import LEADER_ID
from hetform_sim.world_config import SensorNoise

from .scenario import NOISE_KEYS, ControllerSpec, Gains, PathSpec, Scenario, VehicleSpec

ParameterValue = bool | int | float | str | list
RECORDER_PARTICIPANT = "recorder"
"""Lockstep participant name of the recorder (``/hetform/recorder/progress``)."""
SIMULATOR_NODE = "/sim/simulator"
_SIM_FAULT_KINDS = {"link_break": "break", "packet_loss": "loss", "delay": "delay"}


class ParameterError(LookupError):
    """A node that the scenario does not have (e.g. the controller of a virtual leader)."""


def agent_node_name(agent_id: int) -> str:
    """Fully qualified name of agent i's controller node, ``/agent_<i>/controller``."""
    return f"/agent_{agent_id}/controller"


def _ros(params: dict[str, Any]) -> dict[str, ParameterValue]:
    """``params`` without the unset values (None or an empty list), which ROS cannot carry."""
    return {name: value for name, value in params.items()
            if value is not None and not (isinstance(value, list) and not value)}


def _vehicle(prefix: str, spec: VehicleSpec) -> dict[str, Any]:
    """``vehicle.kind``, ``vehicle.<param>`` and the actuator limits (None = unlimited)."""
    params: dict[str, Any] = {f"{prefix}vehicle.kind": spec.kind}
    params.update({f"{prefix}vehicle.{name}": float(v) for name, v in spec.model.parameters().items()})
    for name, limit in (("actuator_min", spec.actuator_min), ("actuator_max", spec.actuator_max)):
        params[f"{prefix}limits.{name}"] = None if limit is None else [float(v) for v in limit]
    return params


def _path(path: PathSpec) -> dict[str, Any]:
    """``path.*``: x, y for an expression path; waypoints (flat) and speed for a waypoint path."""
    if path.type == "expression":
        return {"path.type": "expression", "path.x": path.x, "path.y": path.y}
    return {"path.type": "waypoints", "path.waypoints": [float(c) for p in path.waypoints for c in p],
            "path.speed": float(path.speed_mps)}


def _gains(gains: Gains) -> dict[str, float]:
    return {"gains.lambda": float(gains.lambda_), "gains.k1": float(gains.k1),
            "gains.k2": float(gains.k2), "gains.c": float(gains.c), "gains.phi": float(gains.phi),
            "gains.omega_min": float(gains.omega_min)}


def _controller(spec: ControllerSpec) -> dict[str, Any]:
    """``controller.preset`` and the options the scenario sets over it (the node resolves the preset)."""
    params: dict[str, Any] = {"controller.preset": spec.preset}
    for key, value in spec.overrides:
        params[f"controller.{key}"] = value if isinstance(value, (bool, str)) else float(value)
    return params


def _noise(prefix: str, noise: SensorNoise) -> dict[str, float]:
    """``<prefix>noise.<std>`` for an agent with noisy sensors; nothing for exact ones."""
    if not noise.active:
        return {}
    return {f"{prefix}noise.{key}": float(getattr(noise, key)) for key in NOISE_KEYS}


def agent_parameters(scenario: Scenario, agent_id: int) -> dict[str, ParameterValue]:
    """Parameters of ``/agent_<id>/controller`` (flat, dotted names; empty values omitted).

    A vehicle leader (role ``leader``) has no ``neighbors``: its one neighbor, the virtual
    reference point of its path, is built on board from ``path.*`` and its GNSS.

    :raises ParameterError: for an unknown id or a virtual leader (it runs no controller).
    """
    leader = scenario.leader
    if agent_id == LEADER_ID:
        if leader.vehicle is None or leader.gains is None or leader.controller is None:
            raise ParameterError("agent 0 is a virtual leader: it runs no controller node")
        spec, gains, controller = scenario.vehicle(leader.vehicle), leader.gains, leader.controller
        neighbors, weights, offsets_x, offsets_y = [], [], [], []
    else:
        try:
            agent = scenario.agent(agent_id)
        except KeyError:
            raise ParameterError(f"no agent {agent_id} in scenario {scenario.name}") from None
        spec, gains, controller = scenario.vehicle(agent.vehicle), agent.gains, agent.controller
        neighbors = [n.id for n in agent.neighbors]
        weights = [float(n.weight) for n in agent.neighbors]
        offsets_x = [n.offset.x for n in agent.neighbors]
        offsets_y = [n.offset.y for n in agent.neighbors]
    timing = scenario.timing
    # The agent keeps time by its input stamps: a /clock subscription would only cost it CPU
    # every step (docs/realtime.md#agent-clock).
    params: dict[str, Any] = {"use_sim_time": False, "id": agent_id,
                              "role": "leader" if agent_id == LEADER_ID else "follower"}
    params.update(_vehicle("", spec))
    params.update({"neighbors": neighbors, "weights": weights, "offsets_x": offsets_x,
                   "offsets_y": offsets_y})
    params.update(_gains(gains))
    params.update(_controller(controller))
    params.update({"linear_law": scenario.linear_law, "control_rate_hz": float(timing.control_rate_hz),
                   "mode": timing.mode, "lockstep_delivery": timing.lockstep_delivery,
                   "link_timeout_s": float(timing.link_timeout_s)})
    if agent_id == LEADER_ID:
        params.update(_path(leader.path))
    return _ros(params)


def simulator_parameters(scenario: Scenario, participants: Sequence[str] | None = None) -> dict[str, ParameterValue]:
    """Parameters of ``/sim/simulator`` (flat, dotted names; empty values omitted).

    :param participants: extra lockstep participants; default ``["recorder"]`` when recording
        is enabled, else none.
    """
    leader, timing = scenario.leader, scenario.timing
    if participants is None:
        participants = [RECORDER_PARTICIPANT] if scenario.record.enabled else []
    params: dict[str, Any] = {"agent_ids": list(scenario.ids), "leader.type": leader.type}
    params.update(_path(leader.path))
    plants = [(LEADER_ID, leader.vehicle, leader.initial_pose, leader.disturbance, leader.noise)] + [
        (a.id, a.vehicle, a.initial_pose, a.disturbance, a.noise) for a in scenario.agents]
    for agent_id, vehicle, pose, disturbance, noise in plants:
        prefix = f"agent_{agent_id}."
        if vehicle is None or pose is None or disturbance is None:
            params[f"{prefix}vehicle.kind"] = "virtual"
            continue
        params.update(_vehicle(prefix, scenario.vehicle(vehicle)))
        params[f"{prefix}initial_pose"] = [float(v) for v in pose]
        params[f"{prefix}disturbance"] = list(disturbance.texts)
        if disturbance.current_mps2:
            params[f"{prefix}current_mps2"] = float(disturbance.current_mps2)
        params.update(_noise(prefix, noise))
    edges = scenario.edges()
    links = [f for f in scenario.faults if f.kind in _SIM_FAULT_KINDS]
    params.update({
        "edges.source": [source for source, _, _ in edges],
        "edges.target": [target for _, target, _ in edges],
        "edges.weight": [float(n.weight) for _, _, n in edges],
        "edges.offset_x": [n.offset.x for _, _, n in edges],
        "edges.offset_y": [n.offset.y for _, _, n in edges],
        "faults.kind": [_SIM_FAULT_KINDS[f.kind] for f in links],
        "faults.source": [f.source for f in links],
        "faults.target": [f.target for f in links],
        "faults.start_s": [float(f.start_s) for f in links],
        "faults.end_s": [-1.0 if f.end_s is None else float(f.end_s) for f in links],
        "faults.value": [float(f.value) for f in links],
        "seed": int(scenario.simulation.seed),
        "control_rate_hz": float(timing.control_rate_hz),
        "max_substep_s": float(timing.max_substep_s),
        "mode": timing.mode,
        "lockstep_delivery": timing.lockstep_delivery,
        "duration_s": float(timing.duration_s),
        "agent_timeout_s": float(timing.agent_timeout_s),
        "command_timeout_s": float(timing.command_timeout_s),
        "on_command_timeout": timing.on_command_timeout,
        "startup_timeout_s": float(timing.startup_timeout_s),
        "resend_s": float(timing.resend_s),
        "max_speed_mps": float(scenario.simulation.max_speed_mps),
        "markers_rate_hz": float(scenario.simulation.markers_rate_hz),
        "participants": [str(p) for p in participants],
    })
    return _ros(params)


def node_parameters(scenario: Scenario, participants: Sequence[str] | None = None
                    ) -> dict[str, dict[str, ParameterValue]]:
    """Parameters of every node of the run by fully qualified node name, the simulator last.

    :param participants: the simulator's extra lockstep participants (see :func:`simulator_parameters`).
    """
    nodes = {agent_node_name(i): agent_parameters(scenario, i) for i in scenario.node_ids}
    nodes[SIMULATOR_NODE] = simulator_parameters(scenario, participants)
    return nodes


def nested(params: dict[str, ParameterValue]) -> dict[str, Any]:
    """Dotted names as nested mappings, the usual layout of a ROS params file."""
    tree: dict[str, Any] = {}
    for name, value in params.items():
        *parents, leaf = name.split(".")
        node = tree
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return tree


_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NOT_PLAIN = frozenset({"true", "false", "yes", "no", "on", "off", "y", "n", "null", "nan", "inf",
                        "infinity"})


class _Dumper(yaml.SafeDumper):
    """Quotes every string that is not a plain identifier: rcl's parser reads an unquoted
    ``1e-05`` or ``inf`` as a double where YAML 1.1 (PyYAML) sees a string."""


def _represent_str(dumper: yaml.SafeDumper, value: str) -> yaml.Node:
    plain = _PLAIN.fullmatch(value) is not None and value.lower() not in _NOT_PLAIN
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=None if plain else "'")


_Dumper.add_representer(str, _represent_str)


def write_parameter_files(scenario: Scenario, run_dir: str | Path,
                          participants: Sequence[str] | None = None) -> dict[str, Path]:
    """One ``ros__parameters`` YAML file per node in ``run_dir/params``.

    Each file is ``{"/agent_3/controller": {"ros__parameters": {...}}}`` (or ``/sim/simulator``),
    for ``--ros-args --params-file``; names are nested (``gains: {k1: 3.0}``).

    :param participants: the simulator's extra lockstep participants (see :func:`simulator_parameters`).
    :returns: node name -> file path (``agent_3_controller.yaml``, ``sim_simulator.yaml``).
    """
    folder = Path(run_dir) / "params"
    folder.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    for node, params in node_parameters(scenario, participants).items():
        path = folder / (node.strip("/").replace("/", "_") + ".yaml")
        document = {node: {"ros__parameters": nested(params)}}
        path.write_text(yaml.dump(document, Dumper=_Dumper, sort_keys=False, default_flow_style=None,
                                  width=100), encoding="utf-8")
        written[node] = path
    return written
