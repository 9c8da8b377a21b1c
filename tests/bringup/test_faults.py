"""Faults end to end (docs/faults.md): dead nodes go silent, nobody follows a ghost, nothing hangs.

Every assertion on the formation comes from the recorded ground truth; waits are on conditions
with bounded timeouts (the machine may be loaded), and every test checks that no process of
the run is left behind.
"""
from __future__ import annotations

import os
import re
import signal
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from rclpy.node import Node

from hetform_bringup.bag import recover
from hetform_bringup.cli import main as hetform
from hetform_bringup.launch_processes import KILLED_SIMULATOR_GRACE_S
from hetform_bringup.processes import descendants as children, process_exists
from hetform_bringup.report import load_run, make_report
from hetform_bringup.scenario import resolve
from hetform_bringup.testing import wait_for
from launched import cmdline, finish, launch

pytestmark = pytest.mark.timeout(900)

HOLD, DEGRADED = 3, 2
AGENT_TIMEOUT_S = 5.0  # the scenarios' default timing.agent_timeout_s


def _clock(ros_context, executor) -> list[float]:
    """The simulated time of every ground truth the test sees, appended as it arrives."""
    from hetform_agent.topics import GROUND_TRUTH_TOPIC
    from hetform_msgs.msg import GroundTruth

    probe = Node("probe", context=ros_context)
    seen: list[float] = []
    probe.create_subscription(GroundTruth, GROUND_TRUTH_TOPIC,
                              lambda m: seen.append(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9), 10)
    executor.add_node(probe)
    return seen


def _agent_pid(launcher_pid: int, agent_id: int) -> int | None:
    found = [c for c in children(launcher_pid) if f"id:={agent_id} " in cmdline(c)]
    return found[0] if found else None


def _no_process_left(pids: list[int], within_s: float = 15.0) -> None:
    assert wait_for(lambda: not any(process_exists(p) for p in pids), within_s), \
        [(p, cmdline(p)) for p in pids if process_exists(p)]


def _with_faults(tmp_path: Path, name: str, faults: str) -> Path:
    """Shipped scenario ``name`` with the fault entries ``faults`` added to its own."""
    text = resolve(name).read_text()
    path = tmp_path / f"{name}.yaml"
    path.write_text(text.replace("\nfaults:\n", f"\nfaults:\n{faults}") if "\nfaults:\n" in text
                    else text + f"\nfaults:\n{faults}")
    return path


def test_example2_agent_4_sigkilled_early_agent_3_renormalises_and_agent_5_holds(tmp_path, domain_id, ros_context,
                                                                                   executor):
    seen = _clock(ros_context, executor)
    proc = launch(["example2_triangle", "--duration", "40", "--topics", "/sim/ground_truth", "/sim/agent_events",
                   "/agent_3/status", "/agent_5/status"], tmp_path, domain_id)
    try:
        assert wait_for(lambda: _agent_pid(proc.pid, 4) and seen and seen[-1] >= 2.0, 300), "not under way"
        pids = children(proc.pid)
        os.kill(_agent_pid(proc.pid, 4), signal.SIGKILL)
        killed_at, wall = seen[-1], time.monotonic()
        # No hang: the others go on well within agent_timeout_s + 1 s of wall time.
        assert wait_for(lambda: seen[-1] >= killed_at + 0.05, AGENT_TIMEOUT_S + 1.0), time.monotonic() - wall
        out, _ = proc.communicate(timeout=800)
    finally:
        if proc.poll() is None:
            proc.kill()
    _no_process_left(pids)
    assert proc.returncode == 4, out  # a node died; the run went to its end
    run = load_run(tmp_path / "run" / "bag")
    assert run.t[-1] == pytest.approx(40.0)
    deaths = [e for e in run.events if e.event == 0]
    assert [e.agent for e in deaths] == [4] and killed_at <= deaths[0].t < 10.0
    assert deaths[0].reason == "its process ended: killed by SIGKILL"
    died = deaths[0].t
    # Agent 3's true error w.r.t. agent 1 alone (d31 = (t/12 - 10, 10 - t/12)), from the recorded poses.
    col = {i: n for n, i in enumerate(run.ids)}
    e3 = np.hypot(run.x[:, col[3]] - run.x[:, col[1]] - (run.t / 12 - 10),
                  run.y[:, col[3]] - run.y[:, col[1]] - (10 - run.t / 12))
    assert np.allclose(e3[run.t > died + 0.01], np.hypot(*run.error[run.t > died + 0.01, col[3], :2].T))
    assert e3[-1] < 0.1 and e3[0] > 1.0, e3[-1]
    e = run.error[:, [col[1], col[2], col[3]], :2]
    rms = np.sqrt(np.mean(np.sum(e * e, axis=2), axis=1))
    assert rms[-1] < 0.1, rms[-1]
    for agent, mode in ((3, DEGRADED), (5, HOLD)):  # after the link timeout (3 periods)
        stamps, modes = run.modes[agent]
        assert np.all(modes[stamps > died + 0.05] == mode) and not np.any(modes[stamps < died] == mode)
    report = make_report(run)
    assert report["faults"]["vehicle_speed"]["5"]["end_speed_mps"] < 0.02  # HOLD brought it to rest
    summary = re.search(r"^  agent 4 died at t = ([\d.]+) s \(its process ended: killed by SIGKILL\)$", out, re.M)
    hold = re.search(r"^  agent 5 HOLD from ([\d.]+) s to the end$", out, re.M)
    assert summary and hold, out
    assert float(summary.group(1)) == pytest.approx(died, abs=0.006)
    assert died < float(hold.group(1)) <= died + 0.06


