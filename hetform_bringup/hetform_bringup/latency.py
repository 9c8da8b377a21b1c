"""Sensor-to-command latency of a run, from its bag (``docs/deployment.md``).

For agent i and step t_k the latency is the DDS source timestamp of the first
``/agent_<i>/cmd`` stamped t_k minus that of ``/agent_<i>/motion`` stamped t_k: the simulator
wrote the sample, the network carried it, the agent computed and wrote its answer. Both are
the publishers' wall clocks, the simulator's and the agent's, so across machines the figure is
only as good as their clock synchronisation: a negative latency means the agent's clock is
behind the simulator's, and :attr:`LatencyStats.negative` counts them. The emulated hosts
of ``--hosts`` share one kernel clock, so there the figure is exact. Commands answer the
samples they were computed from, so in lockstep the figure is the agent's compute and
network time and in realtime it also holds the wait for the next control tick.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from hetform_agent.common import EXIT_FAILED, EXIT_OK
from hetform_agent.topics import cmd_topic, motion_topic
from hetform_sim.timekeeping import latency_percentiles

from .bag import BAG_ARGUMENT_HELP, BagReader, header_stamp_ns
from .topic_patterns import I, topic_pattern

_TOPICS = {"motion": topic_pattern(motion_topic(I)), "cmd": topic_pattern(cmd_topic(I))}


@dataclass(frozen=True)
class LatencyStats:
    """Percentiles of a set of latencies [s]."""

    count: int
    p50_s: float
    p99_s: float
    max_s: float
    negative: int

    @classmethod
    def of(cls, latencies_s: np.ndarray) -> "LatencyStats":
        """The statistics of ``latencies_s`` (NaN figures when it is empty)."""
        x = np.asarray(latencies_s, dtype=float)
        return cls(int(x.size), *latency_percentiles(x, unit_s=1.0), int(np.sum(x < 0)))

    def line(self, label: str) -> str:
        """``label: p50 ... ms, p99 ... ms, max ... ms (n samples)``."""
        text = (f"{label}: p50 {self.p50_s * 1e3:.2f} ms, p99 {self.p99_s * 1e3:.2f} ms, max {self.max_s * 1e3:.2f} ms "
                f"({self.count} commands)")
        if self.negative:
            text += f"; {self.negative} before their sample: the hosts' clocks are not synchronised"
        return text


def pair_latencies(sample_ns: Mapping[int, int], command_ns: Mapping[int, int]) -> np.ndarray:
    """Latencies [s] of the commands that answer a known sample, in stamp order.

    :param sample_ns: stamp t_k [ns] -> source timestamp [ns] of the sample stamped t_k.
    :param command_ns: stamp t_k [ns] -> source timestamp [ns] of the first command stamped t_k.
    """
    stamps = sorted(set(sample_ns) & set(command_ns))
    return np.array([(command_ns[k] - sample_ns[k]) * 1e-9 for k in stamps], dtype=float)


def bag_latencies(bag: str | Path) -> dict[int, np.ndarray]:
    """Per agent id, its sensor-to-command latencies [s] from a bag with its motion and cmd topics.

    :raises BagError: not a readable bag.
    """
    firsts: dict[tuple[int, str], dict[int, int]] = {}
    with BagReader(bag) as reader:
        keys = {t: key for t in reader.topics if (key := _agent_topic(t)) is not None}
        for m in reader.messages(list(keys)):
            firsts.setdefault(keys[m.topic], {}).setdefault(header_stamp_ns(m.data), m.publish_time_ns)
    agents = sorted({i for i, kind in firsts if kind == "cmd" and (i, "motion") in firsts})
    return {i: pair_latencies(firsts[(i, "motion")], firsts[(i, "cmd")]) for i in agents}


def _agent_topic(topic: str) -> tuple[int, str] | None:
    """(agent id, ``motion`` or ``cmd``) of an agent's own motion or command topic, else None."""
    for kind, pattern in _TOPICS.items():
        match = pattern.match(topic)
        if match is not None:
            return int(match.group(1)), kind
    return None


def latency_lines(bag: str | Path) -> list[str]:
    """One line per agent and one for all of them, as ``bench/multihost.py`` prints them."""
    per_agent = bag_latencies(bag)
    lines = [LatencyStats.of(x).line(f"agent {i} sensor-to-command latency") for i, x in per_agent.items()]
    if per_agent:
        lines.append(LatencyStats.of(np.concatenate(list(per_agent.values()))).line("all agents"))
    return lines


def main(argv: list[str] | None = None) -> int:
    """``python -m hetform_bringup.latency BAG``: print :func:`latency_lines`; 1 and one line for a bad bag."""
    import argparse

    from .bag import BagError
    parser = argparse.ArgumentParser(prog="python -m hetform_bringup.latency", description=__doc__.splitlines()[0])
    parser.add_argument("bag", help=BAG_ARGUMENT_HELP)
    args = parser.parse_args(argv)
    try:
        lines = latency_lines(args.bag)
    except BagError as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_FAILED
    print("\n".join(lines) if lines else f"{args.bag}: no /agent_<i>/motion and /agent_<i>/cmd pairs recorded")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
