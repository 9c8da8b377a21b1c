"""`hetform run --hosts N`: the same graph over emulated hosts (network namespaces on a bridge).

Every DDS participant of these runs, the test's own probes included, lives in a namespace the
run creates (``netns_probe.py`` is started inside one); nothing here joins the test's own
localhost domain.
"""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from hetform_bringup import hosts
from hetform_bringup.bag import BagReader
from hetform_bringup.latency import LatencyStats, bag_latencies
from hetform_bringup.processes import descendants, process_exists
from hetform_bringup.scenario import resolve
from hetform_bringup.testing import wait_for
from launched import command_stamps, still_running

pytestmark = [pytest.mark.slow, pytest.mark.timeout(400),
              pytest.mark.skipif(hosts.unavailable_reason() is not None, reason=hosts.unavailable_reason() or "")]

PROBE = Path(__file__).with_name("netns_probe.py")
HOST_LINE = re.compile(r"^host ([A-Z]) \((\S+), ([\d.]+)\): (.*)$")
COUNT_LINE = re.compile(r"^\s+(\d+)\s+(/\S+)$", re.M)
EXAMPLE2_NEIGHBORS = {1: [0], 2: [1], 3: [1, 4], 4: [0], 5: [4]}


class Run:
    """A ``hetform run`` subprocess whose output is collected by a thread (host lines come first)."""

    def __init__(self, args: list[str], run_dir: Path, domain_id: int) -> None:
        self.domain_id = domain_id
        self.run_dir = run_dir
        self.proc = subprocess.Popen([sys.executable, "-m", "hetform_bringup.cli", "run", *args, "--domain",
                                      str(domain_id), "--run-dir", str(run_dir)], stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, cwd=run_dir.parent)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=lambda: self.lines.extend(iter(self.proc.stdout.readline, "")))
        self._reader.start()

    @property
    def hosts(self) -> dict[str, tuple[str, str, list[str]]]:
        """letter -> (namespace, address, nodes), from the launcher's host lines."""
        return {m.group(1): (m.group(2), m.group(3), m.group(4).split(", "))
                for m in map(HOST_LINE.match, list(self.lines)) if m}

    def finish(self, timeout_s: float = 240) -> tuple[int, str]:
        """Wait for the end; (exit code, whole output)."""
        try:
            self.proc.wait(timeout=timeout_s)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
            self._reader.join(10)
        return self.proc.returncode, "".join(self.lines)

    def probe(self, letter: str, *args: str) -> subprocess.CompletedProcess:
        """``netns_probe.py ARGS`` as a participant on host ``letter``."""
        netns = self.hosts[letter][0]
        return subprocess.run(["ip", "netns", "exec", netns, "env", "FASTDDS_BUILTIN_TRANSPORTS=UDPv4",
                               "ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET", "ROS_STATIC_PEERS=",
                               f"ROS_DOMAIN_ID={self.domain_id}", sys.executable, str(PROBE), *args],
                              capture_output=True, text=True, timeout=150)


def _counts(out: str) -> dict[str, int]:
    return {m.group(2): int(m.group(1)) for m in COUNT_LINE.finditer(out)}


def _bag_bytes(bag: Path) -> dict[str, list[bytes]]:
    with BagReader(bag) as reader:
        out: dict[str, list[bytes]] = {}
        for m in reader.messages():
            out.setdefault(m.topic, []).append(m.data)
    return out


def _netns_pids(netns: str) -> list[int]:
    done = subprocess.run(["ip", "netns", "pids", netns], capture_output=True, text=True)
    return [int(p) for p in done.stdout.split()]


def _root_links() -> list[str]:
    links = json.loads(subprocess.run(["ip", "-j", "link"], capture_output=True, text=True, check=True).stdout)
    return sorted(link["ifname"] for link in links)


def _summary(out: str) -> list[str]:
    keep = ("RMS formation error", "settling time", "max RMS error")
    return [line for line in out.splitlines() if line.startswith(keep)]


