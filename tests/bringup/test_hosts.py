"""Emulated hosts: the plan (pure), then the namespaces themselves (root only)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap

import pytest

from hetform_bringup import hosts
from hetform_bringup.hosts import HostError, plan_hosts, stale_namespaces

AGENTS = [f"agent_{i}" for i in range(1, 6)]


def test_host_a_runs_sim_recorder_launcher_and_the_agents_are_split_in_blocks():
    plan = plan_hosts(3, AGENTS, prefix="hetform-1-2-3")
    assert [(h.letter, h.netns, h.address, h.nodes) for h in plan.hosts] == [
        ("A", "hetform-1-2-3-a", "10.213.0.1", ("sim", "recorder", "launcher")),
        ("B", "hetform-1-2-3-b", "10.213.0.2", ("agent_1", "agent_2", "agent_3")),
        ("C", "hetform-1-2-3-c", "10.213.0.3", ("agent_4", "agent_5"))]
    assert plan.bridge_netns == "hetform-1-2-3-br"
    assert plan.namespaces == ["hetform-1-2-3-a", "hetform-1-2-3-b", "hetform-1-2-3-c", "hetform-1-2-3-br"]
    assert plan.host_of("agent_4").letter == "C" and plan.host_of("launcher").letter == "A"
    one = plan_hosts(1, AGENTS, prefix="p", host_a_nodes=("sim", "launcher"))
    assert one.hosts[0].nodes == ("sim", "launcher", *AGENTS)
    six = plan_hosts(6, AGENTS, prefix="p")
    assert [h.nodes for h in six.hosts[1:]] == [(a,) for a in AGENTS]


def test_bad_host_counts_and_modes_are_one_line_errors():
    with pytest.raises(HostError, match=r"^--hosts must be 1\.\.6 for 5 agent node\(s\), got 7$"):
        plan_hosts(7, AGENTS, prefix="p")
    with pytest.raises(HostError, match=r"^--hosts must be 1\.\.6 for 5 agent node\(s\), got 0$"):
        plan_hosts(0, AGENTS, prefix="p")
    with pytest.raises(HostError, match=r"^--discovery must be one of multicast, static, got 'zeroconf'$"):
        plan_hosts(2, AGENTS, discovery="zeroconf", prefix="p")
    with pytest.raises(HostError, match=r"^subnet 8\.8\.8\.0/24 must be private with room for 2 hosts$"):
        plan_hosts(2, AGENTS, prefix="p", subnet="8.8.8.0/24")
    with pytest.raises(HostError, match=r"^no emulated host runs agent_9$"):
        plan_hosts(2, AGENTS, prefix="p").host_of("agent_9")


def test_environment_forces_udp_and_sets_the_discovery_of_the_mode():
    multicast = plan_hosts(3, AGENTS, prefix="p")
    assert multicast.environment(multicast.hosts[1]) == {
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "ROS_STATIC_PEERS": ""}
    static = plan_hosts(3, AGENTS, prefix="p", discovery="static")
    assert static.environment(static.hosts[1]) == {
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "ROS_STATIC_PEERS": "10.213.0.1;10.213.0.3"}
    assert static.wrap("agent_4", ["python", "-m", "x"]) == [
        "ip", "netns", "exec", "p-c", "env", "FASTDDS_BUILTIN_TRANSPORTS=UDPv4",
        "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST", "ROS_STATIC_PEERS=10.213.0.1;10.213.0.2", "python", "-m", "x"]


def test_setup_touches_only_the_run_namespaces_and_multicast_routes_only_in_multicast_mode():
    for discovery in hosts.DISCOVERY_MODES:
        plan = plan_hosts(3, AGENTS, prefix="p", discovery=discovery)
        own = set(plan.namespaces)
        for argv in plan.setup_commands():
            assert argv[0] == "ip"
            if argv[1] == "-n":
                target = argv[2]
            else:
                assert argv[1:3] in (["netns", "add"], ["netns", "exec"]), argv
                target = argv[3]
            assert target in own, argv
            if "peer" in argv:  # the other end of a veth goes straight into its host's namespace
                assert argv[-2] == "netns" and argv[-1] in own
        routes = [argv for argv in plan.setup_commands() if "route" in argv]
        assert len(routes) == (3 if discovery == "multicast" else 0)
        assert all(argv[-4:] == ["add", "224.0.0.0/4", "dev", "eth0"] for argv in routes)


def test_stale_namespaces_are_those_whose_launcher_is_gone():
    alive = {100: 555}
    names = ["hetform-100-555-1-a", "hetform-100-555-1-br", "hetform-100-999-2-a", "hetform-200-7-1-b",
             "someone-else", "hetform-x"]
    assert stale_namespaces(names, lambda pid: alive.get(pid, 0)) == ["hetform-100-999-2-a", "hetform-200-7-1-b"]
    me = hosts.run_prefix()
    assert stale_namespaces([f"{me}-a"]) == []  # this process is running
    assert me.startswith(f"hetform-{os.getpid()}-{hosts.process_start_ticks(os.getpid())}-")
    assert me != hosts.run_prefix()  # two runs of one launcher never share names


# -- the namespaces themselves ----------------------------------------------------------------

needs_namespaces = pytest.mark.skipif(hosts.unavailable_reason() is not None,
                                      reason=hosts.unavailable_reason() or "")


def _ip_json(*args: str) -> list:
    return json.loads(subprocess.run(["ip", "-j", *args], capture_output=True, text=True, check=True).stdout)


def _root_view() -> tuple:
    return (sorted(link["ifname"] for link in _ip_json("link")),
            sorted((a["ifname"], i["local"]) for a in _ip_json("addr") for i in a.get("addr_info", [])),
            sorted(json.dumps(r, sort_keys=True) for r in _ip_json("route")))


MULTICAST_PROBE = textwrap.dedent("""
    import socket, sys
    role, group, port = sys.argv[1], "239.255.0.1", 7400
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    if role == "listen":
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("", port))
        membership = socket.inet_aton(group) + socket.inet_aton(sys.argv[2])
        s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, membership)
        s.settimeout(5)
        print("ready", flush=True)
        print(s.recvfrom(100)[0].decode(), flush=True)
    else:
        try:
            s.sendto(b"hello", (group, port))
            print("sent")
        except OSError as exc:
            print(exc.strerror)
