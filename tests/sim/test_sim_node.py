"""The simulator node in-process with scripted stand-in agents: lockstep, faults, guards, divergence."""
from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Callable

import pytest
from rclpy.node import Node
from standin import (StandinAgent, StandinRecorder, nan_at, overrides, stamp_seconds, truth_key,
                     vehicle_parameters)
from visualization_msgs.msg import MarkerArray

from hetform_agent import topics
from hetform_agent.common import EXIT_DIVERGED, EXIT_DOMAIN_SHARED, EXIT_FAILED, EXIT_OK
from hetform_bringup.testing import BackgroundExecutor, isolated_context, wait_for
from hetform_sim.node import _SHARED_LINGER_S, Phase, SimulatorNode

pytestmark = pytest.mark.slow

PAPER = ["0.25*sin(t) + 0.5*sin(20*t)", "0", "0.4*sin(t) + 0.5*sin(10*t)"]
ROBOT = ("tau_L", "tau_R")
VESSEL = ("F", "T")


def chain(duration_s: float = 1.0, **extra: object) -> dict[str, object]:
    """Vehicle leader 0 (vessel, Eq. 29) -> robot 1 (Eq. 31) -> vessel 2 (Eq. 30), paper disturbances."""
    params: dict[str, object] = {"agent_ids": [0, 1, 2], "duration_s": duration_s, "agent_timeout_s": 5.0}
    for i, set_name in enumerate(("eq29", "eq31", "eq30")):
        params.update(vehicle_parameters(i, set_name))
        params[f"agent_{i}.initial_pose"] = [2.0 * i, -1.0 * i, 0.1 * i]
        params[f"agent_{i}.disturbance"] = PAPER
    params.update({"edges.source": [0, 1], "edges.target": [1, 2], "edges.weight": [1.0, 1.0],
                   "edges.offset_x": ["-2", "-2*cos(0.5*t)"], "edges.offset_y": ["1", "sin(0.5*t)"]})
    params.update(extra)
    return params


def leader_command(t: float) -> tuple[float, float]:
    return (1.0 + 0.5 * math.sin(t), 0.02 * math.cos(3.0 * t))


def robot_command(t: float) -> tuple[float, float]:
    return (0.01 + 0.001 * t, 0.012)


def chain_agents(context, commands: dict[int, object] | None = None, mode: str = "lockstep",
                 **options) -> dict[int, StandinAgent]:
    """Stand-ins for the chain; ``options["agent_<i>"]`` are extra StandinAgent keyword arguments."""
    commands = {0: leader_command, 1: (0.01, 0.012), 2: (0.8, 0.0), **(commands or {})}
    names = {0: VESSEL, 1: ROBOT, 2: VESSEL}
    neighbors = {0: [], 1: [0], 2: [1]}
    return {i: StandinAgent(context, i, neighbors[i], commands[i], names[i], mode=mode, record=True,
                            **options.get(f"agent_{i}", {})) for i in range(3)}


@dataclass
class Run:
    """What one simulator run left behind."""

    sim: SimulatorNode
    agents: dict[int, StandinAgent]
    recorder: StandinRecorder | None
    wall_s: float

    @property
    def truths(self) -> list:
        return self.recorder.truths


def run(params: dict[str, object], make_agents: Callable = chain_agents, recorder: bool = True,
        timeout_s: float = 30.0, extra_nodes: Callable | None = None) -> Run:
    """One run in a fresh context and domain, until the simulator reports completion."""
    if recorder:
        params = {**params, "participants": ["recorder"]}
    with isolated_context() as context:
        executor = BackgroundExecutor(context)
        try:
            sim = SimulatorNode(context=context, parameter_overrides=overrides(params))
            agents = make_agents(context)
            keeper = StandinRecorder(context) if recorder else None
            extra = extra_nodes(context) if extra_nodes else []
            start = time.monotonic()
            for node in [sim, *agents.values(), *([keeper] if keeper else []), *extra]:
                executor.add_node(node)
            assert wait_for(sim.done.done, timeout_s), f"simulator not done (phase {sim.phase}, step {sim.steps})"
            return Run(sim, agents, keeper, time.monotonic() - start)
        finally:
            executor.shutdown()