def test_example2_lockstep_over_three_hosts_records_bit_identical_bags(tmp_path, domain_id):
    """Simulator and recorder on A, agents 1-3 on B and 4-5 on C: the recorded /sim/ground_truth
    is byte for byte the single-host run's, every other topic carries the same messages, the
    summary is the same, and the data did cross the emulated network."""
    args = ["example2_triangle", "--duration", "3"]
    one_code, one_out = Run(args, tmp_path / "one", domain_id).finish()
    assert one_code == 0, one_out
    run = Run([*args, "--hosts", "3"], tmp_path / "three", domain_id)
    code, out = run.finish()
    assert code == 0, out
    assert {k: v[2] for k, v in run.hosts.items()} == {
        "A": ["sim", "recorder", "launcher"], "B": ["agent_1", "agent_2", "agent_3"], "C": ["agent_4", "agent_5"]}
    one, three = _bag_bytes(tmp_path / "one" / "bag"), _bag_bytes(tmp_path / "three" / "bag")
    assert len(one["/sim/ground_truth"]) == 301 and len(dict.fromkeys(one["/agent_3/cmd"])) == 300
    assert three["/sim/ground_truth"] == one["/sim/ground_truth"]
    # Every other topic carries the same messages too; how often the simulator re-sends a step
    # that is still open (and an agent its cached answer) depends on timing, so re-sends, which
    # repeat a message byte for byte, are set aside. /sim/run_stats is the simulator's wall-clock
    # account of the run (real-time factor, latencies), so only its presence is compared.
    assert sorted(three) == sorted(one)
    assert len(three.pop("/sim/run_stats")) == len(one.pop("/sim/run_stats")) == 1
    for topic in one:
        assert list(dict.fromkeys(three[topic])) == list(dict.fromkeys(one[topic])), topic
    assert len(_summary(out)) == 3 and _summary(out) == _summary(one_out)
    assert _counts(out)["/sim/ground_truth"] == _counts(one_out)["/sim/ground_truth"] == 301
    sent = {m.group(1): float(m.group(2)) for m in re.finditer(r"^host ([A-C]): sent ([\d.]+) MB", out, re.M)}
    assert set(sent) == {"A", "B", "C"} and min(sent.values()) > 0.1, sent
    assert not any(name.startswith(hosts.NETNS_PREFIX) and name.split("-")[1] == str(run.proc.pid)
                   for name in hosts.list_namespaces())


def test_realtime_over_hosts_reports_its_latency_next_to_one_host(tmp_path, domain_id):
    """Sensor-to-command latency (``latency.py``) of a realtime run on one host and on three."""
    topics = ["/sim/ground_truth"] + [f"/agent_{i}/{kind}" for i in (1, 2) for kind in ("motion", "cmd")]
    args = ["quickstart", "--realtime", "--duration", "4", "--topics", *topics]
    figures: dict[str, LatencyStats] = {}
    summary_lines: dict[str, list[str]] = {}
    for label, extra in (("one host", []), ("three hosts", ["--hosts", "3"])):
        code, out = Run([*args, *extra], tmp_path / label.replace(" ", "_"), domain_id).finish()
        assert code == 0, out
        latencies = bag_latencies(tmp_path / label.replace(" ", "_") / "bag")
        assert sorted(latencies) == [1, 2]
        for i, x in latencies.items():
            stats = LatencyStats.of(x)
            # One kernel clock: no command may precede the sample it answers.
            assert stats.count > 100 and stats.negative == 0 and 0 < stats.p50_s <= stats.p99_s <= stats.max_s
        figures[label] = LatencyStats.of(sum((list(x) for x in latencies.values()), []))
        # The simulator's own latency figures, where the run summary and `hetform report` have them.
        report = subprocess.run([sys.executable, "-m", "hetform_bringup.cli", "report",
                                 str(tmp_path / label.replace(" ", "_") / "bag")], capture_output=True, text=True)
        assert report.returncode == 0, report.stderr
        summary_lines[label] = [line for line in (out + report.stdout).splitlines() if "latency" in line.lower()]
    for label, stats in figures.items():
        print(stats.line(f"{label}, sensor-to-command"))
        for line in summary_lines[label]:
            print(f"{label}, run summary or report: {line}")


