"""The agent node: one formation controller per vehicle (docs/design.md sections 1-3).

Node ``controller`` in namespace ``/agent_<id>``. It subscribes to its own ``motion`` and, per
neighbor j, only ``neighbors/agent_<j>/relative_pose`` and ``neighbors/agent_<j>/motion``
(the leader, agent 0, to ``/agent_0/gnss`` instead; its one neighbor is the virtual reference
of its ``path.*``). It has no clock subscription: every time it uses is a message stamp, so it
runs with ``use_sim_time`` false (docs/realtime.md#agent-clock). Every step it publishes
``cmd`` (ControlInput) and ``status`` (FormationStatus) stamped with the sensor stamp t_k they
answer, and that status also on ``mode`` when its mode changed. The maths is
:class:`~hetform_agent.controller.FormationController`; this module only buffers inputs and
converts at the edge.

Its parameters and the agent they build are :mod:`~hetform_agent.agent_parameters`; which
inputs a step computes from is decided by an inbox (:mod:`~hetform_agent.inbox`). Lockstep:
step k is computed once its inputs stamped t_k are complete and answered exactly once; a
re-sent own motion of the last answered stamp gets that command again (the simulator re-sends
only its open step, which is the newest an agent can have answered). Realtime: each new own
motion (the simulator sends it last in every sample) steps on the newest samples at once, as a
sensor-triggered controller does: a timer of its own would add up to a period of latency and
drift against the simulator's clock (docs/realtime.md). Rejected inputs are counted
(FormationStatus.rejected_messages) and never used; the core holds, drops and takes back
neighbors by their sample stamps (``link_timeout_s``).
"""
from __future__ import annotations

import math
import re
import sys
from typing import Any, Mapping, Sequence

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
from .agent_parameters import (
    CHECKED_PREFIXES, PARAMETERS, PATH_PARAMETERS, AgentConfigError, build_setup, declared_type,
)
from .common import EXIT_BAD_PARAMETERS, EXIT_OK, is_number
from .controller import ControlOutput, FormationController, Mode
from .conversions import (
    body_motion, control_input_message, fill_control_input, fill_formation_status, formation_status_message, gnss_xy,
    relative_pose, stamp_ns,
)
from .executors import make_executor, shutdown_errors_as_shutdown, sigint_through_rclpy_only, spin_until_done
from .inbox import LatestInbox, LockstepInbox, StepInputs
from .motion import NeighborSample
from .paths import REFERENCE_ID, reference_sample
from .vehicles import VEHICLE_KINDS

NODE_NAME = "controller"

_T = Parameter.Type


def _ros_type(name: str) -> Parameter.Type:
    """The rclpy type of a type name in the parameter table ("double_array" -> DOUBLE_ARRAY)."""
    return _T[name.upper()]


def _override_type(name: str) -> Parameter.Type | None:
    declared = declared_type(name)
    return None if declared is None else _ros_type(declared)


def _as_parameter(name: str, value: Any, expected: Parameter.Type | None) -> Parameter | None:
    """An in-process override as a typed Parameter: ints become floats where doubles are declared.

    Empty lists give None (an unset array), because rclpy types an empty list as a byte array.
    """
    if isinstance(value, Parameter):
        return value
    if isinstance(value, (list, tuple)):
        if not value:
            return None
        if expected is _T.DOUBLE_ARRAY and all(is_number(v) for v in value):
            value = [float(v) for v in value]
        return Parameter(name, value=list(value))
    if expected is _T.DOUBLE and is_number(value):
        value = float(value)
    return Parameter(name, value=value)


# -- the node ----------------------------------------------------------------------------------