def unique_by_stamp(messages) -> dict[float, object]:
    """Messages keyed by stamp (a re-sent step repeats its messages)."""
    return {round(stamp_seconds(m.header.stamp), 9): m for m in messages}


def test_lockstep_runs_are_bit_identical():
    params = chain(1.0, **{"faults.kind": ["loss"], "faults.source": [0], "faults.target": [1],
                           "faults.start_s": [0.0], "faults.end_s": [-1.0], "faults.value": [0.3], "seed": 11})
    first, second = run(params), run(params)
    for result in (first, second):
        assert result.sim.outcome.exit_code == EXIT_OK
    keys = [truth_key(m) for m in first.truths]
    assert keys == [truth_key(m) for m in second.truths]
    # Every sample 0 .. 1.00 s exactly once, in order, and the vehicles really moved.
    assert [round(stamp_seconds(m.header.stamp), 9) for m in first.truths] == [k / 100 for k in range(101)]
    assert first.truths[-1].vehicles[0].x > first.truths[0].vehicles[0].x + 0.05
    poses = [[(m.header.stamp.sec, m.header.stamp.nanosec, m.dx, m.dy) for m in r.agents[1].links[("relative_pose", 0)]]
             for r in (first, second)]
    assert sorted(set(poses[0])) == sorted(set(poses[1])) and 0 < len(set(poses[0])) < 101


def test_ground_truth_matches_the_commands_and_frames():
    result = run(chain(0.2))
    truths = result.truths
    assert [v.id for v in truths[0].vehicles] == [0, 1, 2]
    assert [v.vehicle_type for v in truths[0].vehicles] == ["vessel_diagonal", "diff_drive", "vessel_diagonal"]
    assert truths[0].header.frame_id == "world"
    # The ground truth at t_k shows the inputs applied over [t_{k-1}, t_k]: the answer to t_{k-1}.
    for msg in truths[1:]:
        t_prev = stamp_seconds(msg.header.stamp) - 0.01
        assert tuple(msg.vehicles[0].actuators) == pytest.approx(leader_command(t_prev), abs=1e-12)
        assert tuple(msg.vehicles[1].actuators) == (0.01, 0.012)
    # Follower 2's true error is Eq. (5) with its one neighbor 1 and offset (-2 cos 0.5t, sin 0.5t).
    last = truths[-1]
    t = stamp_seconds(last.header.stamp)
    one, two = last.vehicles[1], last.vehicles[2]
    assert two.formation_error[0] == pytest.approx(two.x - (one.x - 2.0 * math.cos(0.5 * t)), abs=1e-12)
    assert two.formation_error[1] == pytest.approx(two.y - (one.y + math.sin(0.5 * t)), abs=1e-12)
    assert tuple(last.vehicles[0].formation_error) == (0.0, 0.0, 0.0)
    motion = result.agents[2].motions[-1]
    assert motion.header.frame_id == "agent_2/base_link" and motion.id == 2 and list(motion.links_up) == [1]
    # The vehicle leader's GNSS is its true position, in the world frame.
    fixes = unique_by_stamp(result.agents[0].gnss)
    assert len(fixes) == 20
    for msg in truths[:-1]:
        fix = fixes[round(stamp_seconds(msg.header.stamp), 9)]
        assert fix.header.frame_id == "world" and (fix.point.x, fix.point.y) == (msg.vehicles[0].x, msg.vehicles[0].y)


def test_dead_agent_does_not_hang_the_simulator():
    # Agent 2 never answers: it is waited for as long as a start may take (startup_timeout_s), then given up.
    result = run(chain(0.5, agent_timeout_s=0.5, startup_timeout_s=3.0),
                 lambda c: chain_agents(c, agent_2={"answer": False}))
    assert result.sim.outcome.exit_code == EXIT_OK
    assert result.sim.unresponsive == {2} and result.sim.deaths[0][1:] == (2, "no answer for 3 s")
    assert result.sim.steps == 50
    # Agent 2 never commanded anything: its plant held the initial zero input throughout.
    assert all(tuple(m.vehicles[2].actuators) == (0.0, 0.0) for m in result.truths)
    assert result.agents[0].answered == 50