@pytest.mark.slow
def test_example1_agent_4_sigkilled_before_the_breaks_agent_10_holds_and_the_others_converge(tmp_path, domain_id):
    """Process per node: the scenario's stop_agent has the launcher SIGKILL agent 4 at 3 s."""
    scenario = _with_faults(tmp_path, "example1_pentagram", "  - {type: stop_agent, id: 4, at_s: 3.0}\n")
    proc = launch([str(scenario), "--controller-preset", "precise", "--duration", "32", "--topics",
                   "/sim/ground_truth", "/sim/agent_events", "/agent_9/status", "/agent_10/status"],
                  tmp_path, domain_id)
    out = finish(proc, 800)
    assert proc.returncode == 0, out  # a stop the scenario asked for is no error
    run = load_run(tmp_path / "run" / "bag")
    died, reason = next((e.t, e.reason) for e in run.events if e.event == 0 and e.agent == 4)
    assert 3.0 <= died < 3.25 and "stop_agent" in reason  # the simulator runs at most 20 steps ahead of the watch
    stamps, modes = run.modes[10]
    assert np.all(modes[stamps > died + 0.05] == HOLD) and not np.any(modes[stamps < died] == HOLD)
    assert make_report(run)["faults"]["vehicle_speed"]["10"]["end_speed_mps"] < 0.02
    others = [n for n, i in enumerate(run.ids) if i not in (0, 4, 10)]
    e = run.error[:, others, :2]
    rms = np.sqrt(np.mean(np.sum(e * e, axis=2), axis=1))
    assert np.all(rms[run.t >= 30.0] < 0.1), rms[run.t >= 30.0].max()
    assert re.search(r"^  agent 10 HOLD from [\d.]+ s to the end$", out, re.M), out


@pytest.mark.slow
def test_in_process_stop_agent_destroys_the_node_on_time_and_the_run_goes_on(tmp_path, domain_id, capfd):
    """In-process, the scenario's stop_agent destroys agent 1's node at 2 s (the whole graph on one
    executor keeps its event queue full: the launcher still gets its turn), and agent 2, whose one
    neighbor it was, holds."""
    scenario = _with_faults(tmp_path, "quickstart", "  - {type: stop_agent, id: 1, at_s: 2.0}\n")
    code = hetform(["run", str(scenario), "--in-process", "--duration", "4", "--no-record", "--run-dir",
                    str(tmp_path / "run"), "--domain", str(domain_id)])
    out, err = capfd.readouterr()
    assert code == 0, out + err
    assert "Traceback" not in out + err
    stopped = re.search(r"^stopped agent 1 at t = ([\d.]+) s \(scenario fault stop_agent\)$", out, re.M)
    died = re.search(r"^  agent 1 died at t = ([\d.]+) s \(its process ended: stopped by the scenario"
                     r" \(stop_agent\)\)$", out, re.M)
    assert stopped and died, out
    assert 2.0 <= float(stopped.group(1)) <= float(died.group(1)) < 2.25
    assert re.search(r"^  agent 2 HOLD from [\d.]+ s to the end$", out, re.M), out