def test_graph_premise_holds_across_hosts_and_sigterm_removes_everything(tmp_path, domain_id):
    """Seen from host C: every follower subscribes only to its own and its neighbors' topics.
    Every node runs in its host's namespace, the root namespace is untouched, and SIGTERM
    stops every process and removes every namespace."""
    root_before = _root_links()
    run = Run(["example2_triangle", "--hosts", "3", "--duration", "600", "--no-record"], tmp_path / "run", domain_id)
    try:
        assert wait_for(lambda: len(run.hosts) == 3, 60), run.lines
        graph = run.probe("C", "graph", *map(str, EXAMPLE2_NEIGHBORS))
        assert graph.returncode == 0, graph.stderr[-2000:]
        seen = {int(k): set(v) for k, v in json.loads(graph.stdout.splitlines()[-1]).items()}
        for i, neighbors in EXAMPLE2_NEIGHBORS.items():
            allowed = {f"/agent_{i}/motion"} | {
                f"/agent_{i}/neighbors/agent_{j}/{kind}" for j in neighbors for kind in ("relative_pose", "motion")}
            assert seen[i] == allowed, (i, seen[i] ^ allowed)
        pids = {letter: set(_netns_pids(netns)) for letter, (netns, _, _) in run.hosts.items()}
        assert run.proc.pid in pids["A"]  # the launcher's watch is a participant on host A
        children = descendants(run.proc.pid)
        assert len(children) == 6  # the simulator and five agents, each in its own host's namespace
        for pid in children:
            cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
            host = "A" if b"hetform_sim.node" in cmdline else (
                "B" if int(cmdline[cmdline.index(b"-p") + 1].removeprefix(b"id:=")) <= 3 else "C")
            assert pid in pids[host], (pid, host, cmdline)
        # FASTDDS_BUILTIN_TRANSPORTS=UDPv4 is honoured: no participant maps a Fast DDS shared-memory
        # segment (a single-host run's nodes each map several /dev/shm/fastrtps_* files).
        for pid in [run.proc.pid, *children]:
            maps = Path(f"/proc/{pid}/maps").read_text()
            assert "/dev/shm/fastrtps" not in maps, pid
        assert _root_links() == root_before
    finally:
        run.proc.send_signal(signal.SIGTERM)
        code, out = run.finish(90)
    assert code == 130, out
    assert "interrupted (SIGTERM)" in out
    assert wait_for(lambda: not any(process_exists(c) for c in children), 10)
    assert not set(ns for ns, _, _ in run.hosts.values()) & set(hosts.list_namespaces())
    assert _root_links() == root_before


def test_killing_host_c_is_handled_like_agent_deaths(tmp_path, domain_id):
    """Host C (agents 4 and 5) loses every process at t >= 2 s: the run goes on to its end and
    names both deaths; the agents on host B answer every step."""
    run = Run(["example2_triangle", "--hosts", "3", "--duration", "5", "--topics", "/sim/ground_truth",
               "/agent_1/cmd", "/agent_3/cmd", "/agent_4/cmd"], tmp_path / "run", domain_id)
    try:
        assert wait_for(lambda: len(run.hosts) == 3, 60), run.lines
        assert run.probe("A", "until", "2.0").returncode == 0, "the run did not get under way"
        victims = _netns_pids(run.hosts["C"][0])
        assert len(victims) == 2
        for pid in victims:
            os.kill(pid, signal.SIGKILL)
    finally:
        code, out = run.finish()
    assert code == 4, out
    for agent in (4, 5):
        assert re.search(rf"agent[_ ]{agent} died", out), out
    counts = _counts(out)
    assert counts["/sim/ground_truth"] == 501
    for agent_id in (1, 3):
        recorded, stamps = command_stamps(tmp_path / "run" / "bag", agent_id)
        assert stamps == [k * 10_000_000 for k in range(500)] and counts[f"/agent_{agent_id}/cmd"] == recorded
    assert 150 <= len(command_stamps(tmp_path / "run" / "bag", 4)[1]) < 500


def test_a_sigkilled_launcher_leaves_no_process_and_its_namespaces_go_at_the_next_start(tmp_path, domain_id):
    run = Run(["quickstart", "--hosts", "3", "--duration", "600", "--no-record"], tmp_path / "run", domain_id)
    try:
        assert wait_for(lambda: len(run.hosts) == 3, 60), run.lines
        assert run.probe("A", "until", "0.5").returncode == 0, "the run did not get under way"
        namespaces = [ns for ns, _, _ in run.hosts.values()]
        children = descendants(run.proc.pid)
        assert len(children) == 3
        run.proc.kill()
    finally:
        run.finish(30)
    # PR_SET_PDEATHSIG: the nodes die with the launcher; its namespaces stay until the next start.
    assert wait_for(lambda: not any(process_exists(c) for c in children), 15), still_running(children)
    assert all(_netns_pids(ns) == [] for ns in namespaces)
    prefix = namespaces[0].rsplit("-", 1)[0]
    mine = sorted(ns for ns in hosts.list_namespaces() if ns.startswith(prefix + "-"))
    assert mine == sorted(namespaces + [prefix + "-br"])
    assert set(mine) <= set(hosts.remove_stale())
    assert not set(mine) & set(hosts.list_namespaces())


