"""Emulated hosts: a run's nodes spread over Linux network namespaces joined by a bridge.

Layout of a run with N hosts; every name starts with the run's prefix
``hetform-<launcher pid>-<its start time>-<counter>``, so concurrent runs never collide:

- ``<prefix>-br``: the switch. It holds the bridge ``br0`` and one veth end per host
  (``vA``, ``vB``, ...) and has no address at all.
- ``<prefix>-a``, ``<prefix>-b``, ...: one namespace per host, with ``lo`` up and ``eth0``
  (the other veth end) holding the host's address in a private subnet (default
  ``10.213.0.0/24``, host A ``.1``). With ``multicast`` discovery ``eth0`` also carries the
  route ``224.0.0.0/4`` that multicast discovery needs; with ``static`` discovery there is no
  multicast route, so only unicast to the ``ROS_STATIC_PEERS`` can work.

Nothing is created in the root namespace and no host namespace has a route off the subnet,
so no packet (multicast included) can reach the machine's real interfaces. Deleting the
namespaces removes the veths and the bridge with them. Host A runs the simulator, the
recorder and the launcher's own watch (the launcher's main thread enters A's namespace for
the run, see :func:`entered`); the agents are split over hosts B, C, ... in contiguous
blocks. Every DDS participant uses UDPv4 only (``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``):
Fast DDS's shared-memory transport would otherwise carry the data between processes of one
machine past the emulated network. The deployment guide is ``docs/deployment.md``.

A SIGKILLed launcher cannot remove its namespaces (its children die with it, by
``PR_SET_PDEATHSIG``); the next multi-host run removes every ``hetform-`` namespace whose
launcher no longer runs (:func:`stale_namespaces`).
"""
from __future__ import annotations

import contextlib
import ctypes
import ipaddress
import json
import os
import re
import shutil
import signal
import string
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator, Sequence

from .processes import stat_fields

NETNS_PREFIX = "hetform-"
NETNS_DIR = Path("/run/netns")
DEFAULT_SUBNET = "10.213.0.0/24"
DISCOVERY_MODES = ("multicast", "static")
HOST_A_NODES = ("sim", "recorder", "launcher")
"""What runs on host A; the agent nodes (``agent_<i>``) go to the other hosts."""
MULTICAST_ROUTE = "224.0.0.0/4"
_CLONE_NEWNET = 0x40000000
_NAME = re.compile(rf"^{re.escape(NETNS_PREFIX)}(\d+)-(\d+)-\d+-[a-z]+$")
_counter = iter(range(1, 1 << 30))


class HostError(Exception):
    """Emulated hosts cannot be planned or created; the message is one line."""


@dataclass(frozen=True)
class Host:
    """One emulated host: its letter, namespace, address and the nodes it runs."""

    letter: str
    netns: str
    address: str
    nodes: tuple[str, ...]

    @property
    def veth(self) -> str:
        """Name of the host's veth end in the bridge namespace."""
        return f"v{self.letter}"