def test_agent_leaving_the_graph_is_given_up_without_waiting_for_the_timeout():
    result = run(chain(1.0, agent_timeout_s=60.0), lambda c: chain_agents(c, agent_1={"stop_at": 0.3}))
    assert result.sim.outcome.exit_code == EXIT_OK
    assert result.sim.unresponsive == {1}
    assert result.wall_s < 30.0
    # Its last command (answering 0.29) is held for command_timeout_s (5 periods by default), then
    # the actuator watchdog zeroes it: applied from 0.35 on, i.e. in the ground truth from 0.36.
    applied = {round(stamp_seconds(m.header.stamp), 9): tuple(m.vehicles[1].actuators) for m in result.truths}
    assert [applied[k / 100] for k in range(31, 36)] == [(0.01, 0.012)] * 5
    assert all(applied[k / 100] == (0.0, 0.0) for k in range(36, 101))
    # Its radio died with it: agent 2 hears nothing of agent 1 after the step it died in.
    assert max(unique_by_stamp(result.agents[2].links[("relative_pose", 1)])) == 0.3
    assert max(unique_by_stamp(result.agents[2].links[("motion", 1)])) == 0.3
    assert [(round(t, 9), i) for t, i, _ in result.sim.deaths] == [(0.3, 1)]


def test_an_agent_that_recovers_is_waited_for_again():
    commands = {1: robot_command}
    # The actuator watchdog is out of the way here (its own tests are in test_world.py).
    result = run(chain(0.5, agent_timeout_s=1.0, command_timeout_s=1.0),
                 lambda c: chain_agents(c, commands, agent_1={"silent": (0.1, 0.2)}))
    assert result.sim.outcome.exit_code == EXIT_OK and result.sim.unresponsive == {1}
    applied = {round(stamp_seconds(m.header.stamp), 9): tuple(m.vehicles[1].actuators) for m in result.truths}
    # Silent at 0.10 .. 0.19: the 0.09 answer is held. Its 0.20 answer revives it, but may come
    # after the others completed that step (nobody waited for it then); from 0.21 on it is waited for.
    held = pytest.approx(robot_command(0.09))
    assert all(applied[k / 100] == held for k in range(11, 21))
    assert applied[0.21] == held or applied[0.21] == pytest.approx(robot_command(0.20))
    assert all(applied[k / 100] == pytest.approx(robot_command((k - 1) / 100)) for k in range(22, 51))
    assert result.agents[1].answered == 40


def test_a_lost_step_message_is_re_sent_and_answered():
    result = run(chain(0.2, resend_s=0.2), lambda c: chain_agents(c, agent_2={"drop_first": 1}))
    assert result.sim.outcome.exit_code == EXIT_OK
    # Step 0 is re-sent every 50 ms (docs/design.md#qos): a slow first write re-sends it to the others too.
    assert result.sim.resends >= 1 and result.sim.unresponsive == set()
    assert result.agents[2].answered == 20


def test_re_sends_of_step_0_and_of_a_later_step_are_logged_and_the_run_completes():
    """Step 0's re-send is logged at info, a later one as a warning: rclpy refuses a throttled
    call site whose severity changes, which once ended the simulator at its first later re-send."""
    result = run(chain(0.3, agent_timeout_s=0.2), lambda c: chain_agents(c, agent_2={
        "drop_first": 1, "silent": (0.1, 0.11)}))
    assert result.sim.outcome.exit_code == EXIT_OK
    assert result.sim.resends >= 2 and result.sim.unresponsive == {2}  # given up at 0.10, revived at 0.11
    assert result.agents[2].answered == 29