def test_static_peers_without_multicast(tmp_path, domain_id):
    """``--discovery static``: no multicast route anywhere, discovery through ROS_STATIC_PEERS only."""
    run = Run(["quickstart", "--hosts", "3", "--discovery", "static", "--duration", "3", "--topics",
               "/sim/ground_truth", "/agent_2/cmd"], tmp_path / "run", domain_id)
    code, out = run.finish()
    assert code == 0, out
    counts = _counts(out)
    assert set(counts) == {"/sim/ground_truth", "/agent_2/cmd"} and counts["/sim/ground_truth"] == 301
    # One answer per step, none lost; a step re-sent to repair a loss is answered again (once 301 in CI).
    recorded, stamps = command_stamps(tmp_path / "run" / "bag", 2)
    assert stamps == [k * 10_000_000 for k in range(300)] and counts["/agent_2/cmd"] == recorded


def test_deployment_by_hand_one_node_command_per_host(tmp_path, domain_id):
    """docs/deployment.md's commands, one `hetform node` per host, no launcher: the recorder on
    host A gets the same ground truth as an in-process run of the same scenario, and the nodes'
    generated parameter files go with them."""
    scenario = tmp_path / "short.yaml"
    scenario.write_text(re.sub(r"duration_s: [\d.]+", "duration_s: 3.0", resolve("quickstart").read_text()))
    code = subprocess.run([sys.executable, "-m", "hetform_bringup.cli", "run", str(scenario), "--in-process",
                           "--topics", "/sim/ground_truth", "--run-dir", str(tmp_path / "ref"), "--domain",
                           str(domain_id)], capture_output=True, text=True)
    assert code.returncode == 0, code.stdout + code.stderr
    node = [sys.executable, "-m", "hetform_bringup.cli", "node"]
    plan = hosts.plan_hosts(3, ["agent_1", "agent_2"])
    (tmp_path / "tmp").mkdir()
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), TMPDIR=str(tmp_path / "tmp"))
    with hosts.emulated_network(plan):
        procs = {name: subprocess.Popen(plan.wrap(name, node + argv), env=env, stdout=subprocess.PIPE,
                                        stderr=subprocess.STDOUT, text=True)
                 for name, argv in (
                     ("recorder", ["recorder", "--scenario", str(scenario), "--bag", str(tmp_path / "bag"),
                                   "--topic", "/sim/ground_truth:hetform_msgs/msg/GroundTruth"]),
                     ("agent_1", ["agent", "--scenario", str(scenario), "--id", "1"]),
                     ("agent_2", ["agent", "--scenario", str(scenario), "--id", "2"]),
                     ("sim", ["sim", "--scenario", str(scenario)]))}
        try:
            assert procs["sim"].wait(timeout=180) == 0, procs["sim"].communicate()[0]
            for name in ("agent_1", "agent_2", "recorder"):
                procs[name].send_signal(signal.SIGINT)
                procs[name].wait(timeout=30)
        finally:
            for proc in procs.values():
                if proc.poll() is None:
                    proc.kill()
    recorded = _bag_bytes(tmp_path / "bag")["/sim/ground_truth"]
    assert recorded == _bag_bytes(tmp_path / "ref" / "bag")["/sim/ground_truth"] and len(recorded) == 301
    assert not list((tmp_path / "tmp").iterdir())


def test_ctrl_c_and_a_failed_run_remove_every_namespace(tmp_path, domain_id):
    """SIGINT (Ctrl-C) mid-run and a run that ends with an error (law (25) diverges) leave no
    namespace and no process behind."""
    run = Run(["quickstart", "--hosts", "2", "--duration", "600", "--no-record"], tmp_path / "int", domain_id)
    try:
        assert wait_for(lambda: len(run.hosts) == 2, 60), run.lines
        assert run.probe("A", "until", "0.5").returncode == 0, "the run did not get under way"
        children = descendants(run.proc.pid)
        run.proc.send_signal(signal.SIGINT)
    finally:
        code, out = run.finish(90)
    assert code == 130 and "interrupted (SIGINT)" in out, out
    assert wait_for(lambda: not any(process_exists(c) for c in children), 10)
    assert not {ns for ns, _, _ in run.hosts.values()} & set(hosts.list_namespaces())
    diverging = tmp_path / "paper_law.yaml"
    diverging.write_text(resolve("example2_triangle").read_text() + "\nlinear_law: paper\n")
    failed = Run([str(diverging), "--hosts", "2", "--duration", "5", "--no-record"], tmp_path / "err", domain_id)
    code, out = failed.finish()
    assert code == 3 and re.search(r"error: simulator ended with exit code 3: .*diverged: agent \d+", out), out
    assert len(failed.hosts) == 2
    assert not {ns for ns, _, _ in failed.hosts.values()} & set(hosts.list_namespaces())
