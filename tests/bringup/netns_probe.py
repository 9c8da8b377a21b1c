"""A DDS probe that the multi-host tests start inside an emulated host's namespace.

``graph ID...``: wait until each agent's controller is discovered with its subscriptions, then
print them as JSON ({id: [topic, ...]}). ``until T``: exit 0 once a ``/sim/ground_truth``
stamped >= T seconds has been received. Both exit 2 after TIMEOUT_S.
"""
from __future__ import annotations

import json
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from hetform_agent.topics import GROUND_TRUTH_TOPIC
from hetform_msgs.msg import GroundTruth

TIMEOUT_S = 90.0
SETTLE_S = 3.0
"""Once every agent is seen, keep looking this long so late-discovered subscriptions count too."""


def main(argv: list[str]) -> int:
    rclpy.init()
    node = Node("probe")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    end = time.monotonic() + TIMEOUT_S
    try:
        if argv[0] == "until":
            latest = [0.0]
            node.create_subscription(GroundTruth, GROUND_TRUTH_TOPIC, lambda m: latest.__setitem__(
                0, max(latest[0], m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)), 10)
            while latest[0] < float(argv[1]):
                if time.monotonic() > end:
                    return 2
                executor.spin_once(timeout_sec=0.1)
            return 0
        ids = [int(a) for a in argv[1:]]
        seen: dict[int, list[str]] = {}
        settle_end = None
        while settle_end is None or time.monotonic() < settle_end:
            if time.monotonic() > end:
                return 2
            executor.spin_once(timeout_sec=0.1)
            for i in ids:
                try:
                    seen[i] = sorted(name for name, _ in node.get_subscriber_names_and_types_by_node(
                        "controller", f"/agent_{i}"))
                except Exception:  # noqa: BLE001 - not discovered yet
                    continue
            if settle_end is None and all(seen.get(i) for i in ids):
                settle_end = time.monotonic() + SETTLE_S
        print(json.dumps(seen), flush=True)
        return 0
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