def test_broken_edge_delivers_nothing_after_the_break_and_nothing_else_changes():
    fault = {"faults.kind": ["break"], "faults.source": [1], "faults.target": [2], "faults.start_s": [0.5],
             "faults.end_s": [-1.0], "faults.value": [0.0]}
    broken, intact = run(chain(1.0, **fault)), run(chain(1.0))
    agent2 = broken.agents[2]
    for kind in ("relative_pose", "motion"):
        stamps = sorted(unique_by_stamp(agent2.links[(kind, 1)]))
        assert stamps == [k / 100 for k in range(50)], kind
    for motion in unique_by_stamp(agent2.motions).values():
        assert list(motion.links_up) == ([1] if stamp_seconds(motion.header.stamp) < 0.5 - 1e-9 else [])
    # The other edge, the other agents and the world are untouched by the fault.
    assert [truth_key(m) for m in broken.truths] == [truth_key(m) for m in intact.truths]
    for kind in ("relative_pose", "motion"):
        assert unique_by_stamp(broken.agents[1].links[(kind, 0)]) == unique_by_stamp(intact.agents[1].links[(kind, 0)])
    assert unique_by_stamp(broken.agents[1].motions) == unique_by_stamp(intact.agents[1].motions)


def test_packet_loss_rate_is_close_to_the_configured_one():
    fault = {"faults.kind": ["loss"], "faults.source": [0], "faults.target": [1], "faults.start_s": [0.0],
             "faults.end_s": [-1.0], "faults.value": [0.3], "seed": 5}
    result = run(chain(2.0, **fault))
    agent1 = result.agents[1]
    poses = unique_by_stamp(agent1.links[("relative_pose", 0)])
    motions = unique_by_stamp(agent1.links[("motion", 0)])
    assert sorted(poses) == sorted(motions)
    lost = 1.0 - len(poses) / 200
    assert abs(lost - 0.3) < 0.1, lost
    for t, motion in unique_by_stamp(agent1.motions).items():
        assert list(motion.links_up) == ([0] if t in poses else [])
    assert len(unique_by_stamp(result.agents[2].links[("relative_pose", 1)])) == 200


def test_delayed_edge_delivers_old_samples_announced_with_their_stamps():
    fault = {"faults.kind": ["delay"], "faults.source": [0], "faults.target": [1], "faults.start_s": [0.0],
             "faults.end_s": [-1.0], "faults.value": [0.05]}
    agent1 = run(chain(0.3, **fault)).agents[1]
    stamps = sorted(unique_by_stamp(agent1.links[("relative_pose", 0)]))
    assert stamps == [k / 100 for k in range(25)]
    for t, m in unique_by_stamp(agent1.motions).items():
        # Step k announces the sample of step k - 5 with its stamp (nothing before there is one).
        announced = [round(stamp_seconds(s), 9) for s in m.links_stamps]
        assert (list(m.links_up), announced) == (([0], [round(t - 0.05, 9)]) if t >= 0.05 - 1e-9 else ([], []))


def test_non_finite_and_out_of_limit_commands_never_reach_a_plant():
    params = chain(0.5, **{"agent_2.limits.actuator_min": [-1.0, -1.0], "agent_2.limits.actuator_max": [0.5, 0.5]})
    result = run(params, lambda c: chain_agents(c, {1: nan_at(0.3, robot_command)}))
    assert result.sim.outcome.exit_code == EXIT_OK
    assert result.sim.rejected == {0: 0, 1: 1, 2: 50}
    for msg in result.truths:
        assert all(math.isfinite(a) for v in msg.vehicles for a in v.actuators)
        assert tuple(msg.vehicles[2].actuators) == (0.0, 0.0)
        t = stamp_seconds(msg.header.stamp)
        # Applied over [t - 0.01, t]: the answer to t - 0.01, but the NaN at 0.30 left the 0.29 one in force.
        answered = 0.29 if abs(t - 0.31) < 1e-9 else t - 0.01
        expected = pytest.approx(robot_command(answered), abs=1e-12) if t > 0 else (0.0, 0.0)
        assert tuple(msg.vehicles[1].actuators) == expected


