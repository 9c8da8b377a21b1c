"""``hetform plot``: the paper's figures from a recording (Figs. 4-7), computed from its ground truth.

- ``trajectories.png`` (Figs. 4, 6): every vehicle's path (one colour per vehicle); at each
  snapshot time an oriented glyph per vehicle whose shape is its kind (vessel hull, robot body
  with a nose, PVTOL wing with its thrust side, star for a virtual leader), the desired
  formation (desired positions p_i* = sum_j w_ij (p_j + d_ij(t)) = p_i - e_i of Eq. (5),
  joined along the graph's edges, dashed) and the links that delivered at that step (solid).
- ``rms_error.png`` (Figs. 5, 7): RMS over followers of e_x, e_y, e_theta and |e_p| on a log
  scale, the 0.1 m settling threshold and time, link events marked.
- ``agent_error.png``: |e_i| per follower on a log scale, link events marked.
"""
from __future__ import annotations

import argparse
import math
import sys
from functools import lru_cache
from pathlib import Path
from types import ModuleType
from typing import Sequence

import numpy as np

from hetform_agent.common import EXIT_FAILED, EXIT_OK, LEADER_ID
from hetform_bringup.bag import BAG_ARGUMENT_HELP, BagError
from hetform_bringup.report import (SETTLING_THRESHOLD_M, LinkEvent, ReportError, RunData, check_times,
                                    error_norms, link_events, load_run, parse_times, rms_series, settling_time)

TRAJECTORIES_PNG = "trajectories.png"
RMS_PNG = "rms_error.png"
AGENT_PNG = "agent_error.png"
DPI = 120

# Body-frame outlines (x forward, y left), unit length, scaled to the plot; oriented or not.
_STAR = [(math.cos(math.pi / 2 + k * math.pi / 5) * (1.0 if k % 2 == 0 else 0.45),
          math.sin(math.pi / 2 + k * math.pi / 5) * (1.0 if k % 2 == 0 else 0.45)) for k in range(10)]
_HULL = [(1.0, 0.0), (0.35, 0.38), (-0.8, 0.38), (-0.8, -0.38), (0.35, -0.38)]
GLYPHS: dict[str, tuple[list[tuple[float, float]], bool]] = {
    "vessel_diagonal": (_HULL, True),
    "vessel_coupled": (_HULL[:1] + [(0.2, 0.45), (-0.8, 0.25), (-0.8, -0.25), (0.2, -0.45)], True),
    "diff_drive": ([(0.55, 0.45), (-0.55, 0.45), (-0.55, -0.45), (0.55, -0.45), (0.55, -0.2), (0.9, 0.0),
                    (0.55, 0.2)], True),
    "pvtol": ([(-1.0, -0.15), (1.0, -0.15), (1.0, 0.15), (0.25, 0.15), (0.0, 0.55), (-0.25, 0.15),
               (-1.0, 0.15)], True),
    "virtual": (_STAR, False),
}
_UNKNOWN_GLYPH = ([(0.6, 0.6), (-0.6, 0.6), (-0.6, -0.6), (0.6, -0.6)], True)
_LINK_COLOUR = "0.1"


@lru_cache(maxsize=None)
def _pyplot() -> ModuleType:
    """matplotlib.pyplot with the Agg backend (files only, never a display).

    Imported on first use, so the other ``hetform`` commands start half a second sooner.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def glyph(kind: str, x: float, y: float, theta: float, size: float, colour: object = "0.6"):
    """The outline (a matplotlib Polygon) of a vehicle of ``kind`` at pose (x, y, theta), ``size`` m long."""
    from matplotlib.patches import Polygon
    outline, oriented = GLYPHS.get(kind, _UNKNOWN_GLYPH)
    c, s = (math.cos(theta), math.sin(theta)) if oriented else (1.0, 0.0)
    points = [(x + size * (c * px - s * py), y + size * (s * px + c * py)) for px, py in outline]
    return Polygon(points, closed=True, facecolor=colour, edgecolor="black", linewidth=0.6, zorder=5)


def _kind_legend(kinds: Sequence[str]) -> tuple[list, dict]:
    """Legend handles showing each kind's glyph, and the handler map that draws them."""
    from matplotlib.legend_handler import HandlerBase
    from matplotlib.patches import Patch

    class GlyphHandler(HandlerBase):
        def __init__(self, kind: str) -> None:
            super().__init__()
            self.kind = kind

        def create_artists(self, legend, handle, xdescent, ydescent, width, height, fontsize, trans):
            patch = glyph(self.kind, width / 2 - xdescent, height / 2 - ydescent, 0.0, 0.6 * height)
            patch.set_transform(trans)
            return [patch]

    handles = [Patch(label=kind) for kind in kinds]
    return handles, {h: GlyphHandler(kind) for h, kind in zip(handles, kinds)}


