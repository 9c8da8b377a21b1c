"""Formation accuracy of the controller presets at realistic control rates, with and without sensor noise.

For example1_pentagram and example2_triangle, lockstep at 100 Hz and 50 Hz, with no noise and with
the scenario key ``noise: {preset: realistic}`` (hetform_sim.world_config.REALISTIC_NOISE on every vehicle),
it runs the scenario without ROS (``hetform_bringup.plain_loop``: the nodes' own parameter parsing,
the world and the controller cores in one lockstep loop) and prints one table computed from the
world's ground truth (|e_i| of Eq. (5), weights in force):

- RMS over the followers of |e_i| at t = 25, 30, 45, 60 s (a dash past the scenario's end);
- the RMS over followers and samples in the last 5 s (example1: [40, 45] s, example2: [55, 60] s),
  the window of the accuracy targets, and the largest |e_i| in that window;
- settling times: the first instant after which the follower RMS stays below 0.1 m / 0.01 m.

Variants (the scenario's ``controller:`` section): the presets ``paper`` (tanh(./phi), phi
rate-aware: 0.05 at 100 Hz, 0.10 at 50 Hz), ``precise`` (deadbeat implicit switching + disturbance
estimate + heading corrector) and ``robust`` (``precise`` with the neighbors' acceleration low-pass,
a low-passed estimate and a 4-period implicit horizon); under noise also ``paper`` and ``precise``
with only the acceleration low-pass (``+lp``, accel_lowpass_s = LOWPASS_S). Each variant runs
under every ``--guidance`` (the ``guidance`` column, docs/guidance.md): ``none`` (the paper's
ODE (7)) and ``los`` (line-of-sight corrected).

    PYTHONPATH=hetform_agent:hetform_sim:hetform_bringup .venv/bin/python bench/accuracy.py \\
        [--scenarios example1_pentagram] [--rates 100] [--noise none realistic] [--variants paper precise] \\
        [--guidance none los] [--current 0.1]

A full table is 84 runs: about 15 minutes on an idle 2-core machine, far more on a busy one.
"""
from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np
import yaml

from hetform_bringup.plain_loop import RunResult, run_scenario
from hetform_bringup.scenario import Scenario, loads, resolve

SCENARIOS = ("example1_pentagram", "example2_triangle", "line_abreast")
GUIDANCES = ("none", "los")
RATES_HZ = (100.0, 50.0)
NOISES = ("none", "realistic")
REPORT_TIMES_S = (25.0, 30.0, 45.0, 60.0)
WINDOW_S = 5.0
SETTLE_M = (0.1, 0.01)
LOWPASS_S = 0.1
"""Time constant of the neighbors' acceleration low-pass in the ``+lp`` variants [s]."""


def controller_section(variant: str, guidance: str) -> dict[str, Any]:
    """The scenario's ``controller:`` section of a variant (a preset name, optionally with ``+lp``)
    under a guidance."""
    preset, _, extra = variant.partition("+")
    section: dict[str, Any] = {"preset": preset, "guidance": guidance}
    if extra == "lp":
        section["accel_lowpass_s"] = LOWPASS_S
    elif extra:
        raise SystemExit(f"unknown variant suffix +{extra} (known: +lp)")
    return section


def scenario_variant(name: str, rate_hz: float, variant: str, noise: str, guidance: str = "none",
                     current_mps2: float = 0.0) -> Scenario:
    """A shipped scenario at another control rate, with a controller variant, a guidance, a noise
    preset and a constant current on the vessels (``disturbance.current_mps2``, 0 = the scenario's).

    It is re-validated from YAML, so every rate-aware default (phi, link_timeout_s) follows the rate,
    and it runs through the same scenario -> parameters -> node/simulator parsing as ``hetform run``.
    """
    document = yaml.safe_load(resolve(name).read_text(encoding="utf-8"))
    document.setdefault("timing", {})["control_rate_hz"] = float(rate_hz)
    document["controller"] = controller_section(variant, guidance)
    document["noise"] = {"preset": noise}
    if current_mps2:
        document.setdefault("disturbance", {})["current_mps2"] = float(current_mps2)
    return loads(yaml.safe_dump(document), source=f"{name}@{rate_hz:g}Hz", name=name)


def follower_errors(result: RunResult) -> np.ndarray:
    """|e_i| per follower (columns) at every sample (rows), from the ground truth."""
    e = result.formation_error[:, result.followers, :2]
    return np.sqrt(np.sum(e * e, axis=2))


def settling_time(t: np.ndarray, rms: np.ndarray, threshold: float) -> float:
    """First instant after which rms stays below threshold to the end (NaN if it never does)."""
    above = np.nonzero(rms >= threshold)[0]
    if above.size == 0:
        return float(t[0])
    last = above[-1]
    return float(t[last + 1]) if last + 1 < t.size else math.nan