def test_divergence_ends_the_run_after_its_last_ground_truth():
    result = run(chain(2.0, max_speed_mps=0.2), lambda c: chain_agents(c, {0: (20.0, 0.0)}))
    outcome = result.sim.outcome
    assert outcome.exit_code == EXIT_DIVERGED
    match = re.fullmatch(r"diverged: agent 0 at t = (\d+\.\d{3}) s", outcome.message)
    assert match, outcome.message
    last = result.truths[-1]
    assert stamp_seconds(last.header.stamp) == pytest.approx(float(match.group(1)), abs=5e-4)
    assert math.hypot(last.vehicles[0].v_x, last.vehicles[0].v_y) > 0.2
    assert result.sim.phase is Phase.DONE and result.sim.steps < 200


def virtual_leader(duration_s: float = 0.5) -> dict[str, object]:
    params: dict[str, object] = {"agent_ids": [0, 1], "duration_s": duration_s, "leader.type": "virtual",
                                 "agent_0.vehicle.kind": "virtual", "path.type": "expression",
                                 "path.x": "t", "path.y": "sin(t)"}
    params.update(vehicle_parameters(1, "eq31"))
    params.update({"agent_1.initial_pose": [-1.0, -1.0, 0.0], "edges.source": [0], "edges.target": [1],
                   "edges.weight": [1.0], "edges.offset_x": ["-1"], "edges.offset_y": ["-1"]})
    return params


def test_virtual_leader_moves_along_its_path_and_broadcasts_its_motion():
    result = run(virtual_leader(), lambda c: {1: StandinAgent(c, 1, [0], (0.01, 0.01), ROBOT, record=True)})
    assert result.sim.outcome.exit_code == EXIT_OK
    for msg in result.truths:
        t = stamp_seconds(msg.header.stamp)
        leader = msg.vehicles[0]
        assert (leader.id, leader.vehicle_type, tuple(leader.actuators)) == (0, "virtual", ())
        assert (leader.x, leader.y) == pytest.approx((t, math.sin(t)), abs=1e-12)
        assert leader.theta == pytest.approx(math.atan2(math.cos(t), 1.0), abs=1e-12)
    for motion in unique_by_stamp(result.agents[1].links[("motion", 0)]).values():
        t = stamp_seconds(motion.header.stamp)
        assert motion.id == 0 and motion.v_x == pytest.approx(math.hypot(1.0, math.cos(t)), abs=1e-9)


def _graph(context, params):
    sim = SimulatorNode(context=context, parameter_overrides=overrides(params))
    try:
        published = {name for name, _ in sim.get_publisher_names_and_types_by_node("simulator", "/sim")}
        subscribed = {name for name, _ in sim.get_subscriber_names_and_types_by_node("simulator", "/sim")}
    finally:
        sim.destroy_node()
    return ({name for name in published if not name.startswith(("/rosout", "/parameter_events"))},
            {name for name in subscribed if not name.startswith("/parameter_events")})


def test_publishes_exactly_the_topics_of_the_graph(ros_context):
    # Liveness: the simulator reports deaths and watchdog changes and hears the launcher's process exits.
    common = {topics.CLOCK_TOPIC, topics.GROUND_TRUTH_TOPIC, topics.MARKERS_TOPIC, topics.AGENT_EVENTS_TOPIC,
              topics.RUN_STATS_TOPIC}
    published, subscribed = _graph(ros_context, virtual_leader())
    assert published == common | {topics.motion_topic(1), topics.relative_pose_topic(1, 0),
                                  topics.neighbor_motion_topic(1, 0)}
    assert subscribed == {topics.cmd_topic(1), topics.NODE_EXITS_TOPIC}
    published, subscribed = _graph(ros_context, {**chain(), "participants": ["recorder"], "markers_rate_hz": 0.0})
    assert published == {topics.CLOCK_TOPIC, topics.GROUND_TRUTH_TOPIC, topics.GNSS_TOPIC, topics.AGENT_EVENTS_TOPIC,
                         topics.RUN_STATS_TOPIC} | {topics.motion_topic(i) for i in range(3)} | {
        f(i, j) for j, i in ((0, 1), (1, 2)) for f in (topics.relative_pose_topic, topics.neighbor_motion_topic)}
    assert subscribed == {topics.cmd_topic(i) for i in range(3)} | {topics.progress_topic("recorder"),
                                                                     topics.NODE_EXITS_TOPIC}


