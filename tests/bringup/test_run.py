"""`hetform run` end to end: the paper's claims from recorded ground truth, the live graph, faults.

The convergence tests run every node in-process (the same nodes, one executor), three such runs
side by side, to keep the suite fast; quickstart runs process per node, as `make demo` does for
Example 1.
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy

from hetform_bringup.cli import main as hetform
from hetform_bringup.launch_processes import RECORDER_NICENESS
from hetform_bringup.processes import descendants as _children, process_exists
from hetform_bringup.report import load_run
from hetform_bringup.plain_loop import run_scenario
from hetform_bringup.scenario import load, resolve
from hetform_bringup.testing import unique_domain_id, wait_for
from launched import cmdline as _cmdline, command_stamps, finish, launch as _launch, niceness, thread_niceness

pytestmark = [pytest.mark.timeout(300), pytest.mark.slow]


def rms_series(bag: Path) -> tuple[np.ndarray, np.ndarray]:
    """(t, RMS over followers of |e_i|) computed here from the recorded ground truth."""
    run = load_run(bag)
    e = run.error[:, run.followers, :2]
    return run.t, np.sqrt(np.mean(np.sum(e * e, axis=2), axis=1))


# The three convergence runs, in-process and lockstep: each is one Python thread (the whole graph on
# one executor) and deterministic whatever the load, so they run side by side on the two cores,
# about 1.7 times the throughput of one after the other.
CONVERGENCE_RUNS = {
    "example1": ["example1_pentagram", "--controller-preset", "precise", "--topics", "/sim/ground_truth",
                 "/agent_6/status", "/agent_9/status"],
    "example2": ["example2_triangle", "--topics", "/sim/ground_truth"],
    "line_abreast": ["line_abreast", "--topics", "/sim/ground_truth"],
}


@pytest.fixture(scope="module")
def convergence_runs(tmp_path_factory) -> dict[str, tuple[int, str, Path]]:
    """(exit code, output, bag) of each of CONVERGENCE_RUNS, run at the same time."""
    started = {}
    for name, args in CONVERGENCE_RUNS.items():
        folder = tmp_path_factory.mktemp(name)
        started[name] = (_launch([*args, "--in-process"], folder, unique_domain_id()), folder)
    outputs = {name: finish(proc, 800) for name, (proc, _) in started.items()}
    return {name: (proc.returncode, outputs[name], folder / "run" / "bag") for name, (proc, folder) in started.items()}


@pytest.mark.timeout(900)
def test_example1_pentagram_converges_despite_the_link_breaks(convergence_runs):
    """The paper's claim (< 0.1 m by 30 s), and issue 7's: ``precise`` below 1 cm from 35 s."""
    code, out, bag = convergence_runs["example1"]
    assert code == 0, out
    t, rms = rms_series(bag)
    assert t[-1] == pytest.approx(45.0) and len(t) == 4501  # every step recorded
    assert np.all(rms[t >= 30.0] < 0.1), f"RMS {rms[t >= 30.0].max():.3f} m after 30 s"
    assert np.all(rms[t >= 35.0] < 0.01), f"RMS {rms[t >= 35.0].max():.4f} m after 35 s"
    assert rms[0] > 1.0  # it started far away: the test is not vacuous
    # The breaks at 5 s: agents 6 and 9 drop a neighbor, renormalise and report DEGRADED.
    run = load_run(bag)
    for agent in (6, 9):
        stamps, modes = run.modes[agent]
        assert np.all(modes[stamps > 5.1] == 2) and np.all(modes[stamps < 4.9] != 2)
    assert "RMS formation error:" in out and "settling time" in out


@pytest.mark.timeout(900)
def test_example2_triangle_converges_by_35_s(convergence_runs):
    code, out, bag = convergence_runs["example2"]
    assert code == 0, out
    t, rms = rms_series(bag)
    assert t[-1] == pytest.approx(60.0)
    assert np.all(rms[t >= 35.0] < 0.1), f"RMS {rms[t >= 35.0].max():.3f} m after 35 s"


@pytest.mark.timeout(900)
def test_line_abreast_closes_its_lateral_gaps_by_the_targets(convergence_runs):
    """LOS guidance (the default preset): every follower of the V < 0.1 m by 20 s, < 1 cm by 30 s;
    the paper's scheme (guidance: none) keeps its 2 m RMS lateral error for ever."""
    code, out, bag = convergence_runs["line_abreast"]
    assert code == 0, out
    run = load_run(bag)
    t, rms = rms_series(bag)
    assert t[-1] == pytest.approx(40.0) and rms[0] > 1.5
    e = np.hypot(run.error[:, run.followers, 0], run.error[:, run.followers, 1])
    assert e[t >= 20.0].max() < 0.1, f"max |e_i| {e[t >= 20.0].max():.3f} m after 20 s"
    assert e[t >= 30.0].max() < 0.01, f"max |e_i| {e[t >= 30.0].max():.4f} m after 30 s"
    none = run_scenario(load(resolve("line_abreast")), duration_s=10.0,
                        agent_overrides={"controller.guidance": "none"})
    assert np.sqrt(np.mean(np.sum(none.formation_error[-1, 1:, :2] ** 2, axis=1))) > 2.0


