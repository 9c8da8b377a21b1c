"""Real-time factor of a scenario: process per node, in-process, and the same maths without ROS.

    .venv/bin/python bench/run_rtf.py [SCENARIO] [--duration S] [--record] [--realtime] [--profile]

Prints the machine's speed first (a pure-Python loop: the same VM ran twice as fast on some
days as on others), then one line per mode (simulated seconds per wall second, from the first to the last step)
and, with --profile, the top functions of an in-process run by cumulative time, which shows
where the time goes (rclpy's executor vs the controller and world maths). Recording is off
unless --record: the figure is then the graph's own speed. With --realtime it also runs the
graph process per node in realtime and prints the simulator's own account (docs/realtime.md):
achieved RTF, overruns, max lag and the worst agent's p99 command latency.
"""
from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import re
import subprocess
import tempfile
import time

from hetform_bringup.plain_loop import run_scenario
from hetform_bringup.scenario import load, resolve
from machine import speed_line
from runs import run_argv


def run_summary(scenario: str, duration: float | None, in_process: bool, record: bool, domain: int,
                realtime: bool = False) -> str:
    """The standard output of one `hetform run`."""
    with tempfile.TemporaryDirectory() as tmp:
        argv = run_argv(scenario, f"{tmp}/run", domain, duration=duration, in_process=in_process, record=record,
                        realtime=realtime)
        return subprocess.run(argv, capture_output=True, text=True, check=False).stdout


def hetform_run(scenario: str, duration: float | None, in_process: bool, record: bool, domain: int) -> float:
    """RTF of one `hetform run` (parsed from its summary line)."""
    out = run_summary(scenario, duration, in_process, record, domain)
    for line in out.splitlines():
        if line.startswith("real-time factor:"):
            return float(line.split(":")[1].split("x")[0])
    raise SystemExit(f"no summary from hetform run:\n{out}")


def realtime_figures(scenario: str, duration: float | None, domain: int) -> str:
    """The timing lines of a realtime process-per-node run, and its worst p99 latency."""
    out = run_summary(scenario, duration, False, False, domain, realtime=True).splitlines()
    timing = [line for line in out if line.startswith(("realtime:", "overruns", "realtime NOT kept"))
              or re.match(r"^\d+ of them integrated while catching up", line)]
    rows = [line.split() for line in out if re.match(r"^\s+\d+\s+\d+\s+\d+\s+\d+\s", line)]
    if not timing or not rows:
        raise SystemExit("no timing in the summary of the realtime run:\n" + "\n".join(out))
    worst = max(rows, key=lambda r: float(r[5]))
    return "\n".join(f"    {line}" for line in timing) + (
        f"\n    worst p99 command latency: agent {worst[0]}, {float(worst[5]):.2f} ms"
        f" (p50 {float(worst[4]):.2f} ms, max {float(worst[6]):.2f} ms)")


def profile_in_process(scenario: str, duration: float, domain: int) -> str:
    """Top of the cumulative profile of an in-process run."""
    from hetform_bringup.cli import main
    profiler = cProfile.Profile()
    with tempfile.TemporaryDirectory() as tmp:
        profiler.enable()
        main(["run", scenario, "--in-process", "--no-record", "--duration", str(duration), "--run-dir",
              f"{tmp}/run", "--domain", str(domain)])
        profiler.disable()
    text = io.StringIO()
    pstats.Stats(profiler, stream=text).sort_stats("tottime").print_stats(25)
    return text.getvalue()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="example1_pentagram")
    parser.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    parser.add_argument("--record", action="store_true", help="record the ROS runs too")
    parser.add_argument("--profile", action="store_true", help="profile an in-process run of 10 s")
    parser.add_argument("--realtime", action="store_true", help="also a realtime run, process per node")
    parser.add_argument("--domain", type=int, default=90)
    args = parser.parse_args()
    scenario = load(resolve(args.scenario))
    print(f"{args.scenario}: {len(scenario.node_ids)} agent nodes, {scenario.timing.control_rate_hz:g} Hz lockstep, "
          f"{args.duration or scenario.timing.duration_s:g} s simulated, recording {'on' if args.record else 'off'}, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    print(f"  {speed_line()}")
    start = time.perf_counter()
    result = run_scenario(scenario, duration_s=args.duration)
    print(f"  without ROS (same maths, one loop): RTF {result.t[-1] / result.wall_s:6.2f}x")
    print(f"  in-process (one executor)        : RTF "
          f"{hetform_run(args.scenario, args.duration, True, args.record, args.domain):6.2f}x")
    print(f"  process per node                 : RTF "
          f"{hetform_run(args.scenario, args.duration, False, args.record, args.domain + 1):6.2f}x")
    if args.realtime:
        print("  process per node, --realtime       :")
        print(realtime_figures(args.scenario, args.duration, args.domain + 3))
    print(f"  (benchmark wall time {time.perf_counter() - start:.0f} s, load average {os.getloadavg()[0]:.2f})")
    if args.profile:
        print(profile_in_process(args.scenario, 10.0, args.domain + 2))


if __name__ == "__main__":
    main()