def test_markers_at_their_rate_by_kind():
    received: list[MarkerArray] = []

    def viewer(context):
        node = Node("viewer", context=context)
        node.create_subscription(MarkerArray, topics.MARKERS_TOPIC, received.append, topics.markers_qos())
        return [node]

    result = run(chain(0.5, markers_rate_hz=20.0), extra_nodes=viewer)
    assert result.sim.outcome.exit_code == EXIT_OK
    assert wait_for(lambda: len(received) >= 1, 5.0)
    last = received[-1]
    by_ns = {}
    for marker in last.markers:
        by_ns.setdefault(marker.ns, []).append(marker)
    assert [m.id for m in by_ns["vehicles"]] == [0, 1, 2]
    assert [m.id for m in by_ns["desired"]] == [1, 2]
    assert len(by_ns["links"][0].points) == 4
    assert all(m.header.frame_id == "world" for m in last.markers)
    # Every 5 steps of 0.01 s, the final sample excepted: t = 0.00, 0.05, ..., 0.45.
    assert stamp_seconds(last.markers[0].header.stamp) <= 0.45 + 1e-9


def test_participant_window_holds_the_simulator_back_until_it_gives_up():
    params = {**chain(1.0, agent_timeout_s=3.0), "participants": ["recorder"], "participant_window": 20}
    stalled: list[StandinRecorder] = []
    seen: list[int] = []

    def slow_recorder(context):
        stalled.append(StandinRecorder(context, stall_after=0.1))
        return stalled

    with isolated_context() as context:
        executor = BackgroundExecutor(context)
        try:
            sim = SimulatorNode(context=context, parameter_overrides=overrides(params))
            for node in [sim, *chain_agents(context).values(), *slow_recorder(context)]:
                executor.add_node(node)
            assert wait_for(lambda: sim.steps >= 30, 10.0)
            seen.append(sim.steps)
            assert wait_for(sim.done.done, 30.0)
            wait_for(lambda: len(stalled[0].truths) >= 101, 5.0)  # the final one may still be on its way
        finally:
            executor.shutdown()
    # Progress stops at step 10, so the simulator waits at step 30 until the participant times out.
    assert seen == [30]
    assert sim.outcome.exit_code == EXIT_OK and sim.steps == 100
    assert len(stalled[0].truths) == 101


def test_realtime_mode_steps_on_the_wall_clock():
    result = run(chain(0.4, mode="realtime", control_rate_hz=50.0), lambda c: chain_agents(c, mode="realtime"),
                 recorder=False)
    assert result.sim.outcome.exit_code == EXIT_OK and result.sim.steps == 20
    assert result.wall_s >= 0.35
    motions = result.agents[2].motions
    assert motions and all(list(m.links_up) == [] for m in motions)
    timing = result.sim.outcome.timing
    assert timing is result.sim.timing and timing.mode == "realtime" and timing.steps == 20
    assert timing.control_period_s == 0.02 and timing.overrun_tolerance_s == 0.01
    # Every step's command is accounted for exactly once, per agent.
    assert [(a.id, a.on_time + a.late + a.missing) for a in timing.agents] == [(0, 20), (1, 20), (2, 20)]
    assert all(a.on_time > 0 and a.latency_p50_s > 0 for a in timing.agents)


def test_lockstep_timing_has_every_command_on_time():
    result = run(chain(0.2), recorder=False)
    timing = result.sim.outcome.timing
    assert (timing.mode, timing.steps, timing.overruns, timing.max_lag_s, timing.kept_up) == (
        "lockstep", 20, 0, 0.0, True)
    assert [(a.id, a.on_time, a.late, a.missing) for a in timing.agents] == [
        (0, 20, 0, 0), (1, 20, 0, 0), (2, 20, 0, 0)]