""")


@pytest.mark.slow
@needs_namespaces
def test_namespaces_are_created_wired_and_removed_without_touching_the_root_namespace():
    before = _root_view()
    plan = plan_hosts(3, AGENTS)
    with hosts.emulated_network(plan):
        assert set(plan.namespaces) <= set(hosts.list_namespaces())
        assert _root_view() == before
        links = {link["ifname"]: link for link in _ip_json("-n", plan.bridge_netns, "link")}
        assert {"br0", "vA", "vB", "vC"} <= set(links) and links["vB"]["master"] == "br0"
        for host in plan.hosts:
            addrs = {(a["ifname"], i["local"]) for a in _ip_json("-n", host.netns, "addr")
                     for i in a.get("addr_info", [])}
            assert addrs == {("lo", "127.0.0.1"), ("eth0", host.address)}  # no IPv6, nothing else
            assert [r["dst"] for r in _ip_json("-n", host.netns, "route")] == ["10.213.0.0/24", "224.0.0.0/4"]
        ping = subprocess.run(["ip", "netns", "exec", plan.hosts[1].netns, sys.executable, "-c",
                               "import socket; s = socket.create_connection(('10.213.0.3', 9), 2)"],
                              capture_output=True, text=True)
        assert "Connection refused" in ping.stderr  # host C answered (RST): B reaches C over the bridge
        # Multicast from B reaches C through the bridge.
        c = plan.hosts[2]
        listener = subprocess.Popen(["ip", "netns", "exec", c.netns, sys.executable, "-c", MULTICAST_PROBE,
                                     "listen", c.address], stdout=subprocess.PIPE, text=True)
        assert listener.stdout.readline().strip() == "ready"
        sent = subprocess.run(["ip", "netns", "exec", plan.hosts[1].netns, sys.executable, "-c", MULTICAST_PROBE,
                               "send"], capture_output=True, text=True)
        assert sent.stdout.strip() == "sent"
        assert listener.communicate(timeout=10)[0].strip() == "hello"
    assert not set(plan.namespaces) & set(hosts.list_namespaces())
    assert _root_view() == before


@pytest.mark.slow
@needs_namespaces
def test_static_mode_has_no_multicast_route_so_multicast_cannot_be_sent():
    plan = plan_hosts(2, AGENTS, discovery="static")
    with hosts.emulated_network(plan):
        sent = subprocess.run(["ip", "netns", "exec", plan.hosts[1].netns, sys.executable, "-c", MULTICAST_PROBE,
                               "send"], capture_output=True, text=True)
        assert sent.stdout.strip() == "Network is unreachable"
    assert not set(plan.namespaces) & set(hosts.list_namespaces())


@pytest.mark.slow
@needs_namespaces
def test_a_failed_setup_leaves_nothing_and_the_launcher_thread_returns_to_its_namespace():
    plan = plan_hosts(2, AGENTS)
    taken = plan.hosts[1].netns
    subprocess.run(["ip", "netns", "add", taken], check=True)
    try:
        with pytest.raises(HostError, match=rf"^ip netns add {taken}: Cannot create namespace file"):
            with hosts.emulated_network(plan):
                pass
        assert hosts.list_namespaces().count(taken) == 1
        assert plan.hosts[0].netns not in hosts.list_namespaces() and plan.bridge_netns not in hosts.list_namespaces()
    finally:
        subprocess.run(["ip", "netns", "del", taken], check=True)
    root = os.readlink("/proc/thread-self/ns/net")
    with hosts.emulated_network(plan):
        with hosts.entered(plan, plan.hosts[0]):
            assert os.readlink("/proc/thread-self/ns/net") != root
            assert os.environ["FASTDDS_BUILTIN_TRANSPORTS"] == "UDPv4"
        assert os.readlink("/proc/thread-self/ns/net") == root
    assert "FASTDDS_BUILTIN_TRANSPORTS" not in os.environ


@pytest.mark.slow
@needs_namespaces
def test_namespaces_of_a_dead_launcher_are_removed_at_the_next_start():
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)
    stale = plan_hosts(2, AGENTS, prefix=f"hetform-{pid}-1-1")
    for argv in stale.setup_commands():
        subprocess.run(argv, check=True)
    sleeper = subprocess.Popen(["ip", "netns", "exec", stale.hosts[1].netns, "sleep", "600"])
    try:
        plan = plan_hosts(2, AGENTS)
        with hosts.emulated_network(plan):
            assert not set(stale.namespaces) & set(hosts.list_namespaces())
        assert sleeper.wait(timeout=10) == -9  # what still ran in a stale namespace is killed
    finally:
        if sleeper.poll() is None:
            sleeper.kill()
        hosts.remove(stale)


def test_run_options_are_checked_with_one_line_errors(tmp_path, capfd):
    from hetform_bringup.cli import main as hetform
    assert hetform(["run", "quickstart", "--hosts", "3", "--in-process", "--run-dir", str(tmp_path / "a")]) == 1
    assert capfd.readouterr().err == ("error: --hosts runs one process per node; it cannot be combined with "
                                      "--in-process\n")
    assert hetform(["run", "quickstart", "--discovery", "static", "--run-dir", str(tmp_path / "b")]) == 1
    assert capfd.readouterr().err == "error: --discovery applies to emulated hosts only; add --hosts N\n"
    assert hetform(["run", "quickstart", "--hosts", "4", "--run-dir", str(tmp_path / "c")]) == 1
    printed = capfd.readouterr()
    assert printed.err == "error: --hosts must be 1..3 for 2 agent node(s), got 4\n"
    assert printed.out == ""  # refused before the run's first line
    assert hetform(["run", "quickstart", "--hosts", "2", "--discovery", "zeroconf",
                    "--run-dir", str(tmp_path / "d")]) == 1
    assert capfd.readouterr() == ("", "error: --discovery must be one of multicast, static, got 'zeroconf'\n")


@pytest.mark.slow
@needs_namespaces
def test_ctrl_c_while_the_network_is_built_is_held_until_it_is_complete_then_removes_it(monkeypatch):
    plan = plan_hosts(3, AGENTS)
    commands, real_ip = [], hosts._ip

    def ip_then_ctrl_c(argv, check=True):
        commands.append(argv)
        if len(commands) == 5:  # mid-build: the bridge exists, host A does not yet
            os.kill(os.getpid(), signal.SIGINT)
        return real_ip(argv, check)

    monkeypatch.setattr(hosts, "_ip", ip_then_ctrl_c)
    # A background job (e.g. `make test &` from a script) inherits SIGINT ignored; Ctrl-C means the default.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            with hosts.emulated_network(plan):
                pytest.fail("the body must not run after an interrupt")
    finally:
        signal.signal(signal.SIGINT, previous)
    built = [argv for argv in commands if argv in plan.setup_commands()]
    assert built == plan.setup_commands()  # the build was completed, not cut short
    assert not set(plan.namespaces) & set(hosts.list_namespaces())
