"""Child processes of a run: started so they cannot outlive the launcher, stopped in order.

Every child gets ``PR_SET_PDEATHSIG`` = SIGTERM, so even a SIGKILLed launcher leaves no orphan;
on a normal stop the children get SIGINT (rclpy's clean shutdown, bags finalised), then
SIGTERM and SIGKILL after grace periods. A child stuck before it wrote anything can have its
Python stacks written into its log (:meth:`ProcessGroup.dump_silent`).
"""
from __future__ import annotations

import ctypes
import os
import resource
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

_PR_SET_PDEATHSIG = 1

STOP_GRACE_S = 10.0
"""How long a stopped child is given to shut down cleanly on SIGINT before SIGTERM [s]: a
recorder finalising a long bag needs seconds."""


def _die_with_parent() -> None:
    """preexec hook: the kernel sends SIGTERM to the child when the launcher dies."""
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)


def lower_priority(increment: int) -> None:
    """Add ``increment`` to the nice value of every thread of this process (at most 19).

    Linux keeps the nice value per thread: ``os.nice`` changes the calling thread's only, and a
    ROS process that yields once it is up has its DDS threads already running.
    """
    for task in os.listdir("/proc/self/task"):
        thread = int(task)
        try:
            os.setpriority(os.PRIO_PROCESS, thread, min(19, os.getpriority(os.PRIO_PROCESS, thread) + increment))
        except ProcessLookupError:  # the thread ended since the listing
            continue


@dataclass
class Child:
    """One node process of a run."""

    name: str
    argv: list[str]
    log_path: Path
    process: subprocess.Popen | None = None
    expected_exit: bool = False  # set when the launcher stops it on purpose (a stop_agent fault)
    exit_reported: bool = False  # unexpected_exits() returned it already
    started_at: float = 0.0  # time.monotonic() of the start
    _log: object = field(default=None, repr=False)

    def start(self, env: dict[str, str], append: bool = False) -> None:
        """Start the process, its stdout and stderr going to ``log_path`` (after what it holds if ``append``)."""
        self._log = open(self.log_path, "ab" if append else "wb")  # noqa: SIM115 - closed in close_log()
        self.started_at = time.monotonic()
        self.process = subprocess.Popen(self.argv, env=env, stdout=self._log, stderr=subprocess.STDOUT,
                                        stdin=subprocess.DEVNULL, preexec_fn=_die_with_parent)

    @property
    def pid(self) -> int:
        """Process id."""
        assert self.process is not None
        return self.process.pid

    def poll(self) -> int | None:
        """Exit code, or None while running."""
        return None if self.process is None else self.process.poll()

    def signal(self, signum: int) -> None:
        """Send ``signum`` if the process is still running."""
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signum)

    def close_log(self) -> None:
        """Close the log file handle."""
        if self._log is not None:
            self._log.close()
            self._log = None

    def last_log_line(self) -> str:
        """The last non-empty line the process wrote (for one-line error reports)."""
        try:
            lines = [line for line in self.log_path.read_text(errors="replace").splitlines() if line.strip()]
        except OSError:
            return ""
        return lines[-1].strip() if lines else ""