def metrics(t: np.ndarray, errors: np.ndarray, duration_s: float) -> dict[str, float]:
    """The table's numbers from the ground-truth errors (module docstring)."""
    rms = np.sqrt(np.mean(errors ** 2, axis=1))
    out: dict[str, float] = {}
    for at in REPORT_TIMES_S:
        k = int(round(at / (t[1] - t[0])))
        out[f"{at:g}s"] = float(rms[k]) if at <= duration_s + 1e-9 and k < t.size else math.nan
    window = t >= duration_s - WINDOW_S - 1e-9
    out["window"] = float(np.sqrt(np.mean(errors[window] ** 2))) if window.any() and t[-1] >= duration_s - 1e-9 \
        else math.nan
    out["max"] = float(errors[window].max()) if window.any() and t[-1] >= duration_s - 1e-9 else math.nan
    for threshold in SETTLE_M:
        out[f"settle{threshold:g}"] = settling_time(t, rms, threshold) if t[-1] >= duration_s - 1e-9 else math.nan
    return out


def per_agent(followers: tuple[int, ...], t: np.ndarray, errors: np.ndarray, duration_s: float) -> str:
    """Window RMS per follower, for locating the remaining error."""
    window = t >= duration_s - WINDOW_S - 1e-9
    values = np.sqrt(np.mean(errors[window] ** 2, axis=0))
    return " ".join(f"{i}:{1000 * v:.1f}" for i, v in zip(followers, values))


def _fmt(value: float, scale: float = 1.0, digits: int = 4) -> str:
    return "-" if math.isnan(value) else f"{value * scale:.{digits}f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS))
    parser.add_argument("--rates", nargs="+", type=float, default=list(RATES_HZ), help="control rates [Hz]")
    parser.add_argument("--noise", nargs="+", default=list(NOISES), choices=NOISES)
    parser.add_argument("--variants", nargs="+", default=None,
                        help="controller variants (default: paper precise robust, and the +lp ones under noise)")
    parser.add_argument("--guidance", nargs="+", default=list(GUIDANCES), choices=GUIDANCES)
    parser.add_argument("--current", type=float, default=0.0,
                        help="constant current on every vessel, disturbance.current_mps2 [m/s^2]")
    parser.add_argument("--duration", type=float, default=None, help="simulated time [s] (default: the scenario's)")
    parser.add_argument("--per-agent", action="store_true", help="also print the window RMS per follower [mm]")
    args = parser.parse_args()
    header = (f"{'scenario':<19} {'Hz':>4} {'noise':<9} {'variant':<11} {'guidance':<8} "
              + " ".join(f"{f'@{at:g}s':>8}" for at in REPORT_TIMES_S)
              + f" {'win RMS':>8} {'win max':>8} {'t<0.1m':>7} {'t<1cm':>7} {'wall':>6}")
    print("RMS formation error over followers [m], from the ground truth; window = last 5 s; settling [s]")
    print(header)
    sys.stdout.flush()
    details = []
    for name in args.scenarios:
        for rate in args.rates:
            for noise in args.noise:
                variants = args.variants or (["paper", "precise", "robust"] if noise == "none"
                                             else ["paper", "precise", "paper+lp", "precise+lp", "robust"])
                for variant, guidance in ((v, g) for v in variants for g in args.guidance):
                    scenario = scenario_variant(name, rate, variant, noise, guidance, args.current)
                    duration = args.duration or scenario.timing.duration_s
                    result = run_scenario(scenario, duration_s=duration)
                    t, errors = result.t, follower_errors(result)
                    values = metrics(t, errors, duration)
                    line = (f"{name:<19} {rate:>4g} {noise:<9} {variant:<11} {guidance:<8} "
                            + " ".join(f"{_fmt(values[f'{at:g}s']):>8}" for at in REPORT_TIMES_S)
                            + f" {_fmt(values['window']):>8} {_fmt(values['max']):>8}"
                            + f" {_fmt(values['settle0.1'], digits=2):>7} {_fmt(values['settle0.01'], digits=2):>7}"
                            + f" {result.wall_s:6.1f}")
                    if result.diverged:
                        line += f"  {result.diverged}"
                    print(line)
                    sys.stdout.flush()
                    if args.per_agent and not result.diverged:
                        followers = tuple(int(i) for i in result.ids[result.followers])
                        details.append(f"{name} {rate:g}Hz {noise} {variant} {guidance}: "
                                       + per_agent(followers, t, errors, duration))
    if details:
        print("\nwindow RMS per follower [mm]")
        print("\n".join(details))


if __name__ == "__main__":
    main()