_STUCK_AGENT_2 = """\
import sys, time
if "id:=2" in sys.argv:  # agent 2 hangs before it writes anything, as a stuck import would
    time.sleep(600)
"""


@pytest.mark.slow
def test_an_agent_stuck_in_its_start_gets_its_stacks_in_its_log(tmp_path, domain_id):
    """The start gate times out on an agent that never came up; the launcher aborts it with its
    Python stacks written into its log, and says so."""
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(_STUCK_AGENT_2)
    scenario = yaml.safe_load(resolve("quickstart").read_text())
    scenario["timing"]["startup_timeout_s"] = 12.0
    (tmp_path / "stuck.yaml").write_text(yaml.safe_dump(scenario))
    proc = launch([str(tmp_path / "stuck.yaml"), "--no-record"], tmp_path, domain_id,
                  env={"PYTHONPATH": os.pathsep.join(filter(None, [str(hook), os.environ.get("PYTHONPATH")]))})
    out = finish(proc, 120)
    assert proc.returncode == 1, out
    assert re.search(r"^error: simulator ended with exit code 1: .*startup timeout after 12 s: still waiting for"
                     r" agent 2\b", out, re.M), out
    log = tmp_path / "run" / "logs" / "agent_2.log"
    assert re.search(rf"^  agent_2 \(pid \d+\) never wrote a line: its Python stacks are in {re.escape(str(log))}$",
                     out, re.M), out
    assert "agent_1 (pid" not in out  # it came up and logged: left to the normal stop
    text = log.read_text()
    assert "Fatal Python error: Aborted" in text and "sitecustomize.py" in text, text


@pytest.mark.slow
def test_an_agent_killed_before_the_start_fails_the_run_with_a_clear_message(tmp_path, domain_id):
    proc = launch(["quickstart"], tmp_path, domain_id)
    try:
        assert wait_for(lambda: _agent_pid(proc.pid, 2), 60)
        pids = children(proc.pid)
        os.kill(_agent_pid(proc.pid, 2), signal.SIGKILL)
        out, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    _no_process_left(pids)
    assert proc.returncode == 1, out
    assert "error: agent_2 died (killed by SIGKILL) at t = start" in out
    assert re.search(r"^error: simulator ended with exit code 1: .*agent 2 is gone before the start \(its process"
                     r" ended: killed by SIGKILL\): not starting without it$", out, re.M), out


def test_a_sigkilled_simulator_ends_the_run_with_an_error_and_a_readable_bag(tmp_path, domain_id, ros_context,
                                                                               executor):
    seen = _clock(ros_context, executor)
    proc = launch(["quickstart", "--duration", "600"], tmp_path, domain_id)
    try:
        assert wait_for(lambda: seen and seen[-1] >= 1.0, 120), "not under way"
        pids = children(proc.pid)
        sim = [p for p in pids if "hetform_sim.node" in cmdline(p)]
        assert len(sim) == 1
        os.kill(sim[0], signal.SIGKILL)
        killed = time.monotonic()
        out, _ = proc.communicate(timeout=120)
        ended_s = time.monotonic() - killed
    finally:
        if proc.poll() is None:
            proc.kill()
    _no_process_left(pids)
    # No hang: an agent stuck on the dead simulator's shared-memory locks is sent SIGTERM after the
    # shortened grace (then SIGKILL 3 s on), and the recorder finalises the bag at its nice 10.
    assert ended_s < KILLED_SIMULATOR_GRACE_S + 3.0 + 3.0, ended_s
    assert "warning: recorder did not stop" not in out, out  # it finalised the bag on SIGINT
    assert proc.returncode == 1, out
    assert re.search(r"^error: the simulator was killed by SIGKILL at t = [\d.]+ s: the run is incomplete;"
                     r" stopping every node$", out, re.M), out
    run = load_run(tmp_path / "run" / "bag")  # the recorder finalised it on the stop
    assert run.t[-1] >= 1.0 and len(run.t) == round(run.t[-1] / run.dt) + 1
    recovered = recover(tmp_path / "run" / "bag", tmp_path / "recovered")
    assert recovered.complete and len(recovered.messages) == sum(run.counts.values())
    assert len(load_run(tmp_path / "recovered").t) == len(run.t)


