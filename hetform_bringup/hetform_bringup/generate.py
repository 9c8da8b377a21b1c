"""Generated formations of any size: ``hetform generate N`` and :func:`ring_formation`.

A vessel leader (Eq. 29) on the line (t, 0) leads N followers of mixed kinds (diagonal vessels
Eq. 29 and Eq. 30 and robots Eq. 31, in turn) on R >= 3 concentric rings of a pattern rotating
about the leader; ring r has radius r * spacing and about r / (1 + ... + R) of the followers
(so the spacing along each ring is similar). Every follower on ring r follows the follower of
ring r - 1 nearest to it in angle (ring 0 is the leader): a spanning tree rooted at the leader
of depth R. Followers start at rest on their desired place at t = 0, displaced by a fixed
0.5 m, so every run is the same. The benches scale with it (bench/scale.py).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import yaml

from hetform_agent.common import EXIT_FAILED, EXIT_OK

KINDS = ("vessel29", "vessel30", "robot31")
"""The followers' vehicles, assigned in turn by id."""
MIN_RINGS = 3


def ring_counts(n_followers: int) -> list[int]:
    """Followers per ring: R = max(3, round(sqrt(N / 2))) rings, ring r getting a share ~ r, each >= 1.

    :raises ValueError: for fewer followers than rings.
    """
    if n_followers < MIN_RINGS:
        raise ValueError(f"a generated formation needs at least {MIN_RINGS} followers, got {n_followers}")
    rings = max(MIN_RINGS, round(math.sqrt(n_followers / 2.0)))
    total = rings * (rings + 1) / 2.0
    shares = [n_followers * r / total for r in range(1, rings + 1)]
    counts = [max(1, math.floor(s)) for s in shares]
    by_remainder = sorted(range(rings), key=lambda r: shares[r] - math.floor(shares[r]), reverse=True)
    for r in by_remainder:
        if sum(counts) >= n_followers:
            break
        counts[r] += 1
    while sum(counts) > n_followers:  # the minimum of one per ring overshot: take from the largest
        counts[counts.index(max(counts))] -= 1
    return counts


def _angle_gap(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def ring_formation(n_followers: int, *, spacing_m: float = 3.0, rate_rad_s: float = 0.5,
                   duration_s: float = 30.0, name: str | None = None) -> str:
    """A scenario (YAML text) of ``n_followers`` followers on rotating rings (module docstring).

    :param spacing_m: radius step between rings [m].
    :param rate_rad_s: rotation rate of the pattern [rad/s].
    :param duration_s: the run's simulated duration [s].
    :param name: the scenario name (default ``rings_<N>``).
    :raises ValueError: for fewer than 3 followers, a spacing or duration that is not a positive
        number, or a rate that is not finite (naming the CLI option where there is one).
    """
    if not (math.isfinite(spacing_m) and spacing_m > 0.0):
        raise ValueError(f"the ring spacing must be a positive number of metres, got {spacing_m!r}")
    if not (math.isfinite(duration_s) and duration_s > 0.0):
        raise ValueError(f"the duration (--duration) must be a positive number of seconds, got {duration_s!r}")
    if not math.isfinite(rate_rad_s):
        raise ValueError(f"the rotation rate (--rate) must be a finite number of rad/s, got {rate_rad_s!r}")
    counts = ring_counts(n_followers)
    vertices: dict[int, dict[str, float]] = {}
    agents = []
    previous: list[tuple[int, float]] = [(0, 0.0)]  # (id, angle) on the ring inside
    next_id = 1
    for r, count in enumerate(counts, start=1):
        ring: list[tuple[int, float]] = []
        for k in range(count):
            angle = round(90.0 + 360.0 * k / count + 17.0 * (r - 1), 3)  # staggered rings
            agent_id, next_id = next_id, next_id + 1
            parent = min(previous, key=lambda p: _angle_gap(p[1], angle))[0]
            vertices[agent_id] = {"radius": spacing_m * r, "angle_deg": angle}
            radius = spacing_m * r
            x = radius * math.cos(math.radians(angle)) + 0.5 * math.cos(agent_id)
            y = radius * math.sin(math.radians(angle)) + 0.5 * math.sin(agent_id)
            agents.append({"id": agent_id, "vehicle": KINDS[(agent_id - 1) % len(KINDS)],
                           "initial_pose": [round(x, 3), round(y, 3), 0.0], "neighbors": {parent: 1.0}})
            ring.append((agent_id, angle))
        previous = ring
    document = {
        "name": name or f"rings_{n_followers}",
        "description": f"Generated: {n_followers} followers of mixed kinds on {len(counts)} rings "
                       f"({', '.join(map(str, counts))} from the inside) rotating at {rate_rad_s:g} rad/s around a "
                       f"vessel leader on (t, 0); a spanning tree of depth {len(counts)}.",
        "vehicles": {"vessel29": {"kind": "vessel_diagonal", "parameters": "eq29"},
                     "vessel30": {"kind": "vessel_diagonal", "parameters": "eq30"},
                     "robot31": {"kind": "diff_drive", "parameters": "eq31"}},
        "leader": {"type": "vehicle", "vehicle": "vessel29", "initial_pose": [0.0, 0.0, 0.0],
                   "path": {"type": "line", "speed_mps": 1.0, "heading_rad": 0.0, "start": [0.0, 0.0]}},
        "pattern": {"rate_rad_s": rate_rad_s, "vertices": vertices},
        "agents": agents,
        "timing": {"duration_s": duration_s, "control_rate_hz": 100.0, "mode": "lockstep"},
    }
    return yaml.safe_dump(document, sort_keys=False, default_flow_style=None, width=110)


def tree_depth(neighbors: dict[int, list[int]]) -> int:
    """Longest path from the leader (0) in a graph given as follower -> its neighbors."""
    depth: dict[int, int] = {0: 0}

    def of(i: int) -> int:
        if i not in depth:
            depth[i] = 1 + max(of(j) for j in neighbors[i])
        return depth[i]

    return max((of(i) for i in neighbors), default=0)


def add_generate_arguments(subparsers) -> argparse.ArgumentParser:
    """The ``generate`` subcommand."""
    parser = subparsers.add_parser("generate", help="write a generated formation of N followers (YAML)",
                                   description="Write a scenario of N followers of mixed kinds on rotating "
                                               "rings around a vessel leader (see hetform_bringup.generate).")
    parser.add_argument("followers", type=int, metavar="N", help="number of followers (>= 3)")
    parser.add_argument("--out", type=Path, metavar="FILE", help="write here (default: standard output)")
    parser.add_argument("--duration", type=float, default=30.0, metavar="S", help="simulated seconds (default 30)")
    parser.add_argument("--rate", type=float, default=0.5, metavar="RAD_S", help="pattern rotation rate (default 0.5)")
    parser.set_defaults(handler=run_generate)
    return parser


def run_generate(args: argparse.Namespace) -> int:
    """Handler of ``hetform generate``."""
    try:
        text = ring_formation(args.followers, duration_s=args.duration, rate_rad_s=args.rate)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_FAILED
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    return EXIT_OK
