"""One host against N emulated hosts (``hetform run --hosts N``): lockstep speed, identity, latency.

    .venv/bin/python bench/multihost.py [SCENARIO] [--hosts N] [--duration S] [--discovery MODE]

Runs SCENARIO (default example2_triangle) four times as `hetform run` does, process per node:
lockstep and realtime, on one host and over N emulated hosts (network namespaces, needs root).
Prints per run the real-time factor and wall time (from the summary), the traffic each host put
on the emulated network, whether the lockstep /sim/ground_truth is byte for byte the single-host
one, the sensor-to-command latency (p50/p99/max over every agent, ``hetform_bringup.latency``:
source timestamps of /agent_<i>/cmd minus /agent_<i>/motion) and every latency line the run
summary and `hetform report` print. Wall-clock figures depend on the machine's load: note ``uptime``.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from hetform_agent.common import MODES
from hetform_bringup.bag import BagReader
from hetform_bringup.check import load_checked
from hetform_bringup.latency import LatencyStats, bag_latencies
from hetform_bringup.scenario import resolve
from machine import speed_line


def hetform_run(scenario: str, run_dir: Path, args: list[str], topics: list[str], domain: int) -> tuple[str, float]:
    """(output, wall seconds) of one recorded `hetform run`; exits on a failed run."""
    argv = [sys.executable, "-m", "hetform_bringup.cli", "run", scenario, "--run-dir", str(run_dir),
            "--domain", str(domain), "--topics", *topics, *args]
    start = time.monotonic()
    done = subprocess.run(argv, capture_output=True, text=True, check=False)
    wall = time.monotonic() - start
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}):\n{done.stdout}{done.stderr}")
    return done.stdout, wall


def ground_truth(bag: Path) -> list[bytes]:
    """The recorded /sim/ground_truth messages, raw."""
    with BagReader(bag) as reader:
        return [m.data for m in reader.messages(["/sim/ground_truth"])]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="example2_triangle")
    parser.add_argument("--hosts", type=int, default=3)
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds of each run (default 10)")
    parser.add_argument("--discovery", default="multicast", help="multicast | static")
    parser.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "0") or 0) or 57)
    args = parser.parse_args()
    agents = load_checked(resolve(args.scenario)).node_ids
    topics = ["/sim/ground_truth"] + [f"/agent_{i}/{kind}" for i in agents for kind in ("motion", "cmd")]
    print(f"{args.scenario}, {args.duration:g} s per run, {len(agents)} agent nodes; load: "
          f"{', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(speed_line())
    truths = {}
    with tempfile.TemporaryDirectory() as tmp:
        for mode in MODES:
            for label, extra in (("1 host", []), (f"{args.hosts} hosts", ["--hosts", str(args.hosts), "--discovery",
                                                                          args.discovery])):
                run_dir = Path(tmp) / f"{mode}-{label.replace(' ', '_')}"
                mode_args = ["--duration", str(args.duration)] + (["--realtime"] if mode == "realtime" else [])
                out, wall = hetform_run(args.scenario, run_dir, mode_args + extra, topics, args.domain)
                rtf = re.search(r"^real-time factor: (\S+)", out, re.M)
                latencies = bag_latencies(run_dir / "bag")
                stats = LatencyStats.of(np.concatenate(list(latencies.values())) if latencies else np.array([]))
                print(f"{mode:8s} {label:8s}: RTF {rtf.group(1) if rtf else '?'}, wall {wall:.1f} s (start-up "
                      f"included); {stats.line('sensor-to-command latency')}")
                report = subprocess.run([sys.executable, "-m", "hetform_bringup.cli", "report", str(run_dir / "bag")],
                                        capture_output=True, text=True, check=False).stdout
                for line in out.splitlines() + report.splitlines():
                    if line.startswith("host ") and " sent " in line or "latency" in line.lower():
                        print(f"    {line}")
                if mode == "lockstep":
                    truths[label] = ground_truth(run_dir / "bag")
    first, *others = truths.values()
    print("lockstep /sim/ground_truth byte for byte the same on 1 and "
          f"{args.hosts} hosts: {all(o == first for o in others)} ({len(first)} messages)")
    print(f"load after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
