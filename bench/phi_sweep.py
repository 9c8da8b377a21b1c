"""Boundary-layer sweep: RMS formation error of one vessel (Eq. (29)) after convergence, at 100 Hz.

A vessel follows a virtual leader on a circle (offset (-2, 0)) under the paper's disturbances,
with the default 'remark3' law, for phi = 0.01, 0.05 and 0.1; it prints the RMS of the true
|e| (Eq. (5)) over the settled window, h k / phi (the sampled tanh layer is unstable at the
origin above 2, docs/design.md#boundary-layer), the chatter of the command (RMS of the step-to-step
change of tau1 and tau2 over the window) and the wall time per controller step.

    PYTHONPATH=hetform_agent:hetform_sim .venv/bin/python bench/phi_sweep.py [--radius 4 --rate 0.5]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "agent"))

from closed_loop_support import PAPER_DISTURBANCE, rms, run  # noqa: E402

from hetform_agent.controller import LINEAR_LAWS, ControllerConfig, ControlOutput, FormationController  # noqa: E402
from hetform_agent.offsets import Offset  # noqa: E402
from hetform_agent.paths import circle_path  # noqa: E402
from hetform_agent.vehicles import make_vehicle  # noqa: E402
from hetform_sim.world import Divergence, World  # noqa: E402
from hetform_sim.world_config import AgentConfig, EdgeConfig, LeaderConfig, WorldConfig  # noqa: E402


class TimedController:
    """A FormationController that accumulates the wall time of its steps."""

    def __init__(self, controller: FormationController) -> None:
        self.controller = controller
        self.seconds = 0.0
        self.steps = 0

    def step(self, own, samples) -> ControlOutput:
        start = time.perf_counter()
        out = self.controller.step(own, samples)
        self.seconds += time.perf_counter() - start
        self.steps += 1
        return out


def sweep_point(phi: float, radius: float, rate: float, duration_s: float, settle_s: float,
                period_s: float, law: str) -> tuple[float, float, float, float, float]:
    """RMS and max |e| after settle_s [m], RMS step change of tau1 and tau2, microseconds per step."""
    vessel = make_vehicle("vessel_diagonal", "eq29")
    offset = Offset.constant(-2.0, 0.0)
    world = World(WorldConfig(agents=(AgentConfig(1, vessel, (1.0, -1.0, 0.0), PAPER_DISTURBANCE),),
                              edges=(EdgeConfig(0, 1, 1.0, offset),),
                              leader=LeaderConfig("virtual", circle_path(radius, rate)),
                              control_period_s=period_s))
    config = ControllerConfig({0: (1.0, offset)}, phi=phi, linear_law=law, control_period_s=period_s)
    timed = TimedController(FormationController(vessel, config))
    trace = run(world, {1: timed}, duration_s)
    start = round(settle_s / period_s)
    settled = trace.errors[1][start:]
    outputs = trace.outputs[1][start - 1:]
    chatter = [rms([b.tau1 - a.tau1 for a, b in zip(outputs, outputs[1:])]),
               rms([b.tau2 - a.tau2 for a, b in zip(outputs, outputs[1:])])]
    return rms(settled), max(settled), *chatter, 1e6 * timed.seconds / timed.steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radius", type=float, default=4.0, help="circle radius [m]")
    parser.add_argument("--rate", type=float, default=0.5, help="circle rate [rad/s]")
    parser.add_argument("--duration", type=float, default=60.0, help="simulated time [s]")
    parser.add_argument("--settle", type=float, default=30.0, help="start of the RMS window [s]")
    parser.add_argument("--period", type=float, default=0.01, help="control period [s]")
    parser.add_argument("--law", default="remark3", choices=LINEAR_LAWS)
    parser.add_argument("--phi", type=float, nargs="+", default=[0.01, 0.05, 0.1])
    args = parser.parse_args()
    k1 = ControllerConfig({0: (1.0, Offset.constant(0.0, 0.0))}).k1
    print(f"vessel eq29, circle r = {args.radius} m at {args.rate} rad/s, {1 / args.period:.0f} Hz, "
          f"law {args.law}, RMS over [{args.settle}, {args.duration}] s")
    print(f"{'phi':>6} {'h*k/phi':>8} {'RMS |e| [m]':>12} {'max |e| [m]':>12} {'dtau1 RMS':>10} "
          f"{'dtau2 RMS':>10} {'us/step':>8}")
    for phi in args.phi:
        try:
            value, worst, chatter1, chatter2, micros = sweep_point(
                phi, args.radius, args.rate, args.duration, args.settle, args.period, args.law)
        except Divergence as err:  # a diverging plant is a result of the sweep, not a crash
            print(f"{phi:6.3f} {args.period * k1 / phi:8.2f}  diverged: {err}")
            continue
        print(f"{phi:6.3f} {args.period * k1 / phi:8.2f} {value:12.5f} {worst:12.5f} {chatter1:10.4f} "
              f"{chatter2:10.4f} {micros:8.1f}")


if __name__ == "__main__":
    main()
