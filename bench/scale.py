"""How the graph scales: generated formations of N followers (hetform_bringup.generate).

    .venv/bin/python bench/scale.py                  # quick: N = 5, 10 for 5 s simulated
    .venv/bin/python bench/scale.py --full           # N = 5, 10, 20, 40 for 20 s simulated
    .venv/bin/python bench/scale.py --sizes 5,20 --duration 10 --plot docs/scale_rtf.png

For each N (mixed kinds on rotating rings, a spanning tree of depth >= 3, 100 Hz, no
recording) it runs ``hetform run``: lockstep in-process, lockstep process per node and
realtime process per node, and prints one table: lockstep RTF in both layouts, the realtime
run's achieved RTF, overruns and worst per-agent p99 command latency (all from the run's
summary, i.e. /sim/run_stats), the largest resident set size of an agent node process and of
the simulator process (sampled every 0.2 s from /proc), and the start-up time (launch to first
step) of the process-per-node run. ``--plot`` draws RTF against N. Every figure depends on the
machine's other load: the load average is printed with the table.

It also prints the CPU that one step of the process-per-node lockstep run takes, all its
processes together: the CPU of the run's process tree (sampled with the RSS) between the
simulator's first step (the time of its "matched ... starting" log line) and its last (that plus
the wall time of the summary), divided by the steps; start-up and shutdown are left out. Over the
control period it is the number of cores the graph needs to keep real time: a realtime run on
two cores holds while it is clearly below 2.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from hetform_bringup.generate import ring_formation
from hetform_bringup.processes import descendants
from machine import speed_line
from process_cpu import cpu_seconds, kind_of
from runs import run_argv

_RTF = re.compile(r"achieved real-time factor ([0-9.]+)x")
_OVERRUNS = re.compile(r"^overruns .*?: (\d+) \(([0-9.]+) % of steps\)")
_STARTUP = re.compile(r"^start-up: first step ([0-9.]+) s")
_AGENT_ROW = re.compile(r"^\s+(\d+)\s+\d+\s+\d+\s+\d+\s+(\S+)\s+(\S+)\s+(\S+)$")
_STEPPED = re.compile(r"^\w+: (\d+) steps of ([0-9.]+) ms in ([0-9.]+) s wall")
_STARTED = re.compile(r"^\[\w+\] \[([0-9.]+)\] \[[^]]*\]: all \d+ agents and \d+ participants matched after")
SAMPLE_PERIOD_S = 0.2


@dataclass
class RunFigures:
    """What one ``hetform run`` printed, the largest RSS per kind of node process [MiB] and the
    CPU per step of its process tree."""

    rtf: float = float("nan")
    overruns_pct: float = float("nan")
    p99_ms: float = float("nan")
    startup_s: float = float("nan")
    kept_up: bool = True
    cpu_per_step_ms: float = float("nan")
    period_ms: float = float("nan")
    rss_mib: dict[str, float] = field(default_factory=dict)
    cpu_samples: list[tuple[float, float]] = field(default_factory=list)
    """(wall clock [s], CPU of the whole process tree so far [s]), every SAMPLE_PERIOD_S."""


def _sample(root: int, figures: RunFigures, stop: threading.Event) -> None:
    """Until ``stop``: the largest VmRSS of the simulator and of any agent process below ``root``,
    and the CPU of ``root`` and every process below it (a process that ended keeps its last reading)."""
    peaks, last_cpu = figures.rss_mib, {}
    while not stop.wait(SAMPLE_PERIOD_S):
        pids = [root, *descendants(root)]
        for pid in pids:
            if (cpu := cpu_seconds(pid)) is not None:
                last_cpu[pid] = cpu
        figures.cpu_samples.append((time.time(), sum(last_cpu.values())))
        for pid in pids[1:]:
            try:
                kind = kind_of(Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode())
                rss_kib = next(int(line.split()[1]) for line in Path(f"/proc/{pid}/status").read_text().splitlines()
                               if line.startswith("VmRSS:"))
            except (OSError, StopIteration, ValueError):
                continue
            if kind in ("agents", "simulator"):
                peaks[kind] = max(peaks.get(kind, 0.0), rss_kib / 1024.0)


def hetform_run(scenario: Path, duration: float, domain: int, *, in_process: bool, realtime: bool) -> RunFigures:
    """One run; its figures parsed from the summary it prints."""
    with tempfile.TemporaryDirectory() as tmp:
        argv = run_argv(scenario, f"{tmp}/run", domain, duration=duration, in_process=in_process, realtime=realtime)
        proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        figures, stop = RunFigures(), threading.Event()
        sampler = threading.Thread(target=_sample, args=(proc.pid, figures, stop), daemon=True)
        sampler.start()
        out, _ = proc.communicate()
        stop.set()
        sampler.join()
        sim_log = Path(f"{tmp}/run/logs/sim.log")
        started = next((float(m.group(1)) for line in sim_log.read_text(encoding="utf-8").splitlines()
                        if (m := _STARTED.match(line)) is not None), None) if sim_log.is_file() else None
    p99s = []
    for line in out.splitlines():
        if (m := _STEPPED.match(line)) is not None and started is not None:
            figures.period_ms = float(m.group(2))
            figures.cpu_per_step_ms = _cpu_per_step_ms(figures.cpu_samples, started, float(m.group(3)),
                                                       int(m.group(1)))
        if (m := _RTF.search(line)) is not None:
            figures.rtf = float(m.group(1))
        elif (m := _OVERRUNS.match(line)) is not None:
            figures.overruns_pct = float(m.group(2))
        elif (m := _STARTUP.match(line)) is not None:
            figures.startup_s = float(m.group(1))
        elif (m := _AGENT_ROW.match(line)) is not None:
            p99s.append(float(m.group(3)))
        elif line.startswith("realtime NOT kept"):
            figures.kept_up = False
    figures.p99_ms = max(p99s, default=float("nan"))
    if figures.rtf != figures.rtf:
        raise SystemExit(f"no timing in the summary of {' '.join(argv)}:\n{out}")
    return figures


def _cpu_per_step_ms(samples: list[tuple[float, float]], started: float, wall_s: float, steps: int) -> float:
    """CPU of the process tree between the first step and the last, per step [ms] (linear
    interpolation of the samples; nan when the steps did not span two samples)."""
    if steps <= 0 or not samples or samples[0][0] > started or samples[-1][0] < started + wall_s:
        return float("nan")
    wall, cpu = np.array(samples).T
    return float(np.interp(started + wall_s, wall, cpu) - np.interp(started, wall, cpu)) / steps * 1e3


class ScaleRow(NamedTuple):
    """One formation size's figures, as plotted."""

    n: int
    rtf_in_process: float
    rtf_process_per_node: float
    rtf_realtime: float
    overruns_pct: float
    kept_up: bool