class AgentNode(Node):
    """Agent i's controller node: own motion and its neighbors' links in, cmd and status out.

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
        overrides = [p for p in (_as_parameter(n, v, _override_type(n)) for n, v in items) if p is not None]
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
        self._inbox = LockstepInbox(setup.neighbor_ids, setup.path is not None) if lockstep \
            else LatestInbox(setup.neighbor_ids)
        self._carry: dict[int, NeighborSample] = {}
        self._last_output: ControlOutput | None = None
        # One message each, filled again every step: building both anew cost about 20 us more per step.
        self._cmd = control_input_message(self._id, setup.vehicle.actuator_names)
        self._status = formation_status_message(self._id)
        self._answered: int | None = None
        self._core_rejected = 0
        self._cmd_pub = self.create_publisher(ControlInput, "cmd", topics.command_qos(setup.mode),
                                              event_callbacks=topics.NO_PUBLISHER_EVENTS)
        self._status_pub = self.create_publisher(FormationStatus, "status", topics.record_qos(),
                                                 event_callbacks=topics.NO_PUBLISHER_EVENTS)
        self._mode_pub = self.create_publisher(FormationStatus, "mode", topics.record_qos(),
                                               event_callbacks=topics.NO_PUBLISHER_EVENTS)
        self._last_mode: int | None = None
        qos = topics.loop_reader_qos(topics.sensor_qos(setup.mode), setup.mode, setup.lockstep_delivery)
        quiet = topics.NO_SUBSCRIPTION_EVENTS
        for j in setup.neighbor_ids:
            self.create_subscription(RelativePose, topics.relative_pose_topic(agent_id, j),
                                     lambda msg, j=j: self._on_relative_pose(j, msg), qos, event_callbacks=quiet)
            self.create_subscription(BodyMotion, topics.neighbor_motion_topic(agent_id, j),
                                     lambda msg, j=j: self._on_neighbor_motion(j, msg), qos, event_callbacks=quiet)
        if setup.path is not None:
            self.create_subscription(PointStamped, topics.GNSS_TOPIC, self._on_gnss, qos, event_callbacks=quiet)
        # Last: an executor that finds several inputs ready takes them in creation order, so a
        # realtime step triggered by the own motion sees that sample's link messages first.
        self.create_subscription(BodyMotion, topics.motion_topic(agent_id), self._on_own_motion, qos,
                                 event_callbacks=quiet)
        self.get_logger().info(
            f"agent {agent_id}: {setup.role} {setup.vehicle.kind}, {setup.mode} at {setup.control_rate_hz:g} Hz, "
            f"neighbors {list(setup.neighbor_ids) or ['path reference']}")

    @property
    def rejected_messages(self) -> int:
        """Inputs rejected so far (stale, out of order, non-finite), as FormationStatus reports them."""
        return self._inbox.rejected + self._core_rejected

    def _declare_all(self, agent_id: int) -> dict[str, Any]:
        """Declare every parameter (typed, described, read-only) and return name -> value (None: unset)."""
        values = {"id": self._declare("id", _T.INTEGER, agent_id, "this agent's id i (its namespace /agent_<i>)")}
        if values["id"] != agent_id:
            raise AgentConfigError(f"parameter id = {values['id']} does not match the node's agent id {agent_id}")
        for name, type_, default, description in PARAMETERS:
            values[name] = self._declare(name, _ros_type(type_), default, description)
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
            for name, type_, default, description in PATH_PARAMETERS:
                values[name] = self._declare(name, _ros_type(type_), default, description)
        # rclpy silently ignores overrides nobody declares; in these groups that is a typo.
        unknown = sorted(name for name in self._parameter_overrides
                         if name.startswith(CHECKED_PREFIXES) and not self.has_parameter(name))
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
        if stamp == self._answered:  # the simulator's re-send: this step's answer is still in self._cmd
            self._cmd_pub.publish(self._cmd)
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

    def _on_neighbor_motion(self, j: int, msg: BodyMotion) -> None:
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
            # hold) and keep the neighbors' samples for the next step.
            self._carry = samples
            output = self._held()
        else:
            self._carry = {}
            if self._path is not None and inputs.gnss is not None:
                t_gnss, xy = inputs.gnss
                samples[REFERENCE_ID] = reference_sample(self._path, t_gnss, own.heading, xy)
            try:
                output = self._controller.step(own, samples)
            except (ValueError, ArithmeticError) as err:
                self.get_logger().error(f"step at t = {own.t:.3f} s failed, command held: {err}",
                                        throttle_duration_sec=5.0)
                output = self._held()
            else:
                self._core_rejected += output.rejected
                self._last_output = output
        cmd, status = self._cmd, self._status
        fill_control_input(cmd, inputs.stamp, output)
        self._cmd_pub.publish(cmd)
        self._answered = inputs.stamp
        fill_formation_status(status, inputs.stamp, output, self.rejected_messages)
        self._status_pub.publish(status)
        if status.mode != self._last_mode:
            self._mode_pub.publish(status)
            self._last_mode = status.mode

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


def id_probe(context: Context | None = None) -> Node:
    """The node that :func:`bootstrap_agent_id` reads the id with: ``controller``, in the namespace
    of any ``__ns`` remapping, with no services and no topics.

    Destroy it only once the agent's own node exists: the last node of a context takes the
    process's DDS participant with it, so a probe destroyed first made every agent start two
    participants, the first one discovered by the whole graph and dropped again.
    """
    return Node(NODE_NAME, context=context, start_parameter_services=False, enable_rosout=False)


def bootstrap_agent_id(argv: Sequence[str], probe: Node) -> int:
    """The agent id from the ``id`` parameter, read before the node whose namespace it fixes.

    The probe (:func:`id_probe`) reads ``-p id:=<n>``, ``/**`` and its own section; failing
    that, a params file with exactly one ``/agent_<n>/controller`` section gives its ``id``.

    :param argv: the process arguments (with ``--ros-args``).
    :param probe: the probe node.
    :raises AgentConfigError: no id, or an ambiguous one.
    """
    try:
        agent_id = probe.declare_parameter("id", _T.INTEGER).value
    except ParameterException:
        raise AgentConfigError("parameter id must be an integer") from None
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
    sigint_through_rclpy_only()
    rclpy.init(args=argv)
    probe = node = None
    try:
        probe = id_probe()
        with shutdown_errors_as_shutdown():  # a SIGINT while the node is being built
            node = AgentNode(bootstrap_agent_id(argv, probe))
        probe.destroy_node()
        probe = None
        executor = make_executor()
        executor.add_node(node)
        spin_until_done(executor, Future())  # until shutdown (SIGINT/SIGTERM)
    except AgentConfigError as err:
        print(f"hetform_agent: error: {err}", file=sys.stderr)
        return EXIT_BAD_PARAMETERS
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for created in (probe, node):
            if created is not None:
                created.destroy_node()
        rclpy.try_shutdown()
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
