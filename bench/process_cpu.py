"""CPU time of every process of one `hetform run`, summed by kind: launcher, simulator, agents, recorder.

    .venv/bin/python bench/process_cpu.py [SCENARIO] [--duration S] [--in-process] [--record] [--realtime]

The graph is CPU-bound on two cores, so a change that saves CPU in one process is what speeds
the run up; this says which process it came from. It starts `hetform run` (recording off unless
--record), reads the user + system CPU of each descendant from /proc every 0.2 s (the last
reading of a process is its total: a process that lives less than 0.2 s is missed) and prints
the run's real-time factor, then the CPU per kind, in seconds and in milliseconds per simulated
step. Start-up CPU (imports, discovery) is included: compare runs of the same duration.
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

from machine import speed_line
from runs import descendants, run_argv

CLOCK_TICKS = os.sysconf("SC_CLK_TCK")
SAMPLE_PERIOD_S = 0.2


def cpu_seconds(pid: int) -> float | None:
    """User + system CPU of a process so far [s], None once it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


def kind_of(command: str) -> str:
    """The kind of a run's process, from its command line."""
    if "hetform_agent.node" in command:
        return "agents"
    if "hetform_sim.node" in command:
        return "simulator"
    if " node recorder " in command:
        return "recorder"
    return "launcher" if " run " in command else "other"


def measure(argv: list[str]) -> tuple[str, dict[str, float]]:
    """Run ``argv``; its standard output and the CPU seconds of its processes by kind."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    cpu: dict[int, float] = {}
    kinds: dict[int, str] = {}
    while proc.poll() is None:
        for pid in [proc.pid, *descendants(proc.pid)]:
            seconds = cpu_seconds(pid)
            if seconds is None:
                continue
            cpu[pid] = seconds
            if pid not in kinds:
                try:
                    kinds[pid] = kind_of(Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode())
                except OSError:
                    kinds[pid] = "other"
        time.sleep(SAMPLE_PERIOD_S)
    totals: dict[str, float] = defaultdict(float)
    for pid, seconds in cpu.items():
        totals[kinds[pid]] += seconds
    return proc.stdout.read(), dict(totals)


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
    for kind in ("launcher", "simulator", "agents", "recorder", "other"):
        if kind in totals:
            print(f"  {kind:<10} {totals[kind]:7.2f} s CPU  {1e3 * totals[kind] / n_steps:6.2f} ms per step")
    total = sum(totals.values())
    print(f"  {'all':<10} {total:7.2f} s CPU  {1e3 * total / n_steps:6.2f} ms per step")


if __name__ == "__main__":
    main()