def test_a_sigkilled_launcher_leaves_no_process_behind(tmp_path, domain_id, ros_context, executor):
    seen = _clock(ros_context, executor)
    proc = launch(["quickstart", "--duration", "600"], tmp_path, domain_id)
    try:
        assert wait_for(lambda: seen and seen[-1] >= 1.0, 120), "not under way"
        pids = children(proc.pid)
        assert len(pids) >= 4  # simulator, two agents, recorder
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    _no_process_left(pids, within_s=AGENT_TIMEOUT_S + 1.0)  # SIGTERM from the kernel (PR_SET_PDEATHSIG)


@pytest.mark.slow
def test_example2_with_a_50_ms_delay_on_0_to_1_converges_in_lockstep_and_agent_1_shows_the_delay(tmp_path,
                                                                                                 domain_id):
    from rclpy.serialization import deserialize_message

    from hetform_bringup.bag import BagReader
    from hetform_msgs.msg import FormationStatus

    scenario = _with_faults(tmp_path, "example2_triangle", '  - {type: delay, edge: "0->1", seconds: 0.05}\n')
    proc = launch([str(scenario), "--duration", "40", "--topics", "/sim/ground_truth", "/agent_1/status"], tmp_path,
                  domain_id)
    out = finish(proc, 800)
    assert proc.returncode == 0, out
    run = load_run(tmp_path / "run" / "bag")
    rms = np.sqrt(np.mean(np.sum(run.error[:, run.followers, :2] ** 2, axis=2), axis=1))
    assert np.all(rms[run.t >= 35.0] < 0.1), rms[run.t >= 35.0].max()
    with BagReader(tmp_path / "run" / "bag") as bag:
        statuses = [deserialize_message(m.data, FormationStatus) for m in bag.messages(["/agent_1/status"])]
    # From the first delayed sample on (step 5), agent 1 uses the leader's sample of 50 ms before: never a break.
    later = [s for s in statuses if s.header.stamp.sec + s.header.stamp.nanosec * 1e-9 >= 0.05 - 1e-9]
    assert len(later) == 3995 and all(list(s.neighbors_used) == [0] and s.mode != DEGRADED for s in later)
    assert all(s.neighbors_age_s[0] == pytest.approx(0.05, abs=1e-9) for s in later)


def test_a_restarted_agent_rejoins_and_its_links_come_back(tmp_path, domain_id, ros_context, executor):
    """Agent 1 of quickstart is killed (agent 2, its only neighbor's follower, holds), then started
    again by hand with `hetform node agent`: the simulator relays it again and agent 2 follows again."""
    import subprocess
    import sys

    from hetform_agent.topics import AGENT_EVENTS_TOPIC, record_qos, status_topic
    from hetform_msgs.msg import AgentEvent, FormationStatus

    seen = _clock(ros_context, executor)
    probe = Node("probe_faults", context=ros_context)
    events: list[tuple[int, int]] = []
    modes: list[tuple[float, int]] = []
    probe.create_subscription(AgentEvent, AGENT_EVENTS_TOPIC, lambda m: events.append((m.id, m.event)), record_qos())
    probe.create_subscription(FormationStatus, status_topic(2), lambda m: modes.append(
        (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, m.mode)), record_qos())
    executor.add_node(probe)
    proc = launch(["quickstart", "--duration", "600", "--no-record"], tmp_path, domain_id)
    again = None
    try:
        assert wait_for(lambda: _agent_pid(proc.pid, 1) and seen and seen[-1] >= 1.0, 120), "not under way"
        pids = children(proc.pid)
        os.kill(_agent_pid(proc.pid, 1), signal.SIGKILL)
        assert wait_for(lambda: (1, 0) in events and modes and modes[-1][1] == HOLD, 60), (events, modes[-1:])
        env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id))
        again = subprocess.Popen([sys.executable, "-m", "hetform_bringup.cli", "node", "agent", "--scenario",
                                  "quickstart", "--id", "1"], env=env, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.STDOUT)
        assert wait_for(lambda: (1, 1) in events, 120), events  # REJOINED
        rejoined_at = seen[-1]
        assert wait_for(lambda: modes[-1][0] > rejoined_at + 0.1 and modes[-1][1] != HOLD, 60), modes[-1:]
    finally:
        for p in (again, proc):
            if p is not None and p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.communicate(timeout=60)
                except subprocess.TimeoutExpired:
                    p.kill()
    _no_process_left(pids + ([again.pid] if again else []))