def vehicle_colours(n: int) -> list:
    """One line colour per vehicle."""
    cmap = _pyplot().get_cmap("tab10" if n <= 10 else "tab20")
    return [cmap(k % cmap.N) for k in range(n)]


def _mark_events(ax, events: Sequence[LinkEvent]) -> None:
    """A vertical line per link event time, labelled with every edge that changed then."""
    groups: dict[tuple[float, bool], list[str]] = {}
    for e in events:
        groups.setdefault((e.t, e.up), []).append(f"{e.source}\u2192{e.target}")
    for (t, up), edges in groups.items():
        colour = "tab:green" if up else "tab:red"
        ax.axvline(t, color=colour, linestyle="--", linewidth=0.8, alpha=0.7)
        ax.annotate(f"{', '.join(edges)} {'back' if up else 'lost'}", (t, 1.0), xycoords=("data", "axes fraction"),
                    xytext=(-2, -4), textcoords="offset points", rotation=90, va="top", ha="right", fontsize=7,
                    color=colour)


def plot_trajectories(run: RunData, at: Sequence[float], path: Path) -> Path:
    """``trajectories.png``: paths, and at each time in ``at`` the glyphs, desired formation and live links."""
    from matplotlib.lines import Line2D
    fig, ax = _pyplot().subplots(figsize=(11, 7))
    colours = vehicle_colours(len(run.ids))
    column = {i: n for n, i in enumerate(run.ids)}
    for n, vid in enumerate(run.ids):
        ax.plot(run.x[:, n], run.y[:, n], color=colours[n], linewidth=0.8, alpha=0.8)
    span = max(np.nanmax(run.x) - np.nanmin(run.x), np.nanmax(run.y) - np.nanmin(run.y), 1.0)
    size = 0.012 * span
    desired = run.desired
    for t_s in at:
        k = run.index(t_s)
        for j, i in run.edges:
            if j in column and i in column:
                a, b = desired[k, column[j]], desired[k, column[i]]
                ax.plot([a[0], b[0]], [a[1], b[1]], color="0.45", linestyle="--", linewidth=0.7, zorder=2)
                up = run.link_up.get((j, i))
                if up is not None and up[k]:
                    ax.plot([run.x[k, column[j]], run.x[k, column[i]]], [run.y[k, column[j]], run.y[k, column[i]]],
                            color=_LINK_COLOUR, linewidth=0.9, alpha=0.6, zorder=3)
        followers = run.followers
        ax.scatter(desired[k, followers, 0], desired[k, followers, 1], s=40, facecolors="none",
                   edgecolors="0.3", linewidths=0.8, zorder=4)
        for n, vid in enumerate(run.ids):
            ax.add_patch(glyph(run.kinds[n], run.x[k, n], run.y[k, n], run.theta[k, n], size, colours[n]))
            ax.annotate(str(vid), (run.x[k, n], run.y[k, n]), xytext=(4, 4), textcoords="offset points", fontsize=6)
        leader = column.get(LEADER_ID, 0)
        ax.annotate(f"t = {run.t[k]:.4g} s", (run.x[k, leader], run.y[k, leader]), xytext=(0, -16),
                    textcoords="offset points", ha="center", fontsize=9, fontweight="bold", zorder=6)
    handles, handler_map = _kind_legend(list(dict.fromkeys(run.kinds)))
    handles += [Line2D([], [], color="0.45", linestyle="--", label="desired formation (Eq. 5)"),
                Line2D([], [], marker="o", color="0.3", markerfacecolor="none", linestyle="", label="desired position"),
                Line2D([], [], color=_LINK_COLOUR, alpha=0.6, label="live link")]
    ax.legend(handles=handles, handler_map=handler_map, loc="best", fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{run.name}: trajectories, formation at t = {', '.join(f'{run.t[run.index(t)]:.4g}' for t in at)} s")
    ax.grid(True, linewidth=0.3)
    return _save(fig, path)


def plot_rms(run: RunData, path: Path, threshold_m: float = SETTLING_THRESHOLD_M) -> Path:
    """``rms_error.png``: RMS over followers of e_x, e_y, e_theta and |e_p| vs time (log scale)."""
    rms = rms_series(run.error, run.followers)
    fig, ax = _pyplot().subplots(figsize=(10, 5))
    for key, label, style in (("p", "|p| [m]", "-"), ("x", "x [m]", "--"), ("y", "y [m]", "-."),
                              ("theta", "\u03b8 [rad]", ":")):
        ax.plot(run.t, rms[key], style, linewidth=1.2 if key == "p" else 0.9, label=f"RMS {label}")
    ax.set_yscale("log", nonpositive="mask")
    ax.axhline(threshold_m, color="0.5", linewidth=0.7, linestyle=":")
    settled = settling_time(run.t, rms["p"], threshold_m)
    if settled is not None:
        ax.axvline(settled, color="0.3", linewidth=0.8)
        ax.annotate(f"settled {settled:.2f} s", (settled, threshold_m), xytext=(4, 4), textcoords="offset points",
                    fontsize=8)
    _mark_events(ax, link_events(run.t, run.link_up))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("RMS formation error over followers")
    ax.set_title(f"{run.name}: RMS formation error (from the recorded ground truth)")
    ax.grid(True, which="both", linewidth=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def plot_agents(run: RunData, path: Path) -> Path:
    """``agent_error.png``: |e_i| of each follower vs time (log scale)."""
    norms = error_norms(run.error)
    colours = vehicle_colours(len(run.ids))
    fig, ax = _pyplot().subplots(figsize=(10, 5))
    for n in run.followers:
        ax.plot(run.t, norms[:, n], color=colours[n], linewidth=0.9, label=f"{run.ids[n]} ({run.kinds[n]})")
    ax.set_yscale("log", nonpositive="mask")
    _mark_events(ax, link_events(run.t, run.link_up))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|e_i| [m]")
    ax.set_title(f"{run.name}: position error per follower")
    ax.grid(True, which="both", linewidth=0.3)
    ax.legend(fontsize=7, ncol=2)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    _pyplot().close(fig)
    return path


def plot_run(run: RunData, out_dir: str | Path, at: Sequence[float] | None = None) -> list[Path]:
    """Write every figure of a run into ``out_dir`` (created); ``at``: snapshot times (default 0, mid, end).

    :raises ReportError: a snapshot time outside the run.
    """
    at = check_times(run, at) if at else [float(run.t[0]), float(run.t[len(run.t) // 2]), float(run.t[-1])]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [plot_trajectories(run, at, out / TRAJECTORIES_PNG), plot_rms(run, out / RMS_PNG),
            plot_agents(run, out / AGENT_PNG)]


def default_out_dir(bag: str | Path) -> Path:
    """``BAG/plots`` for a bag folder, ``<stem>_plots`` beside a bare ``.mcap``."""
    bag = Path(bag)
    return bag / "plots" if bag.is_dir() else bag.with_name(bag.stem + "_plots")


def add_plot_arguments(subparsers) -> argparse.ArgumentParser:
    """Add ``hetform plot`` to the CLI's subparsers; returns its parser."""
    parser = subparsers.add_parser(
        "plot", help="figures of a recording (trajectories, RMS error), like the paper's Figs. 4-7",
        description="Write PNG figures of a recorded run, computed from its ground truth.")
    parser.add_argument("bag", help=BAG_ARGUMENT_HELP)
    parser.add_argument("--out", metavar="DIR", help="output folder (default: BAG/plots)")
    parser.add_argument("--at", metavar="T1,T2,...", help="snapshot times [s] (default: start, middle, end)")
    parser.set_defaults(handler=run_plot)
    return parser


def run_plot(args: argparse.Namespace) -> int:
    """``hetform plot``: writes the PNGs and prints their paths; 1 (one line) for a bad bag or option."""
    try:
        at = parse_times(args.at) if args.at else None
        paths = plot_run(load_run(args.bag), args.out or default_out_dir(args.bag), at)
    except (BagError, ReportError) as exc:
        print(f"hetform plot: error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    except OSError as exc:
        print(f"hetform plot: error: cannot write {exc.filename}: {exc.strerror}", file=sys.stderr)
        return EXIT_FAILED
    for p in paths:
        print(p)
    return EXIT_OK
