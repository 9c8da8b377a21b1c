"""Topic names and QoS of the hetform graph (docs/design.md#graph), shared by every node.

QoS per topic, and why:
- lockstep: every sensor, link, command and status topic is written RELIABLE / KEEP_LAST(100) /
  TRANSIENT_LOCAL, so the recorder's reliable readers get every sample; depth 100 absorbs
  bursts when a process is briefly descheduled. Transient local because DDS matching is not
  symmetric: a reader can see a writer before that writer sees the reader, and a volatile
  writer then sends the first samples to nobody. With transient local a recorder that matched
  late still receives them; volatile readers such as rclpy's time source are unaffected.
  The control loop's own readers (agents' sensor and link subscriptions, the simulator's cmd
  ones) are BEST_EFFORT / VOLATILE by default (:func:`loop_reader_qos`, scenario key
  ``timing.lockstep_delivery``): a step is computed only when its inputs are complete, and the
  simulator re-sends an unanswered step, so the protocol repairs a lost sample and DDS need not
  acknowledge each one (docs/design.md#qos).
- realtime: sensor and link topics are BEST_EFFORT / KEEP_LAST(5) (sensor data: a late sample
  is worth less than the next one, and a lost one is covered by link_timeout); commands are
  RELIABLE / KEEP_LAST(5) (a command is small and worth delivering).
- `/sim/ground_truth`, `/agent_<i>/status`, `/agent_<i>/mode` and progress topics: RELIABLE / KEEP_LAST(100) /
  TRANSIENT_LOCAL in both modes (for recording: nothing lost).
- `/sim/markers`: RELIABLE / KEEP_LAST(1) / TRANSIENT_LOCAL, low rate (visualisation wants the
  newest, also when it joins late).
- `/sim/run_stats`: RELIABLE / KEEP_LAST(1) / TRANSIENT_LOCAL, once at the end of a run (the
  launcher and the recorder get it even if they match it late).
- `/clock`: RELIABLE / KEEP_LAST(100) / TRANSIENT_LOCAL, so a recorder has every tick; rclpy's
  time source subscribes BEST_EFFORT / VOLATILE, which matches and gets no history.
"""
from __future__ import annotations

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .common import LEADER_ID

NO_PUBLISHER_EVENTS = PublisherEventCallbacks(use_default_callbacks=False)
NO_SUBSCRIPTION_EVENTS = SubscriptionEventCallbacks(use_default_callbacks=False)
"""Per-step topics skip rclpy's default QoS-event handlers: each adds waitables that the executor
rebuilds into its wait set on every wake-up, about a third of a lockstep step's cost. Every
endpoint of a run uses the QoS of this module, so an incompatibility cannot arise."""


def agent_namespace(agent_id: int) -> str:
    """``/agent_<id>``: the namespace of agent ``id``'s node and topics."""
    return f"/agent_{int(agent_id)}"


def motion_topic(agent_id: int) -> str:
    """Agent ``id``'s own onboard motion sensing (BodyMotion)."""
    return f"{agent_namespace(agent_id)}/motion"


def relative_pose_topic(observer_id: int, target_id: int) -> str:
    """Observer's measurement of target's pose (RelativePose), one per directed edge target->observer."""
    return f"{agent_namespace(observer_id)}/neighbors/agent_{int(target_id)}/relative_pose"


def neighbor_motion_topic(observer_id: int, target_id: int) -> str:
    """Target's broadcast BodyMotion as the observer hears it."""
    return f"{agent_namespace(observer_id)}/neighbors/agent_{int(target_id)}/motion"


def cmd_topic(agent_id: int) -> str:
    """Agent ``id``'s command to its vehicle (ControlInput)."""
    return f"{agent_namespace(agent_id)}/cmd"


def status_topic(agent_id: int) -> str:
    """Agent ``id``'s own view of the formation (FormationStatus), every step."""
    return f"{agent_namespace(agent_id)}/status"


def mode_topic(agent_id: int) -> str:
    """Agent ``id``'s mode changes: the FormationStatus of each step whose mode differs from the
    step before (its first step included). A supervisor (the launcher's fault timeline) follows
    the modes without taking every status."""
    return f"{agent_namespace(agent_id)}/mode"


GNSS_TOPIC = f"{agent_namespace(LEADER_ID)}/gnss"
GROUND_TRUTH_TOPIC = "/sim/ground_truth"
MARKERS_TOPIC = "/sim/markers"
RUN_STATS_TOPIC = "/sim/run_stats"
CLOCK_TOPIC = "/clock"
AGENT_EVENTS_TOPIC = "/sim/agent_events"
"""AgentEvent: deaths, rejoins and actuator-watchdog changes as the simulator saw them (recorded)."""
NODE_EXITS_TOPIC = "/hetform/launcher/node_exits"
"""AgentEvent EXITED: the launcher saw an agent's process end (the simulator reacts at once)."""


def progress_topic(participant: str) -> str:
    """Where an extra lockstep participant (e.g. the recorder) reports the newest stamp it holds."""
    return f"/hetform/{participant}/progress"


def _profile(reliable: bool, depth: int) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if reliable else DurabilityPolicy.VOLATILE)


def sensor_qos(mode: str) -> QoSProfile:
    """QoS of own motion, relative pose, neighbor motion and GNSS."""
    return _profile(True, 100) if mode == "lockstep" else _profile(False, 5)


def command_qos(mode: str) -> QoSProfile:
    """QoS of ``cmd``."""
    return _profile(True, 100) if mode == "lockstep" else _profile(True, 5)  # realtime: a late joiner gets 5


def loop_reader_qos(writer_qos: QoSProfile, mode: str, delivery: str) -> QoSProfile:
    """QoS of a control-loop reader: an agent's sensor and link subscriptions, the simulator's cmd ones.

    In lockstep with ``delivery`` ``best_effort`` the reader is BEST_EFFORT / VOLATILE at the
    writer's depth: it sends no acknowledgements, so a sample costs one wake-up fewer at each
    end, and a lost one is repaired by the lockstep re-send (docs/design.md#qos). The writers
    stay RELIABLE / TRANSIENT_LOCAL, so the recorder's reliable readers still get every sample.
    Otherwise (``reliable``, or realtime) the reader asks for what the writer offers.
    """
    if mode == "lockstep" and delivery == "best_effort":
        return _profile(False, writer_qos.depth)
    return writer_qos


def record_qos() -> QoSProfile:
    """QoS of status, ground truth and progress topics: nothing lost for the recording."""
    return _profile(True, 100)


def markers_qos() -> QoSProfile:
    """QoS of ``/sim/markers``."""
    return _profile(True, 1)


def run_stats_qos() -> QoSProfile:
    """QoS of ``/sim/run_stats``."""
    return _profile(True, 1)


def clock_qos() -> QoSProfile:
    """QoS of ``/clock``."""
    return _profile(True, 100)