def test_realtime_an_agent_without_fresh_commands_is_silenced_and_rejoins():
    # Agent 1 does not answer 0.4 <= t < 1.0: its command ages past command_timeout_s (5 periods, 0.1 s).
    # The silence is longer than a stall of the whole test process on a loaded machine (318 ms seen
    # in CI, with 0.4 s of silence): the simulator's liveness timer must tick while it lasts.
    result = run(chain(1.8, mode="realtime", control_rate_hz=50.0),
                 lambda c: chain_agents(c, mode="realtime", agent_1={"silent": (0.4, 1.0)}))
    assert result.sim.outcome.exit_code == EXIT_OK
    deaths = [(t, why) for t, i, why in result.sim.deaths if i == 1]
    # On a loaded machine a realtime agent's commands can also go stale before its silence (a death
    # and rejoin of their own); the death the silence causes is the last one before 1.1 s.
    before = [(t, why) for t, why in deaths if t < 1.1]
    assert before and before[-1][1] == "no command for 0.1 s" and 0.5 <= before[-1][0] < 1.1, deaths
    died_at = before[-1][0]
    heard = sorted(unique_by_stamp(result.agents[2].links[("relative_pose", 1)]))
    # Silenced from its death until its commands are fresh again, then relayed again.
    assert not [t for t in heard if died_at + 0.05 < t < 1.0]
    assert [t for t in heard if t > 1.1]
    applied = {round(stamp_seconds(m.header.stamp), 9): tuple(m.vehicles[1].actuators) for m in result.truths}
    assert (0.0, 0.0) in [applied[t] for t in applied if 0.55 < t < 1.0]  # the watchdog zeroed it meanwhile


class Stall(Node):
    """Blocks the test's one executor thread (simulator and agents alike) for ``for_s`` once, when
    /clock reaches ``at_s``: a stall of the whole machine."""

    def __init__(self, context, at_s: float, for_s: float) -> None:
        super().__init__("stall", context=context)
        self.at_s, self.for_s, self.done = at_s, for_s, False
        from rosgraph_msgs.msg import Clock
        self.create_subscription(Clock, "/clock", self._on_clock, 10)

    def _on_clock(self, msg) -> None:
        if not self.done and stamp_seconds(msg.clock) >= self.at_s:
            self.done = True
            time.sleep(self.for_s)


def test_realtime_a_stalled_simulator_catches_up_without_taking_any_vehicle_to_the_watchdog():
    """A 0.3 s stall (15 periods at 50 Hz, three times command_timeout_s): the simulator integrates
    the missed steps with the held commands and sends their samples to nobody; no agent could answer
    them, so they do not age its command, and they are unsent, not missing."""
    stall = []
    result = run(chain(1.5, mode="realtime", control_rate_hz=50.0), lambda c: chain_agents(c, mode="realtime"),
                 extra_nodes=lambda c: stall.append(Stall(c, 0.5, 0.3)) or stall)
    assert result.sim.outcome.exit_code == EXIT_OK and stall[0].done
    timing = result.sim.timing
    assert timing.unsent >= 10, timing
    assert result.sim.deaths == []
    zeroed = [(stamp_seconds(m.header.stamp), v.id) for m in result.truths if stamp_seconds(m.header.stamp) >= 0.2
              for v in m.vehicles if tuple(v.actuators) == (0.0, 0.0)]
    assert zeroed == [], "the watchdog zeroed a vehicle"
    for agent in timing.agents:
        assert agent.on_time + agent.late + agent.missing == timing.steps - timing.unsent
        assert agent.missing <= 3, timing