def test_quickstart_process_per_node(tmp_path, domain_id):
    proc = _launch(["quickstart"], tmp_path, domain_id)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, out
    assert "DDS participants" not in out  # 5 participants: every node started at once
    t, rms = rms_series(tmp_path / "run" / "bag")
    # Started 0.5-0.6 m off its lateral lines: only the default preset's LOS guidance closes that.
    assert len(t) == 1201 and rms[0] > 0.5 and rms[t >= 10.0].max() < 0.01
    counts = {m.group(2): int(m.group(1)) for m in re.finditer(r"^\s+(\d+)\s+(/\S+)$", out, re.M)}
    assert counts["/sim/ground_truth"] == 1201
    for agent_id in (1, 2):  # one answer per step, none lost (re-sent steps are answered again)
        recorded, stamps = command_stamps(tmp_path / "run" / "bag", agent_id)
        assert stamps == [k * 10_000_000 for k in range(1200)] and counts[f"/agent_{agent_id}/cmd"] == recorded
    # Process per node gives the ROS-free loop's numbers, guidance included.
    plain = run_scenario(load(resolve("quickstart")))
    np.testing.assert_allclose(plain.formation_error, load_run(tmp_path / "run" / "bag").error, rtol=0, atol=1e-9)
    assert sorted(p.name for p in (tmp_path / "run" / "params").iterdir()) == [
        "agent_1_controller.yaml", "agent_2_controller.yaml", "sim_simulator.yaml"]
    # report and plot compute from the recorded ground truth: compare with the computation above
    report = subprocess.run([sys.executable, "-m", "hetform_bringup.cli", "report", str(tmp_path / "run" / "bag"),
                             "--json"], capture_output=True, text=True, check=True)
    numbers = json.loads(report.stdout)
    for checkpoint in numbers["rms_at"]:
        assert checkpoint["rms_m"] == pytest.approx(rms[np.argmin(np.abs(t - checkpoint["t_s"]))], rel=1e-9)
    assert numbers["settling"]["time_s"] == pytest.approx(t[np.flatnonzero(rms >= 0.1)[-1] + 1])
    assert numbers["final_rms_m"] == pytest.approx(rms[-1], rel=1e-9)
    plots = subprocess.run([sys.executable, "-m", "hetform_bringup.cli", "plot", str(tmp_path / "run" / "bag"),
                            "--out", str(tmp_path / "plots")], capture_output=True, text=True)
    assert plots.returncode == 0, plots.stderr
    for name in ("trajectories.png", "rms_error.png", "agent_error.png"):
        png = (tmp_path / "plots" / name).read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_more_than_24_participants_start_the_agents_once_the_simulator_and_the_recorder_are_in(tmp_path, domain_id):
    """docs/deployment.md#many-processes: 21 followers and the leader's node, with the simulator,
    the recorder and the launcher, are 25 participants, one more than start at once."""
    scenario = tmp_path / "rings_21.yaml"
    assert hetform(["generate", "21", "--out", str(scenario)]) == 0
    proc = _launch([str(scenario), "--duration", "0.1", "--topics", "/sim/ground_truth"], tmp_path, domain_id)
    out = finish(proc, 240)
    assert proc.returncode == 0, out
    assert re.search(r"^25 DDS participants: starting the agents once /sim/simulator and /hetform/recorder joined "
                     r"the graph, after [\d.]+ s", out, re.M), out
    t, _ = rms_series(tmp_path / "run" / "bag")
    assert len(t) == 11