class ProcessGroup:
    """The children of one run."""

    def __init__(self, env: dict[str, str]) -> None:
        self.env = env
        self.children: dict[str, Child] = {}

    def start(self, name: str, argv: Sequence[str], log_path: Path) -> Child:
        """Start a named child."""
        child = Child(name, list(argv), log_path)
        child.start(self.env)
        self.children[name] = child
        return child

    def kill(self, name: str) -> None:
        """SIGKILL a child on purpose (the scenario's stop_agent fault)."""
        child = self.children[name]
        child.expected_exit = True
        child.signal(signal.SIGKILL)

    def unexpected_exits(self) -> list[tuple[Child, int]]:
        """Children that ended on their own since the last call, with their exit codes: each once."""
        ended = [(c, code) for c in self.children.values()
                 if not c.exit_reported and (code := c.poll()) is not None and not c.expected_exit]
        for child, _ in ended:
            child.exit_reported = True
        return ended

    def stop(self, names: Sequence[str], grace_s: float = STOP_GRACE_S, report=None) -> list[tuple[str, str]]:
        """Stop the named children together: SIGINT, then SIGTERM, then SIGKILL after grace periods.

        :param grace_s: how long SIGINT (a clean shutdown) is given before SIGTERM [s].
        :param report: if given, gets one warning line per child that SIGINT did not stop.
        :returns: (name, signal name) of each child that SIGINT did not stop within ``grace_s``,
            with the last signal it was sent (``SIGTERM``, ``SIGKILL``).
        """
        children = [self.children[n] for n in names if n in self.children]
        for child in children:
            child.expected_exit = True
        forced: dict[str, str] = {}
        for signum, wait_s in ((signal.SIGINT, grace_s), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            running = [c for c in children if c.poll() is None]
            if not running:
                break
            for child in running:
                child.signal(signum)
                if signum != signal.SIGINT:
                    forced[child.name] = signal.Signals(signum).name
            end = time.monotonic() + wait_s
            for child in running:
                self._wait(child, max(0.0, end - time.monotonic()))
        for child in children:
            child.close_log()
        for name, signame in forced.items() if report is not None else ():
            report(f"warning: {name} did not stop within {grace_s:g} s of SIGINT: sent it {signame}")
        return list(forced.items())

    def stop_all(self, last: Sequence[str] = (), grace_s: float = STOP_GRACE_S, report=None) -> None:
        """Stop every child, those named in ``last`` (e.g. the recorder) after all the others
        (``report`` as for :meth:`stop`)."""
        self.stop([n for n in self.children if n not in last], grace_s, report)
        self.stop([n for n in last if n in self.children], grace_s, report)

    @staticmethod
    def _wait(child: Child, timeout_s: float) -> None:
        if child.process is None:
            return
        try:
            child.process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            pass

    def dump_silent(self, names: Sequence[str], min_age_s: float, wait_s: float = 2.0) -> list[Child]:
        """Abort the named children that have run ``min_age_s`` and written nothing, stacks first.

        With ``PYTHONFAULTHANDLER`` set (the launcher's ``child_env``), Python answers SIGABRT by
        writing the stack of every thread to stderr, which is the child's log: where a process
        that never came up is stuck (an import, ``rclpy.init``, the DDS participant). Its core
        dump is switched off first (a stuck node is not worth a core file in the user's directory).

        :param min_age_s: younger children may still be importing: they are left alone [s].
        :returns: the children aborted, once each has ended or ``wait_s`` has passed.
        """
        now = time.monotonic()
        silent = [c for n in names if (c := self.children.get(n)) is not None and c.poll() is None
                  and now - c.started_at >= min_age_s and not c.last_log_line()]
        self._abort_with_stacks(silent, wait_s)
        return silent

    def restart(self, name: str, wait_s: float = 2.0) -> Child:
        """Abort a live child with its Python stacks written into its log, then start it again
        with the same command line, its output appended to the same log.

        :returns: the new child.
        """
        old = self.children[name]
        self._abort_with_stacks([old], wait_s)
        if old.poll() is None:
            old.signal(signal.SIGKILL)
            self._wait(old, wait_s)
        old.close_log()
        child = Child(name, old.argv, old.log_path)
        child.start(self.env, append=True)
        self.children[name] = child
        return child

    def _abort_with_stacks(self, children: Sequence[Child], wait_s: float) -> None:
        """SIGABRT each child, its core dump switched off first, and wait for them up to ``wait_s``."""
        for child in children:
            child.expected_exit = True
            try:
                resource.prlimit(child.pid, resource.RLIMIT_CORE, (0, 0))
            except OSError:
                pass  # gone meanwhile, or not ours to limit: the abort below still tells its stack
            child.signal(signal.SIGABRT)
        end = time.monotonic() + wait_s
        for child in children:
            self._wait(child, max(0.0, end - time.monotonic()))

    def alive_pids(self) -> list[int]:
        """Pids of children still running."""
        return [c.pid for c in self.children.values() if c.poll() is None]


def split_stat(text: str) -> tuple[str, list[str]]:
    """A /proc stat line (a process's or a thread's) as its command name and the fields after it,
    so that index 0 is field 3 of proc(5), the state. The name is in parentheses and may hold
    spaces and parentheses itself, so the fields start after the last ")"."""
    head, tail = text.rsplit(")", 1)
    return head.split("(", 1)[1], tail.split()


def stat_fields(stat: Path | str) -> list[str] | None:
    """The fields after the command name of a /proc stat file (:func:`split_stat`), None once
    the process or thread is gone."""
    try:
        return split_stat(Path(stat).read_text())[1]
    except (OSError, IndexError, ValueError):
        return None


def process_exists(pid: int) -> bool:
    """True while ``pid`` is a live (non-zombie) process."""
    fields = stat_fields(f"/proc/{pid}/stat")
    return fields is not None and fields[0] != "Z"


def descendants(root: int) -> list[int]:
    """Every process below ``root``, from the parent pids in /proc (what a test or a bench checks
    that a launcher started, or left behind)."""
    children: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (fields := stat_fields(entry / "stat")) is not None:
            children.setdefault(int(fields[1]), []).append(int(entry.name))
    out, todo = [], [root]
    while todo:
        below = children.get(todo.pop(), [])
        out += below
        todo += below
    return out


def kill_signal_name(code: int) -> str:
    """'exit code 3' or 'killed by SIGKILL' for a Popen return code."""
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"