@pytest.mark.parametrize("during_the_run", [False, True])
def test_a_second_simulator_on_the_domain_ends_both_runs_with_one_line(during_the_run):
    """Two runs on one ROS domain mix their topics (each one's agents would take the other's
    samples): each simulator ends its run once it sees the other, before its start or during it."""
    params = {**chain(10.0), "participants": ["recorder"]}
    with isolated_context() as context:
        domain_id = context.get_domain_id()
        executor = BackgroundExecutor(context)
        try:
            sim = SimulatorNode(context=context, parameter_overrides=overrides(params))
            for node in [sim, *chain_agents(context).values(), StandinRecorder(context)]:
                executor.add_node(node)
            if during_the_run:
                assert wait_for(lambda: sim.steps >= 50, 30), sim.phase
            other = SimulatorNode(context=context, parameter_overrides=overrides(params))
            met = time.monotonic()
            executor.add_node(other)
            assert wait_for(lambda: sim.done.done() and other.done.done(), 10), (sim.phase, other.phase)
            # Each stays in the graph for a while after it found the other, so that a simulator
            # that discovers it later still finds it (a second run on another host or process).
            assert time.monotonic() - met >= _SHARED_LINGER_S
        finally:
            executor.shutdown()
    for node in (sim, other):
        assert node.outcome.exit_code == EXIT_DOMAIN_SHARED
        assert node.outcome.message == (f"another /sim/simulator is on ROS domain {domain_id}: two"
                                        f" runs on one domain mix their topics, give each its own (--domain)")
    assert other.steps == 0
    if during_the_run:
        assert 50 <= sim.steps < 1000 and sim.timing is not None and sim.timing.steps == sim.steps
    else:
        assert sim.steps == 0


def test_startup_timeout_names_the_missing_agents():
    result = run(chain(0.5, startup_timeout_s=0.5),
                 lambda c: {i: StandinAgent(c, i, n) for i, n in ((0, []), (1, [0]))}, recorder=False)
    assert result.sim.outcome.exit_code == EXIT_FAILED
    assert result.sim.outcome.message.startswith("startup timeout after 0.5 s: still waiting for agent 2 (")
    assert result.sim.steps == 0


def _env(domain_id: int) -> dict[str, str]:
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    path = os.pathsep.join(os.path.join(root, p) for p in ("hetform_agent", "hetform_sim", "hetform_bringup"))
    return dict(os.environ, ROS_DOMAIN_ID=str(domain_id), PYTHONPATH=path)


def test_main_exits_2_with_one_line_on_bad_parameters(domain_id):
    proc = subprocess.run([sys.executable, "-m", "hetform_sim.node", "--ros-args", "-p", "duration_s:=1.0"],
                          env=_env(domain_id), capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip() == "hetform_sim: parameter agent_ids is required"


def params_file(path, params: dict[str, object]):
    """A --params-file for node /sim/simulator (flat dotted names, JSON-like values)."""
    lines = ["/sim/simulator:", "  ros__parameters:"]
    lines += [f"    {name}: {value!r}".replace("'", '"') for name, value in params.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_main_runs_the_simulator_as_its_own_process(tmp_path, ros_context, executor, domain_id):
    params = params_file(tmp_path / "sim.yaml", virtual_leader(0.3))
    executor.add_node(StandinAgent(ros_context, 1, [0], (0.01, 0.01), ROBOT))
    proc = subprocess.run([sys.executable, "-m", "hetform_sim.node", "--ros-args", "--params-file", str(params)],
                          env=_env(domain_id), capture_output=True, text=True, timeout=90)
    assert proc.returncode == 0, proc.stderr
    assert "run completed: 30 steps to t = 0.300 s" in proc.stderr + proc.stdout


def test_main_exits_cleanly_on_sigint(tmp_path, domain_id):
    params = params_file(tmp_path / "sim.yaml", virtual_leader(0.3))
    proc = subprocess.Popen([sys.executable, "-m", "hetform_sim.node", "--ros-args", "--params-file", str(params)],
                            env=_env(domain_id), stderr=subprocess.PIPE, text=True)
    try:
        for line in proc.stderr:  # nobody answers: it waits at the start gate and says so
            if "waiting for agent 1" in line:
                break
        proc.send_signal(signal.SIGINT)
        code = proc.wait(30)
        err = proc.stderr.read()
        assert code == 130, err  # once 1 in CI, its stderr not kept
        assert err.strip().splitlines()[-1] == "interrupted"
    finally:
        proc.kill()
        proc.wait(10)