ALLOWED = {
    1: {"/agent_1/motion", "/agent_1/neighbors/agent_0/relative_pose", "/agent_1/neighbors/agent_0/motion"},
    2: {"/agent_2/motion", "/agent_2/neighbors/agent_1/relative_pose", "/agent_2/neighbors/agent_1/motion"},
}


def test_live_graph_premise_then_ctrl_c_leaves_no_child(tmp_path, domain_id, ros_context, executor):
    """No follower subscribes to anything but its own motion and its neighbors' links (no /clock either);
    Ctrl-C then stops every process and leaves a finalised bag whose counts match its messages."""
    from hetform_agent.topics import GROUND_TRUTH_TOPIC
    from hetform_msgs.msg import GroundTruth

    proc = _launch(["quickstart", "--duration", "600"], tmp_path, domain_id)
    try:
        probe = Node("probe", context=ros_context)
        latest = []
        probe.create_subscription(GroundTruth, GROUND_TRUTH_TOPIC, lambda m: latest.append(m.header.stamp.sec), 10)
        executor.add_node(probe)

        def subscriptions(i: int) -> set[str]:
            try:
                return {name for name, _ in probe.get_subscriber_names_and_types_by_node("controller", f"/agent_{i}")}
            except Exception:  # noqa: BLE001 - the node is not discovered yet
                return set()

        for i, allowed in ALLOWED.items():
            assert wait_for(lambda: allowed <= subscriptions(i), 30), subscriptions(i)
            extra = subscriptions(i) - allowed - {"/parameter_events"}
            assert extra == set(), f"agent {i} subscribes to {extra}"
        # The control loop's readers send no acknowledgements; the recorder's are reliable (docs/design.md#qos).
        def readers(topic: str) -> dict[str, ReliabilityPolicy]:
            return {f"{e.node_namespace.rstrip('/')}/{e.node_name}": e.qos_profile.reliability
                    for e in probe.get_subscriptions_info_by_topic(topic)}

        for topic, reader in (("/agent_1/motion", "/agent_1/controller"), ("/agent_2/cmd", "/sim/simulator")):
            expected = {reader: ReliabilityPolicy.BEST_EFFORT, "/hetform/recorder": ReliabilityPolicy.RELIABLE}
            # An endpoint can be discovered before its node's name (_NODE_NAME_UNKNOWN_): wait for both.
            assert wait_for(lambda: readers(topic) == expected, 30), readers(topic)
        children = _children(proc.pid)
        assert len(children) >= 3 and all(process_exists(c) for c in children)
        assert wait_for(lambda: latest and latest[-1] >= 1, 60), "the run did not get under way"
        # Lockstep too: once under way, the recorder yields the cores to the control loop, every one
        # of its threads (docs/realtime.md#recording).
        own = os.nice(0)
        modules = {c: _cmdline(c).split(" -m ")[1].split()[0] for c in children if " -m " in _cmdline(c)}
        recorder = next(c for c, module in modules.items() if module == "hetform_bringup.recorder")
        assert wait_for(lambda: thread_niceness(recorder) == {min(19, own + RECORDER_NICENESS)}, 10), \
            thread_niceness(recorder)
        nice: dict[str, set[int | None]] = {}
        for child, module in modules.items():
            nice.setdefault(module, set()).add(niceness(child))
        assert nice == {"hetform_bringup.recorder": {min(19, own + RECORDER_NICENESS)}, "hetform_sim.node": {own},
                        "hetform_agent.node": {own}}, nice
        assert len(os.listdir(f"/proc/{recorder}/task")) > 1  # its DDS threads are among those niced
    finally:
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, out
    assert "interrupted (SIGINT)" in out
    assert wait_for(lambda: not any(process_exists(c) for c in children), 10), \
        [(c, _cmdline(c)) for c in children if process_exists(c)]
    from rosbags.highlevel import AnyReader
    metadata = yaml.safe_load((tmp_path / "run" / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with AnyReader([tmp_path / "run" / "bag"]) as reader:
        read = {}
        for connection, _, _ in reader.messages():
            read[connection.topic] = read.get(connection.topic, 0) + 1
    listed = {e["topic_metadata"]["name"]: e["message_count"] for e in metadata["topics_with_message_count"]}
    assert read == {topic: n for topic, n in listed.items() if n} and read["/sim/ground_truth"] > 10


def test_a_killed_agent_is_reported_and_the_others_continue(tmp_path, domain_id, ros_context, executor):
    from hetform_agent.topics import GROUND_TRUTH_TOPIC
    from hetform_msgs.msg import GroundTruth

    probe = Node("probe", context=ros_context)
    latest = []
    probe.create_subscription(GroundTruth, GROUND_TRUTH_TOPIC, lambda m: latest.append(m.header.stamp.sec), 10)
    executor.add_node(probe)
    proc = _launch(["quickstart", "--duration", "6"], tmp_path, domain_id)
    try:
        def agent_2() -> list[int]:
            return [c for c in _children(proc.pid) if "id:=2 " in _cmdline(c)]

        assert wait_for(lambda: agent_2() and latest and latest[-1] >= 2, 60), "the run did not get under way"
        os.kill(agent_2()[0], signal.SIGKILL)
        out, _ = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 4, out
    assert re.search(r"error: agent_2 died \(killed by SIGKILL\) at t = [\d.]+ s", out), out
    counts = {m.group(2): int(m.group(1)) for m in re.finditer(r"^\s+(\d+)\s+(/\S+)$", out, re.M)}
    assert counts["/sim/ground_truth"] == 601  # the others went on
    recorded, stamps = command_stamps(tmp_path / "run" / "bag", 1)
    assert stamps == [k * 10_000_000 for k in range(600)] and counts["/agent_1/cmd"] == recorded
    assert 200 <= len(command_stamps(tmp_path / "run" / "bag", 2)[1]) < 600


def test_bad_scenario_is_one_line_per_problem_and_exit_1(tmp_path, capfd):
    bad = tmp_path / "bad.yaml"
    bad.write_text(resolve("quickstart").read_text() + "\ntiming: {duration_s: -1}\n")
    assert hetform(["run", str(bad), "--run-dir", str(tmp_path / "run")]) == 1
    err = capfd.readouterr().err
    assert "Traceback" not in err and err.strip()
    assert not (tmp_path / "run").exists()


def test_law_25_divergence_is_reported(tmp_path, domain_id, capfd):
    """docs/design.md#law-25: the paper's law (25) as written diverges; the run says so in one line."""
    scenario = tmp_path / "paper_law.yaml"
    scenario.write_text(resolve("example2_triangle").read_text() + "\nlinear_law: paper\n")
    code = hetform(["run", str(scenario), "--in-process", "--duration", "5", "--no-record",
                    "--run-dir", str(tmp_path / "run"), "--domain", str(domain_id)])
    out = capfd.readouterr().out
    assert code == 3, out
    assert re.search(r"error: diverged: agent \d+ at t = \d+\.\d{3} s", out), out