@dataclass(frozen=True)
class HostPlan:
    """Where every node of a run lives and how the hosts are wired (no side effects)."""

    prefix: str
    bridge_netns: str
    hosts: tuple[Host, ...]
    prefix_len: int
    discovery: str

    def host_of(self, node: str) -> Host:
        """The host that runs ``node`` (``sim``, ``recorder``, ``launcher`` or ``agent_<i>``).

        :raises HostError: no host runs it.
        """
        for host in self.hosts:
            if node in host.nodes:
                return host
        raise HostError(f"no emulated host runs {node}")

    def environment(self, host: Host) -> dict[str, str]:
        """The ROS and Fast DDS variables of every participant on ``host``."""
        env = {"FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
        if self.discovery == "multicast":
            env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET"
            env["ROS_STATIC_PEERS"] = ""
        else:
            # LOCALHOST + static peers on both sides discover each other across hosts, and
            # never multicast (the Jazzy discovery table, docs/deployment.md).
            env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
            env["ROS_STATIC_PEERS"] = ";".join(h.address for h in self.hosts if h is not host)
        return env

    def wrap(self, node: str, argv: Sequence[str]) -> list[str]:
        """``argv`` run on ``node``'s host: ``ip netns exec NS env VARS... argv``.

        ``ip netns exec`` and ``env`` both exec, so the pid the launcher holds is the node's own.
        """
        host = self.host_of(node)
        return ["ip", "netns", "exec", host.netns, "env",
                *(f"{k}={v}" for k, v in self.environment(host).items()), *argv]

    def setup_commands(self) -> list[list[str]]:
        """The ``ip`` commands that create the namespaces, the bridge and the links, in order."""
        br = self.bridge_netns
        cmds = [["ip", "netns", "add", br], _no_ipv6(br), ["ip", "-n", br, "link", "set", "lo", "up"],
                ["ip", "-n", br, "link", "add", "br0", "type", "bridge"],
                ["ip", "-n", br, "link", "set", "br0", "up"]]
        for host in self.hosts:
            ns = host.netns
            cmds += [["ip", "netns", "add", ns], _no_ipv6(ns),
                     ["ip", "-n", br, "link", "add", host.veth, "type", "veth", "peer", "name", "eth0", "netns", ns],
                     ["ip", "-n", br, "link", "set", host.veth, "master", "br0"],
                     ["ip", "-n", br, "link", "set", host.veth, "up"],
                     ["ip", "-n", ns, "link", "set", "lo", "up"],
                     ["ip", "-n", ns, "addr", "add", f"{host.address}/{self.prefix_len}", "dev", "eth0"],
                     ["ip", "-n", ns, "link", "set", "eth0", "up"]]
            if self.discovery == "multicast":
                cmds.append(["ip", "-n", ns, "route", "add", MULTICAST_ROUTE, "dev", "eth0"])
        return cmds

    @property
    def namespaces(self) -> list[str]:
        """Every namespace of the plan, the hosts first and the bridge last (the order of removal)."""
        return [h.netns for h in self.hosts] + [self.bridge_netns]

    def describe(self) -> list[str]:
        """One line per host, as the launcher prints them."""
        return [f"host {h.letter} ({h.netns}, {h.address}): {', '.join(h.nodes)}" for h in self.hosts]


def _no_ipv6(netns: str) -> list[str]:
    # Without IPv6 no link-local address, router solicitation or MLD report is sent: the hosts'
    # traffic is DDS's alone, IPv4 in the private subnet.
    return ["ip", "netns", "exec", netns, "sysctl", "-q", "-w", "net.ipv6.conf.all.disable_ipv6=1",
            "net.ipv6.conf.default.disable_ipv6=1"]


def run_prefix(pid: int | None = None) -> str:
    """A namespace prefix no other run uses: launcher pid, its start time, a counter."""
    pid = os.getpid() if pid is None else pid
    return f"{NETNS_PREFIX}{pid}-{process_start_ticks(pid)}-{next(_counter)}"


def plan_hosts(n_hosts: int, agent_nodes: Sequence[str], *, discovery: str = "multicast",
               prefix: str | None = None, subnet: str = DEFAULT_SUBNET,
               host_a_nodes: Sequence[str] = HOST_A_NODES) -> HostPlan:
    """Host A runs ``host_a_nodes``; ``agent_nodes`` are split over the other hosts in
    contiguous blocks (all on A when ``n_hosts`` is 1).

    :raises HostError: a host count, discovery mode or subnet that does not fit.
    """
    if discovery not in DISCOVERY_MODES:
        raise HostError(f"--discovery must be one of {', '.join(DISCOVERY_MODES)}, got {discovery!r}")
    most = min(len(agent_nodes) + 1, len(string.ascii_uppercase))
    if not 1 <= n_hosts <= most:
        raise HostError(f"--hosts must be 1..{most} for {len(agent_nodes)} agent node(s), got {n_hosts}")
    try:
        network = ipaddress.IPv4Network(subnet)
    except ValueError as exc:
        raise HostError(f"bad subnet {subnet!r}: {exc}") from None
    if not network.is_private or network.num_addresses < n_hosts + 2:
        raise HostError(f"subnet {subnet} must be private with room for {n_hosts} hosts")
    prefix = run_prefix() if prefix is None else prefix
    blocks: list[list[str]] = [list(host_a_nodes)] + [[] for _ in range(n_hosts - 1)]
    others = max(1, n_hosts - 1)
    for i, node in enumerate(agent_nodes):
        blocks[(i * others) // len(agent_nodes) + (1 if n_hosts > 1 else 0)].append(node)
    hosts = tuple(Host(letter, f"{prefix}-{letter.lower()}", str(network.network_address + i + 1), tuple(nodes))
                  for i, (letter, nodes) in enumerate(zip(string.ascii_uppercase, blocks)))
    return HostPlan(prefix, f"{prefix}-br", hosts, network.prefixlen, discovery)


# -- the impure part: namespaces on this machine -----------------------------------------------


def process_start_ticks(pid: int) -> int:
    """Start time of ``pid`` in clock ticks since boot (0: no such process); tells a reused pid apart."""
    fields = stat_fields(f"/proc/{pid}/stat")
    return 0 if fields is None else int(fields[19])


def stale_namespaces(names: Sequence[str], start_ticks: Callable[[int], int] = process_start_ticks) -> list[str]:
    """The hetform namespaces among ``names`` whose launcher (pid and start time) is gone."""
    stale = []
    for name in names:
        match = _NAME.match(name)
        if match is not None and start_ticks(int(match.group(1))) != int(match.group(2)):
            stale.append(name)
    return stale


def list_namespaces() -> list[str]:
    """Names of the named network namespaces (``ip netns list``)."""
    try:
        return sorted(p.name for p in NETNS_DIR.iterdir())
    except OSError:
        return []


def unavailable_reason() -> str | None:
    """Why emulated hosts cannot be created here (None: they can)."""
    if os.geteuid() != 0:
        return "emulated hosts need root (network namespaces)"
    if shutil.which("ip") is None:
        return "emulated hosts need the ip command (iproute2)"
    return None


def _ip(argv: Sequence[str], check: bool = True) -> subprocess.CompletedProcess:
    done = subprocess.run(list(argv), capture_output=True, text=True)
    if check and done.returncode != 0:
        raise HostError(f"{' '.join(argv)}: {done.stderr.strip() or f'exit code {done.returncode}'}")
    return done


def _remove_namespace(name: str) -> None:
    """Kill what still runs in ``name`` (never this process), then delete it."""
    pids = _ip(["ip", "netns", "pids", name], check=False).stdout.split()
    for pid in (int(p) for p in pids if p.isdigit() and int(p) != os.getpid()):
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    _ip(["ip", "netns", "del", name], check=False)


def remove(plan: HostPlan, only: Sequence[str] | None = None) -> None:
    """Remove the namespaces of ``plan`` (those in ``only``, if given) that exist, and with them
    their veths and bridge."""
    existing = set(list_namespaces())
    for name in plan.namespaces:
        if name in existing and (only is None or name in only):
            _remove_namespace(name)


def remove_stale() -> list[str]:
    """Remove the namespaces of launchers that no longer run; returns their names."""
    stale = stale_namespaces(list_namespaces())
    for name in stale:
        _remove_namespace(name)
    return stale


@contextlib.contextmanager
def emulated_network(plan: HostPlan) -> Iterator[HostPlan]:
    """Create the plan's namespaces for the ``with`` body and remove them whatever way it ends.

    SIGINT and SIGTERM are held while namespaces are created or removed, so an interrupt can
    neither leave a half-built network nor cut the removal short (call it from the main thread).

    :raises HostError: not possible here, or an ``ip`` command failed (nothing is left behind).
    """
    reason = unavailable_reason()
    if reason is not None:
        raise HostError(reason)
    created: list[str] = []  # removed at the end: never a namespace of the same name that was there before
    try:
        with _interrupts_held():  # an interrupt held here is raised on leaving, inside the try
            remove_stale()
            for argv in plan.setup_commands():
                _ip(argv)
                if argv[1:3] == ["netns", "add"]:
                    created.append(argv[3])
        yield plan
    finally:
        with _interrupts_held():
            remove(plan, only=created)


@contextlib.contextmanager
def _interrupts_held() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the body is done, then go to their handlers (main thread only).

    Python-level handlers rather than a signal mask: a mask holds only the calling thread, and
    the kernel gives a process-directed signal to any thread that does not block it.
    """
    pending: list[int] = []
    previous = {s: signal.signal(s, lambda signum, _frame: pending.append(signum))
                for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        if pending:
            signal.raise_signal(pending[0])


def _setns(fd: int) -> None:
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    if libc.setns(fd, _CLONE_NEWNET) != 0:
        errno = ctypes.get_errno()
        raise HostError(f"setns: {os.strerror(errno)}")


@contextlib.contextmanager
def entered(plan: HostPlan, host: Host) -> Iterator[None]:
    """Run the ``with`` body in ``host``'s namespace with its environment (this thread only).

    The network namespace is per thread; DDS threads started by this thread in the body
    (rclpy.init, node creation) inherit it. The environment variables are set for the body
    and restored after, as is the namespace.
    """
    own = os.open("/proc/thread-self/ns/net", os.O_RDONLY)
    target = os.open(NETNS_DIR / host.netns, os.O_RDONLY)
    saved = {k: os.environ.get(k) for k in plan.environment(host)}
    try:
        _setns(target)
        os.environ.update(plan.environment(host))
        try:
            yield
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
            _setns(own)
    finally:
        os.close(target)
        os.close(own)


@dataclass(frozen=True)
class Traffic:
    """Bytes and packets a host sent and received over the emulated network."""

    sent_bytes: int
    received_bytes: int
    sent_packets: int
    received_packets: int


def traffic(plan: HostPlan) -> dict[str, Traffic]:
    """Per host letter, its traffic so far, read from its veth end in the bridge namespace.

    The bridge side's receive counters are the host's sends and vice versa.
    """
    done = _ip(["ip", "-n", plan.bridge_netns, "-j", "-s", "link", "show"], check=False)
    try:
        links = {link["ifname"]: link["stats64"] for link in json.loads(done.stdout or "[]")}
    except (ValueError, KeyError, TypeError):
        return {}
    out = {}
    for host in plan.hosts:
        stats = links.get(host.veth)
        if stats is not None:
            out[host.letter] = Traffic(stats["rx"]["bytes"], stats["tx"]["bytes"], stats["rx"]["packets"],
                                       stats["tx"]["packets"])
    return out


def traffic_lines(plan: HostPlan) -> list[str]:
    """One line per host with its traffic, as the launcher prints them at the end of a run."""
    return [f"host {letter}: sent {t.sent_bytes / 1e6:.2f} MB in {t.sent_packets} packets, received "
            f"{t.received_bytes / 1e6:.2f} MB in {t.received_packets} packets over the emulated network"
            for letter, t in traffic(plan).items()]
