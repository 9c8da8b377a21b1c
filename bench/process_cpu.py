"""CPU time of every process of one `hetform run`, summed by kind: launcher, simulator, agents, recorder.

    .venv/bin/python bench/process_cpu.py [SCENARIO] [--duration S] [--in-process] [--record] [--realtime]

The graph is CPU-bound on two cores, so a change that saves CPU in one process is what speeds
the run up; this says which process it came from. It starts `hetform run` (recording off unless
--record), reads the user + system CPU of each descendant from /proc every 0.2 s (the last
reading of a process is its total: a process that lives less than 0.2 s is missed) and prints
the run's real-time factor, then the CPU per kind, in seconds and in milliseconds per simulated
step. Start-up CPU (imports, discovery) is included: compare runs of the same duration.

Beside the CPU, it sums every thread's context switches (``/proc/<pid>/task/*/status``) per
kind and step: voluntary ones are a thread blocking and being woken again (a wake-up per message
taken, in the DDS receive thread and then the executor's), involuntary ones a runnable thread
being preempted, on two cores mostly by a process that the thread has just woken with a
message. Both cost CPU beyond the message's own work (docs/realtime.md#message-cost).
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from hetform_bringup.processes import descendants
from machine import speed_line
from runs import run_argv

CLOCK_TICKS = os.sysconf("SC_CLK_TCK")
SAMPLE_PERIOD_S = 0.2


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU of a process so far [s], None once it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


def context_switches(pid: int) -> tuple[int, int] | None:
    """(voluntary, involuntary) context switches of all threads of a process so far, None once it is gone."""
    voluntary = involuntary = 0
    try:
        for task in Path(f"/proc/{pid}/task").iterdir():
            for line in (task / "status").read_text().splitlines():
                if line.startswith("voluntary_ctxt_switches:"):
                    voluntary += int(line.split()[1])
                elif line.startswith("nonvoluntary_ctxt_switches:"):
                    involuntary += int(line.split()[1])
    except (OSError, ValueError):
        return None
    return voluntary, involuntary


def kind_of(command: str) -> str:
    """The kind of a run's process, from its command line."""
    if "hetform_agent.node" in command:
        return "agents"
    if "hetform_sim.node" in command:
        return "simulator"
    if " node recorder " in command:
        return "recorder"
    return "launcher" if " run " in command else "other"


def measure(argv: list[str]) -> tuple[str, dict[str, tuple[float, int, int]]]:
    """Run ``argv``; its standard output and, by kind, the CPU seconds and the (voluntary,
    involuntary) context switches of its processes."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    cpu: dict[int, float] = {}
    switches: dict[int, tuple[int, int]] = {}
    kinds: dict[int, str] = {}
    while proc.poll() is None:
        for pid in [proc.pid, *descendants(proc.pid)]:
            seconds = cpu_seconds(pid)
            counts = context_switches(pid)
            if seconds is None or counts is None:
                continue
            cpu[pid] = seconds
            switches[pid] = counts
            if pid not in kinds:
                try:
                    kinds[pid] = kind_of(Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode())
                except OSError:
                    kinds[pid] = "other"
        time.sleep(SAMPLE_PERIOD_S)
    totals: dict[str, list[float]] = defaultdict(lambda: [0.0, 0, 0])
    for pid, seconds in cpu.items():
        total = totals[kinds[pid]]
        total[0] += seconds
        total[1] += switches[pid][0]
        total[2] += switches[pid][1]
    return proc.stdout.read(), {kind: (cpu_s, int(vol), int(invol)) for kind, (cpu_s, vol, invol) in totals.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="example1_pentagram")
    parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds (default 20)")
    parser.add_argument("--in-process", action="store_true", help="the whole graph in one process")
    parser.add_argument("--record", action="store_true", help="record every topic")
    parser.add_argument("--realtime", action="store_true", help="realtime instead of lockstep")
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
    print(f"  {'':<10} {'CPU':>9}  {'per step':>9}  {'wake-ups':>8}  {'preempted':>9}  (context switches per step)")
    rows = [(kind, totals[kind]) for kind in ("launcher", "simulator", "agents", "recorder", "other") if kind in totals]
    rows.append(("all", tuple(sum(column) for column in zip(*totals.values()))))
    for kind, (seconds, voluntary, involuntary) in rows:
        print(f"  {kind:<10} {seconds:7.2f} s  {1e3 * seconds / n_steps:6.2f} ms  {voluntary / n_steps:8.1f}"
              f"  {involuntary / n_steps:9.1f}")


if __name__ == "__main__":
    main()
