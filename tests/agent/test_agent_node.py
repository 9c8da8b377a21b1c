"""The agent node in-process against a scripted sensor publisher (docs/design.md sections 1-3).

Agent 6 of Example 1 (vessel, neighbors 1 and 5) sits at rest with its neighbors at rest, so
every expected number follows by hand from Eq. (5): with heading 0 the formation error is
e = -sum_j w_j (rel_j + d_6j), the weights renormalised over the neighbors in use.
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time

import pytest
import yaml
from rclpy.node import Node

from hetform_agent.conversions import stamp_ns
from hetform_agent.agent_parameters import AgentConfigError, build_setup
from hetform_agent.inbox import LatestInbox, LockstepInbox
from hetform_agent.motion import Motion
from hetform_agent.node import AgentNode, id_probe
from hetform_agent.vehicles import PARAMETER_SETS
from hetform_bringup.testing import wait_for
from hetform_msgs.msg import FormationStatus
from sensor_script import AT_REST, SensorScript, finite, neighbor, ns

NOMINAL, DEGRADED, HOLD = FormationStatus.NOMINAL, FormationStatus.DEGRADED, FormationStatus.HOLD
EQ29 = PARAMETER_SETS["eq29"][1]
# rel_j + d_6j: neighbor 1 -> (0, 0.5), neighbor 5 -> (0, 0.2); raw weights 2 : 3 = 0.4 : 0.6.
LINK_1 = neighbor(1, -1.0, 0.5)
LINK_5 = neighbor(5, -2.0, 1.2)
BOTH = (LINK_1, LINK_5)


def follower_parameters(**changes) -> dict:
    params = {f"vehicle.{k}": v for k, v in EQ29.items()}
    params.update({"vehicle.kind": "vessel_diagonal", "neighbors": [1, 5], "weights": [2.0, 3.0],
                   "offsets_x": ["1", "2"], "offsets_y": ["0", "-1"], "link_timeout_s": 0.03})
    params.update(changes)
    return {k: v for k, v in params.items() if v is not None}


def leader_parameters(**changes) -> dict:
    params = {f"vehicle.{k}": v for k, v in EQ29.items()}
    params.update({"role": "leader", "vehicle.kind": "vessel_diagonal", "path.type": "expression",
                   "path.x": "t", "path.y": "0"})
    params.update(changes)
    return {k: v for k, v in params.items() if v is not None}


def start(ros_context, executor, agent_id=6, neighbors=(1, 5), gnss=False, **changes):
    params = leader_parameters(**changes) if agent_id == 0 else follower_parameters(**changes)
    node = AgentNode(agent_id, parameter_overrides=params, context=ros_context)
    script = SensorScript(ros_context, agent_id, neighbors, params.get("mode", "lockstep"), gnss)
    executor.add_node(node)
    executor.add_node(script.node)
    assert script.wait_ready(), "agent topics not matched"
    return node, script


def approx(values, expected, tol=1e-9):
    return list(values) == pytest.approx(list(expected), abs=tol)


def test_subscriptions_are_exactly_the_allowed_set(ros_context, executor):
    observer = Node("observer", context=ros_context)
    executor.add_node(observer)
    links = {f"/agent_6/neighbors/agent_{j}/{kind}" for j in (1, 5) for kind in ("relative_pose", "motion")}
    for agent_id, params, required in (
            (6, follower_parameters(), {"/agent_6/motion", *links}),
            (0, leader_parameters(), {"/agent_0/motion", "/agent_0/gnss"})):
        executor.add_node(AgentNode(agent_id, parameter_overrides=params, context=ros_context))

        def names():
            return {n for n, _ in observer.get_subscriber_names_and_types_by_node("controller", f"/agent_{agent_id}")}

        assert wait_for(lambda: required <= names(), 10), names()
        assert names() - required <= {"/parameter_events"}, f"agent {agent_id} subscribes to {names() - required}"


def test_use_sim_time_is_off_by_default_and_can_be_set(ros_context, executor):
    """The agent keeps time by its input stamps, so it has no /clock subscription unless asked."""
    observer = Node("observer", context=ros_context)
    executor.add_node(observer)
    node = AgentNode(6, parameter_overrides={**follower_parameters(), "use_sim_time": True}, context=ros_context)
    executor.add_node(node)
    assert node.get_parameter("use_sim_time").value is True
    assert wait_for(lambda: "/clock" in {n for n, _ in observer.get_subscriber_names_and_types_by_node(
        "controller", "/agent_6")}, 10)


def test_lockstep_answers_each_stamp_exactly_once(ros_context, executor):
    _, script = start(ros_context, executor)
    stamps = [k * 0.01 for k in range(6)]
    for k, t in enumerate(stamps):
        # Step 0 sends the own motion first: computed early it would have no neighbor (HOLD).
        script.step(t, BOTH, own_first=k in (0, 3))
        status = script.answered(t)
        assert (status.mode, list(status.neighbors_used)) == (NOMINAL, [1, 5])
        assert approx(status.weights_used, [0.4, 0.6])
        assert approx(status.formation_error, [0.0, -0.32, 0.0])
    script.step(0.5, BOTH)
    script.answered(0.5)  # a barrier: every earlier answer (and any repeat of it) is in
    for t in stamps:
        assert len(script.cmds[ns(t)]) == 1 and len(script.statuses[ns(t)]) == 1
        cmd = script.cmd(t)
        assert (cmd.id, list(cmd.actuator_names)) == (6, ["F", "T"]) and finite(cmd.actuators)
    assert sorted(script.cmds) == [ns(t) for t in stamps] + [ns(0.5)]


def test_link_loss_degrades_renormalises_and_takes_the_neighbor_back(ros_context, executor):
    _, script = start(ros_context, executor)
    for k in range(3):
        script.step(k * 0.01, BOTH)
        script.answered(k * 0.01)
    # 5 is silent from t = 0.03: held while its last sample (t = 0.02) is at most 0.03 s old.
    for k in range(3, 6):
        script.step(k * 0.01, (LINK_1,))
        status = script.answered(k * 0.01)
        assert (status.mode, list(status.neighbors_used)) == (NOMINAL, [1, 5])
    script.step(0.06, (LINK_1,))
    status = script.answered(0.06)
    assert (status.mode, list(status.neighbors_used)) == (DEGRADED, [1])
    assert approx(status.weights_used, [1.0])
    assert approx(status.formation_error, [0.0, -0.5, 0.0])
    script.step(0.07, BOTH)
    status = script.answered(0.07)
    assert (status.mode, list(status.neighbors_used)) == (NOMINAL, [1, 5])
    assert approx(status.weights_used, [0.4, 0.6])
    assert status.rejected_messages == 0


def test_all_links_lost_hold_with_a_safe_stop(ros_context, executor):
    _, script = start(ros_context, executor)
    moving = AT_REST._replace(v_x=0.5, omega=0.2)
    script.step(0.0, BOTH, moving)
    script.answered(0.0)
    for k in range(1, 5):
        script.step(k * 0.01, (), moving)
        status = script.answered(k * 0.01)
    assert (status.mode, list(status.neighbors_used), list(status.weights_used)) == (HOLD, [], [])
    assert not finite(status.formation_error) and math.isnan(status.s)
    # HOLD: v_x' = -k1 sat(v_x), omega' = -k2 sat(omega) with k = 3, phi = 5 h = 0.05, and for the
    # linear vessel at v_y = 0: f_x = -d11 v_x/m11, f_omega = -d33 omega/m33; F = m11 tau1, T = m33 tau2.
    force = EQ29["d11"] * 0.5 - 3.0 * EQ29["m11"] * math.tanh(0.5 / 0.05)
    moment = EQ29["d33"] * 0.2 - 3.0 * EQ29["m33"] * math.tanh(0.2 / 0.05)
    assert approx(script.cmd(0.04).actuators, [force, moment])
    assert force < 0.0 and moment < 0.0
    script.step(0.05, (LINK_1,), moving)
    status = script.answered(0.05)
    assert (status.mode, list(status.neighbors_used)) == (DEGRADED, [1])


def test_non_finite_and_stale_inputs_are_rejected_counted_and_unused(ros_context, executor):
    _, script = start(ros_context, executor)
    script.step(0.0, BOTH)
    script.answered(0.0)
    script.step(0.01, (LINK_1, neighbor(5, math.nan, 1.2)))
    status = script.answered(0.01)
    assert status.rejected_messages == 1
    assert list(status.neighbors_used) == [1, 5] and approx(status.formation_error, [0.0, -0.32, 0.0])
    assert finite(script.cmd(0.01).actuators)
    script.step(0.02, BOTH, AT_REST._replace(v_x=math.nan))
    status = script.answered(0.02)
    assert status.rejected_messages == 2
    assert list(script.cmd(0.02).actuators) == list(script.cmd(0.01).actuators)
    # An old pose of 1 (before this step's, on the same topic): out of order.
    script.link(0.0, neighbor(1, 5.0, 5.0), parts="pose")
    script.step(0.03, BOTH)
    status = script.answered(0.03)
    assert status.rejected_messages == 3
    assert approx(status.formation_error, [0.0, -0.32, 0.0])


def test_a_resent_stamp_gets_the_cached_command_again(ros_context, executor):
    _, script = start(ros_context, executor)
    script.step(0.0, BOTH, AT_REST._replace(v_x=0.3))
    script.answered(0.0)
    script.step(0.0, BOTH, AT_REST._replace(v_x=0.3))  # the simulator's re-send
    assert wait_for(lambda: len(script.cmds[ns(0.0)]) == 2, 5)
    first, again = script.cmds[ns(0.0)]
    assert (again.tau1, again.tau2, list(again.actuators)) == (first.tau1, first.tau2, list(first.actuators))
    script.step(0.01, BOTH, AT_REST._replace(v_x=0.3))
    status = script.answered(0.01)
    assert len(script.statuses[ns(0.0)]) == 1 and status.rejected_messages == 0


def test_leader_waits_for_its_gnss_and_tracks_its_path(ros_context, executor):
    _, script = start(ros_context, executor, agent_id=0, neighbors=(), gnss=True)
    script.own(0.0)
    script.gnss(0.0, 0.5, -0.2)
    status = script.answered(0.0)
    # Its one neighbor is the path reference (t, 0), at (0, 0) at t = 0: e = p_0 - ref. The heading
    # error is against the LOS heading of the default preset: e_n = -0.2 m, U = 1 m/s, so
    # c_lim = 0.5 / sqrt(1.25), sigma = -0.1 / sqrt(1 + (0.1 / c_lim)^2) and theta_c = atan(-sigma).
    assert (status.mode, list(status.neighbors_used), list(status.weights_used)) == (NOMINAL, [0], [1.0])
    sigma = -0.1 / math.sqrt(1.0 + (0.1 * math.sqrt(1.25) / 0.5) ** 2)
    assert approx(status.formation_error, [0.5, -0.2, -math.atan(-sigma)])


def test_realtime_mode_commands_on_each_own_motion(ros_context, executor):
    # No /clock at all: a realtime agent is triggered by its own motion, not by a timer.
    _, script = start(ros_context, executor, mode="realtime")

    def degraded():
        return [s for s in list(script.status_log) if s.mode == DEGRADED]

    sent = []
    for k in range(400):
        t = k * 0.01
        # After 5 commands neighbor 5 goes silent.
        script.step(t, BOTH if len(script.cmd_log) < 5 else (LINK_1,))
        sent.append(ns(t))
        if degraded():
            break
        time.sleep(0.005)  # the pace of a realtime simulator, not a wait for a result
    stamps = [stamp_ns(c.header.stamp) for c in list(script.cmd_log)]
    assert len(stamps) >= 5 and set(stamps) <= set(sent)
    assert stamps == sorted(set(stamps)), "each stamp answered at most once, in order"
    assert degraded(), "5's newest sample ages past link_timeout_s: it is dropped"
    first = degraded()[0]
    assert list(first.neighbors_used) == [1] and approx(first.weights_used, [1.0])
    assert approx(first.formation_error, [0.0, -0.5, 0.0])
    # /mode carries the status of each step whose mode changed, the first included.
    assert wait_for(lambda: script.mode_log and script.mode_log[-1].mode == DEGRADED, 5)
    statuses = list(script.status_log)
    changes = [s for k, s in enumerate(statuses) if k == 0 or s.mode != statuses[k - 1].mode]
    assert [(s.header.stamp.nanosec, s.mode) for s in script.mode_log] == [
        (s.header.stamp.nanosec, s.mode) for s in changes]
    assert script.mode_log[0].mode != DEGRADED


@pytest.mark.parametrize("changes, message", [
    ({"weights": [1.0]}, "weights has 1 entries for 2 neighbors"),
    ({"vehicle.kind": "boat"}, "vehicle.kind must be one of"),
    ({"vehicle.m11": None}, "missing parameter(s) m11"),
    ({"offsets_x": ["1", "os.system(1)"]}, "offset of neighbor 5"),
    ({"gains.k3": 1.0}, "unknown parameter(s) gains.k3"),
    ({"gains.k1": -1.0}, "k1 must be > 0"),
    ({"gains.k1": "three"}, "parameter gains.k1 must be of type double"),
    ({"mode": "fast"}, "mode must be one of lockstep, realtime"),
    ({"lockstep_delivery": "acked"}, "lockstep_delivery must be one of best_effort, reliable, got 'acked'"),
    ({"neighbors": [6, 5]}, "must be distinct ids >= 0 other than the agent's own 6"),
    ({"limits.actuator_max": [1.0]}, "limits.actuator_max must have 2 values"),
    ({"id": 7}, "parameter id = 7 does not match the node's agent id 6"),
    ({"role": "leader"}, "agent 6 cannot be a leader"),
])
def test_bad_parameters_raise_one_line(ros_context, changes, message):
    with pytest.raises(AgentConfigError) as info:
        AgentNode(6, parameter_overrides=follower_parameters(**changes), context=ros_context)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_leader_needs_a_path(ros_context):
    with pytest.raises(AgentConfigError, match="needs path.x and path.y"):
        AgentNode(0, parameter_overrides=leader_parameters(**{"path.x": None, "path.y": None}), context=ros_context)


def test_defaults_follow_the_control_rate():
    values = {"control_rate_hz": 50.0, "vehicle.kind": "vessel_diagonal", "neighbors": [1], "weights": [1.0],
              "offsets_x": ["0"], "offsets_y": ["0"], **{f"vehicle.{k}": v for k, v in EQ29.items()}}
    config = build_setup(2, values).config
    # phi = 5 h (docs/design.md#boundary-layer: 0.10 at 50 Hz), link_timeout_s = 3 h (#lost-links).
    assert (config.control_period_s, config.phi, config.link_timeout_s) == pytest.approx((0.02, 0.10, 0.06))
    assert build_setup(2, dict(values, control_rate_hz=1000.0)).config.phi == 0.01  # the paper's, Sec. 6


def rest(t_ns: int) -> Motion:
    return Motion(t_ns * 1e-9, 0.0, 0.0, 0.0, 0.0)


def test_lockstep_inbox_rejects_a_delayed_pair_and_counts_an_unlisted_one():
    inbox = LockstepInbox([1, 2], needs_gnss=False)
    inbox.add_pose(1, 10, (1.0, 2.0, 0.0))
    inbox.add_motion(1, 10, rest(10))
    inbox.add_own(10, rest(10), [1])
    assert sorted(inbox.take().samples) == [1]
    inbox.add_pose(1, 10, (1.0, 2.0, 0.0))  # the simulator's re-send: ignored
    inbox.add_pose(1, 5, (1.0, 2.0, 0.0))  # delivered late (a delay fault): stale
    inbox.add_pose(2, 30, (3.0, 4.0, 0.0))  # 2 is not listed for 30: never used
    inbox.add_pose(1, 30, (1.0, 2.0, 0.0))
    inbox.add_motion(1, 30, rest(30))
    inbox.add_own(30, rest(30), [1])
    step = inbox.take()
    assert (step.stamp, sorted(step.samples), step.samples[1].t) == (30, [1], rest(30).t)
    assert inbox.rejected == 2 and inbox.take() is None


def test_lockstep_inbox_abandons_a_step_overtaken_by_a_complete_one():
    inbox = LockstepInbox([1], needs_gnss=True)
    inbox.add_own(10, rest(10), [1])  # 1's links for 10 never come
    inbox.add_gnss(10, (0.0, 0.0))
    inbox.add_own(20, rest(20), [])
    assert inbox.take() is None  # 20 still needs its GNSS
    inbox.add_gnss(20, (1.0, 2.0))
    step = inbox.take()
    assert (step.stamp, step.samples, step.gnss) == (20, {}, (2e-8, (1.0, 2.0)))
    inbox.add_gnss(20, (1.0, 2.0))  # a re-send of what was used: ignored, not counted
    assert inbox.rejected == 0 and inbox.take() is None
    # Too late for the abandoned step, but a later step may still announce it (a delay): kept ...
    inbox.add_pose(1, 10, (0.0, 0.0, 0.0))
    inbox.add_gnss(15, (1.0, 2.0))  # stale
    assert inbox.rejected == 1
    inbox.add_own(30, rest(30), [])
    inbox.add_gnss(30, (1.0, 2.0))
    assert inbox.take().stamp == 30
    assert inbox.rejected == 2  # ... and counted once step 30 is released without it


def test_lockstep_inbox_waits_for_and_uses_a_delayed_pair_announced_with_its_stamp():
    inbox = LockstepInbox([1, 2], needs_gnss=False)
    inbox.add_own(30, rest(30), [1, 2], [10, 30])  # 1's sample is delayed by 20 ns, 2's is fresh
    inbox.add_pose(2, 30, (3.0, 4.0, 0.0))
    inbox.add_motion(2, 30, rest(30))
    inbox.add_pose(1, 10, (1.0, 2.0, 0.0))
    assert inbox.take() is None  # 1's motion stamped 10 is still missing
    inbox.add_motion(1, 10, rest(10))
    step = inbox.take()
    assert (step.stamp, step.samples[1].t, step.samples[2].t) == (30, rest(10).t, rest(30).t)
    assert inbox.rejected == 0


def test_latest_inbox_pairs_halves_by_stamp_and_rejects_out_of_order():
    inbox = LatestInbox([1])
    inbox.add_pose(1, 20, (1.0, 0.0, 0.0))
    inbox.add_motion(1, 10, rest(10))  # its pose never comes: superseded below
    inbox.add_motion(1, 20, rest(20))
    inbox.add_pose(1, 30, None)  # non-finite: counted, no sample
    inbox.add_motion(1, 30, rest(30))
    inbox.add_motion(1, 25, rest(25))  # older than 30 on the same stream
    inbox.add_gnss(20, (5.0, 6.0))
    assert inbox.take() is None  # no own motion yet
    inbox.add_own(30, rest(30))
    step = inbox.take()
    assert (step.stamp, step.samples[1].t, step.gnss) == (30, 2e-8, (2e-8, (5.0, 6.0)))
    assert inbox.rejected == 2
    assert inbox.take() is None  # nothing newer
    inbox.add_own(40, rest(40))
    step = inbox.take()
    assert (step.samples, step.gnss) == ({}, None)


def _run_main(params: dict, domain_id: int, tmp_path) -> subprocess.Popen:
    path = tmp_path / "agent.yaml"
    path.write_text(yaml.safe_dump(params))
    return subprocess.Popen([sys.executable, "-m", "hetform_agent.node", "--ros-args", "--params-file", str(path)],
                            env=dict(os.environ, ROS_DOMAIN_ID=str(domain_id)), stderr=subprocess.PIPE, text=True)


@pytest.mark.slow
def test_main_exits_with_one_line_on_bad_parameters(domain_id, tmp_path):
    params = dict(follower_parameters(), id=3, **{"vehicle.kind": "boat"})
    proc = _run_main({"/agent_3/controller": {"ros__parameters": params}}, domain_id, tmp_path)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 2
    assert [line for line in err.splitlines() if line.strip()] == [
        "hetform_agent: error: vehicle.kind must be one of vessel_diagonal, vessel_coupled, diff_drive, pvtol, "
        "got 'boat'"]


@pytest.mark.slow
def test_main_destroys_the_id_probe_only_once_the_agent_node_exists(monkeypatch, domain_id, capsys):
    """Else the probe, the context's last node, takes the DDS participant with it and the agent
    starts a second one."""
    import hetform_agent.node as agent_node
    from rclpy.exceptions import InvalidHandle

    probes, names_seen = [], []

    def probe(context=None):
        probes.append(id_probe(context))
        return probes[-1]

    def agent(agent_id):
        names_seen.append((agent_id, probes[0].get_name()))  # raises InvalidHandle once destroyed
        raise AgentConfigError("stop here")

    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain_id))
    monkeypatch.setattr(agent_node, "id_probe", probe)
    monkeypatch.setattr(agent_node, "AgentNode", agent)
    pytest_sigint = signal.getsignal(signal.SIGINT)
    try:
        assert agent_node.main(["hetform_agent", "--ros-args", "-p", "id:=3"]) == 2
    finally:
        signal.signal(signal.SIGINT, pytest_sigint)  # main replaced it (executors.sigint_through_rclpy_only)
    assert names_seen == [(3, "controller")]
    with pytest.raises(InvalidHandle):
        probes[0].get_name()  # destroyed on the way out
    assert capsys.readouterr().err.strip() == "hetform_agent: error: stop here"


def test_main_reads_its_id_from_the_params_file_and_stops_cleanly(ros_context, executor, domain_id, tmp_path):
    observer = Node("observer", context=ros_context)
    executor.add_node(observer)
    proc = _run_main({"/agent_3/controller": {"ros__parameters": dict(follower_parameters(), id=3)}},
                     domain_id, tmp_path)
    try:
        assert wait_for(lambda: ("controller", "/agent_3") in observer.get_node_names_and_namespaces(), 20)
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