def plot_rows(rows: list[ScaleRow], path: Path) -> None:
    """RTF against N, and beside it the realtime overruns that decide whether real time was kept
    (an achieved RTF of 1 alone says only that the simulator held the wall clock)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (rtf, overruns) = plt.subplots(1, 2, figsize=(10, 4))
    ns = [r.n for r in rows]
    rtf.plot(ns, [r.rtf_in_process for r in rows], marker="o", label="lockstep, in-process")
    rtf.plot(ns, [r.rtf_process_per_node for r in rows], marker="o", label="lockstep, process per node")
    rtf.plot(ns, [r.rtf_realtime for r in rows], marker="o", label="realtime achieved, process per node")
    rtf.axhline(1.0, color="grey", linestyle=":", linewidth=1)
    rtf.set(xlabel="followers N", ylabel="real-time factor", title="RTF vs formation size (100 Hz)")
    rtf.legend()
    shown = [max(r.overruns_pct, 0.01) for r in rows]  # a log axis has no 0
    overruns.plot(ns, shown, color="tab:green", marker="o")
    for r, y in zip(rows, shown):
        overruns.annotate("kept" if r.kept_up else "not kept", (r.n, y), textcoords="offset points",
                          xytext=(4, -12), fontsize=8)
    overruns.axhline(0.5, color="tab:red", linestyle=":", linewidth=1, label="0.5 %: realtime kept below")
    overruns.set(xlabel="followers N", ylabel="realtime overruns [% of steps; 0 drawn at 0.01]", yscale="log",
                 title="realtime, process per node")
    overruns.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="N = 5, 10, 20, 40 for 20 s (default: 5, 10 for 5 s)")
    parser.add_argument("--sizes", help="comma-separated N (overrides --full's)")
    parser.add_argument("--duration", type=float, help="simulated seconds per run")
    parser.add_argument("--plot", type=Path, metavar="PNG", help="write RTF vs N here")
    parser.add_argument("--domain", type=int, default=95)
    args = parser.parse_args()
    sizes = [int(n) for n in args.sizes.split(",")] if args.sizes else ([5, 10, 20, 40] if args.full else [5, 10])
    duration = args.duration or (20.0 if args.full else 5.0)
    print(f"{os.cpu_count()} cores, load average at start {os.getloadavg()[0]:.2f}; {duration:g} s simulated at 100 Hz,"
          " no recording")
    print(speed_line())
    print("| N | lockstep in-process RTF | lockstep process/node RTF | realtime achieved RTF | realtime overruns "
          "| realtime kept | realtime worst p99 latency | CPU per step, process/node (cores for real time) "
          "| RSS agent / sim process | start-up (process/node) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rows, held = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path = Path(tmp) / f"rings_{n}.yaml"
            path.write_text(ring_formation(n, duration_s=duration), encoding="utf-8")
            inproc = hetform_run(path, duration, args.domain, in_process=True, realtime=False)
            procs = hetform_run(path, duration, args.domain + 1, in_process=False, realtime=False)
            real = hetform_run(path, duration, args.domain + 2, in_process=False, realtime=True)
            rows.append(ScaleRow(n, inproc.rtf, procs.rtf, real.rtf, real.overruns_pct, real.kept_up))
            if real.kept_up:
                held.append(n)
            print(f"| {n} | {inproc.rtf:.2f}x | {procs.rtf:.2f}x | {real.rtf:.3f}x | {real.overruns_pct:.1f} % "
                  f"| {'yes' if real.kept_up else 'no'} | {real.p99_ms:.1f} ms "
                  f"| {procs.cpu_per_step_ms:.1f} ms ({procs.cpu_per_step_ms / procs.period_ms:.1f}) "
                  f"| {procs.rss_mib.get('agents', float('nan')):.0f} / "
                  f"{procs.rss_mib.get('simulator', float('nan')):.0f} MiB | {procs.startup_s:.1f} s |", flush=True)
    print(f"load average at end {os.getloadavg()[0]:.2f}")
    print("largest N that kept real time (achieved RTF >= 0.99, overruns < 0.5 %): "
          + (str(max(held)) if held else f"none of {sizes}"))
    if args.plot is not None:
        plot_rows(rows, args.plot)
        print(f"plot: {args.plot}")


if __name__ == "__main__":
    main()
