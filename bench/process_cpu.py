"""CPU time of every process of one `hetform run`, summed by kind: launcher, simulator, agents, recorder.

    .venv/bin/python bench/process_cpu.py [SCENARIO] [--duration S] [--in-process] [--record] [--realtime]
        [--threads]

The graph is CPU-bound on two cores, so a change that saves CPU in one process is what speeds
the run up; this says which process it came from. It starts `hetform run` (recording off unless
--record), reads the user + system CPU of each descendant from /proc every 0.2 s (the last
reading of a process is its total: a process that lives less than 1 s is missed) and prints
the run's real-time factor, then the CPU per kind, in seconds and in milliseconds per simulated
step. Start-up CPU (imports, discovery) is included: compare runs of the same duration.

Beside the CPU, it sums every thread's context switches (``/proc/<pid>/task/*/status``) per
kind and step: voluntary ones are a thread blocking and being woken again (a wake-up per message
taken, in the DDS receive thread and then the executor's), involuntary ones a runnable thread
being preempted, on two cores mostly by a process that the thread has just woken with a
message (docs/realtime.md#tried). --threads splits each kind by thread group: ``main``, the
node's Python thread (the executor, every take and publish, the maths), and Fast DDS's threads
by name (``dds.shm``: shared-memory receive, ``dds.udp``: UDP receive, ``dds.ev``: timed events
such as heartbeats, ``dds.asyn``: asynchronous writes); ``python`` is rclpy's and Python's other
threads. The bench reads two /proc files per thread every second; it prints its own CPU.
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Iterable, NamedTuple

from hetform_bringup.processes import descendants, split_stat, stat_fields
from machine import speed_line
from runs import run_argv

CLOCK_TICKS = os.sysconf("SC_CLK_TCK")
SAMPLE_PERIOD_S = 0.2
THREAD_PERIOD_S = 1.0
"""How often the process list and the threads are read again [s]: reading every thread's two
/proc files costs this bench tens of ms of CPU each time, and the processes of a run all start
at its beginning."""


def cpu_of(fields: list[str]) -> float:
    """User + system CPU so far [s] from the fields of a /proc stat file (``split_stat``)."""
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU of a process so far [s], None once it is gone."""
    fields = stat_fields(f"/proc/{pid}/stat")
    return None if fields is None else cpu_of(fields)


class ThreadReading(NamedTuple):
    """One thread's account so far: its group (see :func:`thread_group`), CPU and context switches."""

    group: str
    cpu_s: float
    voluntary: int
    involuntary: int


def thread_group(pid: int, tid: int, name: str) -> str:
    """"main" for a process's own thread, else its name without the numbers Fast DDS appends
    ("dds.shm.7425" -> "dds.shm", "dds.asyn.0.0" -> "dds.asyn"); rclpy's and Python's other
    threads are all named after the executable ("python")."""
    if tid == pid:
        return "main"
    return ".".join(part for part in name.split(".") if not part.isdigit()) or name


def threads(pid: int) -> dict[int, ThreadReading] | None:
    """Every live thread of a process, by thread id; None once the process is gone."""
    out = {}
    try:
        tasks = list(Path(f"/proc/{pid}/task").iterdir())
    except OSError:
        return None
    for task in tasks:
        try:
            name, fields = split_stat((task / "stat").read_text())
            status = dict(line.split(":", 1) for line in (task / "status").read_text().splitlines() if ":" in line)
        except (OSError, ValueError):
            continue  # the thread ended between the listing and the read
        out[int(task.name)] = ThreadReading(thread_group(pid, int(task.name), name), cpu_of(fields),
                                            int(status["voluntary_ctxt_switches"]),
                                            int(status["nonvoluntary_ctxt_switches"]))
    return out


def kind_of(command: str) -> str:
    """The kind of a run's process, from its command line."""
    if "hetform_agent.node" in command:
        return "agents"
    if "hetform_sim.node" in command:
        return "simulator"
    if "hetform_bringup.recorder" in command:
        return "recorder"
    return "launcher" if " run " in command else "other"


class Account(NamedTuple):
    """What some threads or processes used: CPU seconds and context switches."""

    cpu_s: float
    voluntary: int
    involuntary: int


def _sum(parts: Iterable[ThreadReading | Account]) -> Account:
    items = list(parts)
    return Account(sum(p.cpu_s for p in items), sum(p.voluntary for p in items), sum(p.involuntary for p in items))


def measure(argv: list[str]) -> tuple[str, dict[str, tuple[Account, dict[str, Account]]]]:
    """Run ``argv``; its standard output and, by kind of process, the account of its processes
    and that of each thread group.

    A process's CPU is its own total (threads that ended count in it), read every
    SAMPLE_PERIOD_S. The context switches and the groups are summed over the last reading of
    each thread, every THREAD_PERIOD_S: what a thread does in its last second is missed there
    (mostly the shutdown after the last step), and so is a thread or process that lives
    shorter."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    cpu: dict[int, float] = {}
    readings: dict[int, dict[int, ThreadReading]] = defaultdict(dict)
    kinds: dict[int, str] = {}
    pids: list[int] = []
    next_thread_reading = 0.0
    while proc.poll() is None:
        read_threads = time.monotonic() >= next_thread_reading
        if read_threads:
            pids = [proc.pid, *descendants(proc.pid)]
            next_thread_reading = time.monotonic() + THREAD_PERIOD_S
        for pid in pids:
            seconds = cpu_seconds(pid)
            if seconds is None:
                continue
            cpu[pid] = seconds
            if read_threads:
                readings[pid].update(threads(pid) or {})
            if pid not in kinds:
                try:
                    kinds[pid] = kind_of(Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode())
                except OSError:
                    kinds[pid] = "other"
        time.sleep(SAMPLE_PERIOD_S)
    accounts = {}
    for kind in sorted(set(kinds.values())):
        pids = [pid for pid in cpu if kinds[pid] == kind]
        mine = [reading for pid in pids for reading in readings[pid].values()]
        groups = {group: _sum(r for r in mine if r.group == group) for group in sorted({r.group for r in mine})}
        # The process totals include the CPU of threads that ended; the thread readings do not.
        accounts[kind] = (_sum(mine)._replace(cpu_s=sum(cpu[pid] for pid in pids)), groups)
    return proc.stdout.read(), accounts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="example1_pentagram")
    parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds (default 20)")
    parser.add_argument("--in-process", action="store_true", help="the whole graph in one process")
    parser.add_argument("--record", action="store_true", help="record every topic")
    parser.add_argument("--realtime", action="store_true", help="realtime instead of lockstep")
    parser.add_argument("--threads", action="store_true", help="also each kind's threads, by group")
    parser.add_argument("--domain", type=int, default=95)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        argv = run_argv(args.scenario, f"{tmp}/run", args.domain, duration=args.duration, in_process=args.in_process,
                        record=args.record, realtime=args.realtime)
        layout = "in-process" if args.in_process else "process per node"
        mode = "realtime" if args.realtime else "lockstep"
        recording = "on" if args.record else "off"
        print(f"{args.scenario}: {args.duration:g} s simulated, {layout}, {mode}, recording {recording}")
        print(f"  {speed_line()}")
        out, totals = measure(argv)
    rtf = re.search(r"^real-time factor: ([\d.]+)x", out, re.M)
    steps = re.search(r"^\w+: (\d+) steps of ([\d.]+) ms", out, re.M)
    if rtf is None or steps is None:
        raise SystemExit(f"no summary from hetform run:\n{out}")
    n_steps = int(steps.group(1))
    print(f"  real-time factor {float(rtf.group(1)):.2f}x, {n_steps} steps")
    print(f"  {'':<14} {'CPU':>9}  {'per step':>9}  {'wake-ups':>8}  {'preempted':>9}  (context switches per step)")

    def row(label: str, account: Account) -> None:
        print(f"  {label:<14} {account.cpu_s:7.2f} s  {1e3 * account.cpu_s / n_steps:6.2f} ms  "
              f"{account.voluntary / n_steps:8.1f}  {account.involuntary / n_steps:9.1f}")

    for kind in ("launcher", "simulator", "agents", "recorder", "other"):
        if kind in totals:
            account, groups = totals[kind]
            row(kind, account)
            for group, part in sorted(groups.items(), key=lambda item: -item[1].cpu_s) if args.threads else ():
                row(f"  {group}", part)
    row("all", _sum(account for account, _ in totals.values()))
    own = resource.getrusage(resource.RUSAGE_SELF)
    print(f"  (this bench's own reading of /proc: {own.ru_utime + own.ru_stime:.2f} s of CPU, not counted above)")


if __name__ == "__main__":
    main()
