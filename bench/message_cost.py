"""What a message costs in rclpy on this machine, and what one step of a scenario costs in messages.

    .venv/bin/python bench/message_cost.py [SCENARIO] [--round-trips N]

1. Per message type of a lockstep step: median microseconds to construct it, to serialize it
   (rclpy's Python -> C conversion and CDR: what ``publish`` does before the DDS write) and to
   deserialize it (what a subscription does before its callback), via ``rclpy.serialization``,
   which runs the same typesupport code as publish and take.
2. End to end between two processes (Fast DDS shared memory on loopback, the EventsExecutor, the
   lockstep QoS: reliable, keep-last 100, transient local): a BodyMotion ping-pong; CPU per
   message on each side (getrusage) and the round-trip wall time.
3. Where a message's CPU goes, in one process (no transport, no wake-ups: a lower bound):
   a publish with no reader and with one, a take through the EventsExecutor as a message and
   as raw bytes; the difference of the two takes is rclpy building the Python message.
4. The scenario's message traffic per step (published + taken, by process kind) times the
   measured CPU per message: the CPU one step needs, against the two cores' budget at the
   control rate. This is the ceiling of a process-per-node lockstep run (docs/realtime.md).
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time

from machine import speed_line

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

ECHO_TOPIC, BACK_TOPIC = "/bench/message_cost/ping", "/bench/message_cost/pong"


def _median_us(function, repeat: int = 2000) -> float:
    """Median of 7 batches, microseconds per call."""
    batches = []
    for _ in range(7):
        start = time.perf_counter()
        for _ in range(repeat):
            function()
        batches.append((time.perf_counter() - start) / repeat * 1e6)
    return statistics.median(batches)


def message_table(vehicles: int) -> list[tuple[str, float, float, float]]:
    """(type, construct, serialize, deserialize) microseconds for the messages of one step."""
    from rclpy.serialization import deserialize_message, serialize_message

    from hetform_msgs.msg import BodyMotion, ControlInput, FormationStatus, GroundTruth, RelativePose, VehicleState
    from rosgraph_msgs.msg import Clock

    def ground_truth():
        return GroundTruth(vehicles=[VehicleState() for _ in range(vehicles)])

    rows = []
    for name, make in (("BodyMotion", BodyMotion), ("RelativePose", RelativePose), ("ControlInput", ControlInput),
                       ("FormationStatus", FormationStatus), ("rosgraph_msgs/Clock", Clock),
                       (f"GroundTruth ({vehicles} vehicles)", ground_truth)):
        msg = make()
        data = serialize_message(msg)
        repeat = 200 if name.startswith("GroundTruth") else 2000
        rows.append((name, _median_us(make, repeat), _median_us(lambda: serialize_message(msg), repeat),
                     _median_us(lambda: deserialize_message(data, type(msg)), repeat)))
    return rows


def _cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def _node(name: str, domain: int):
    import rclpy
    from rclpy.experimental import EventsExecutor
    if not rclpy.ok():
        rclpy.init(domain_id=domain)
    node = rclpy.create_node(name)
    executor = EventsExecutor()
    executor.add_node(node)
    return node, executor


def echo(domain: int, count: int) -> None:
    """The far side of the ping-pong: send every ping back; print its CPU per message pair."""
    from hetform_agent.topics import NO_PUBLISHER_EVENTS, NO_SUBSCRIPTION_EVENTS, sensor_qos
    from hetform_msgs.msg import BodyMotion
    node, executor = _node("message_cost_echo", domain)
    back = node.create_publisher(BodyMotion, BACK_TOPIC, sensor_qos("lockstep"), event_callbacks=NO_PUBLISHER_EVENTS)
    state = {"first": None, "done": False}

    def on_ping(msg) -> None:
        if state["first"] is None:
            state["first"] = _cpu_s()
        back.publish(msg)
        if msg.id == count:
            print(f"{(_cpu_s() - state['first']) / count * 1e6:.1f}", flush=True)
            state["done"] = True

    node.create_subscription(BodyMotion, ECHO_TOPIC, on_ping, sensor_qos("lockstep"),
                             event_callbacks=NO_SUBSCRIPTION_EVENTS)
    while not state["done"]:
        executor.spin_once(timeout_sec=0.5)


def ping_pong(domain: int, count: int) -> tuple[float, float, float]:
    """(round trip wall us, this side's CPU us, the echo's CPU us) per ping-pong of one BodyMotion."""
    from hetform_agent.topics import NO_PUBLISHER_EVENTS, NO_SUBSCRIPTION_EVENTS, sensor_qos
    from hetform_msgs.msg import BodyMotion
    echo_process = subprocess.Popen([sys.executable, __file__, "--echo", str(count), "--domain", str(domain)],
                                    stdout=subprocess.PIPE, text=True)
    node, executor = _node("message_cost_ping", domain)
    ping = node.create_publisher(BodyMotion, ECHO_TOPIC, sensor_qos("lockstep"), event_callbacks=NO_PUBLISHER_EVENTS)
    got = {"id": 0}
    node.create_subscription(BodyMotion, BACK_TOPIC, lambda m: got.__setitem__("id", m.id), sensor_qos("lockstep"),
                             event_callbacks=NO_SUBSCRIPTION_EVENTS)
    deadline = time.monotonic() + 30.0
    while ping.get_subscription_count() < 1 or node.count_publishers(BACK_TOPIC) < 1:
        executor.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise SystemExit("the echo process did not match within 30 s")
    time.sleep(1.0)
    msg = BodyMotion()
    cpu0, wall0 = _cpu_s(), time.perf_counter()
    for k in range(1, count + 1):
        msg.id = k
        ping.publish(msg)
        while got["id"] < k:
            executor.spin_once(timeout_sec=1.0)
    cpu1, wall1 = _cpu_s(), time.perf_counter()
    echo_cpu = float(echo_process.communicate(timeout=30)[0].strip())
    return (wall1 - wall0) / count * 1e6, (cpu1 - cpu0) / count * 1e6, echo_cpu


def one_process_split(domain: int, count: int) -> dict[str, float]:
    """CPU per BodyMotion [us] in one process, EventsExecutor, batches of 10: ``publish`` with no
    reader, ``publish to a reader``, and the take of each sample as a ``message`` and as ``raw``
    bytes (the lockstep QoS: reliable transient-local writer, best-effort reader)."""
    from rclpy.task import Future

    from hetform_agent.topics import NO_PUBLISHER_EVENTS, NO_SUBSCRIPTION_EVENTS, loop_reader_qos, sensor_qos
    from hetform_msgs.msg import BodyMotion
    node, executor = _node("message_cost_split", domain)
    writer_qos = sensor_qos("lockstep")
    reader_qos = loop_reader_qos(writer_qos, "lockstep", "best_effort")
    msg, out = BodyMotion(), {}
    for case, raw in (("no reader", None), ("message", False), ("raw", True)):
        topic = f"/bench/message_cost/split_{case.replace(' ', '_')}"
        publisher = node.create_publisher(BodyMotion, topic, writer_qos, event_callbacks=NO_PUBLISHER_EVENTS)
        taken = {"n": 0, "batch": Future()}

        def on_sample(_msg, taken=taken) -> None:
            taken["n"] += 1
            if taken["n"] % 10 == 0:
                taken["batch"].set_result(None)

        if raw is not None:
            node.create_subscription(BodyMotion, topic, on_sample, reader_qos, raw=raw,
                                     event_callbacks=NO_SUBSCRIPTION_EVENTS)
        publish_s = total_s = 0.0
        for batch in range(count // 10 + 20):  # the first 20 batches warm up
            start = _cpu_s()
            for _ in range(10):
                publisher.publish(msg)
            published = _cpu_s()
            if raw is not None:
                executor.spin_until_future_complete(taken["batch"], timeout_sec=5.0)
                if not taken["batch"].done():
                    raise SystemExit(f"the {case} subscription took nothing for 5 s")
                taken["batch"] = Future()
            if batch >= 20:
                publish_s += published - start
                total_s += _cpu_s() - start
        out["publish" if raw is None else "publish to a reader"] = publish_s / count * 1e6
        if raw is not None:
            out[case] = (total_s - publish_s) / count * 1e6
    return out


def step_traffic(scenario) -> dict[str, tuple[int, int]]:
    """Messages (published, taken) per lockstep step, by process kind, unrecorded."""
    edges = len(scenario.edges())
    agents = len(scenario.node_ids)
    gnss = 1 if scenario.leader.type == "vehicle" else 0  # a vehicle leader tracks its path by GNSS
    return {
        # /clock, ground truth, 2 per edge, GNSS, every own motion; every command back
        "simulator": (2 + 2 * edges + gnss + agents, agents),
        # cmd + status out (mode only on a change); own motion, 2 per edge, GNSS in (no /clock)
        "agents": (2 * agents, agents + 2 * edges + gnss),
        # progress out; ground truth in (mode changes only when they happen)
        "launcher": (1, 1),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="example1_pentagram")
    parser.add_argument("--round-trips", type=int, default=3000)
    parser.add_argument("--domain", type=int, default=93)
    parser.add_argument("--echo", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.echo is not None:
        echo(args.domain, args.echo)
        return
    from hetform_bringup.scenario import load, resolve
    scenario = load(resolve(args.scenario))
    vehicles = len(scenario.ids)
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    print(speed_line())
    print(f"{'message':28s} {'construct':>10s} {'serialize':>10s} {'deserialize':>12s}   [us, median]")
    for name, construct, serialize, deserialize in message_table(vehicles):
        print(f"{name:28s} {construct:10.1f} {serialize:10.1f} {deserialize:12.1f}")
    wall, cpu, echo_cpu = ping_pong(args.domain, args.round_trips)
    per_message = (cpu + echo_cpu) / 4  # each side publishes one and takes one message per round trip
    print(f"BodyMotion ping-pong between two processes ({args.round_trips} round trips): {wall:.0f} us wall "
          f"per round trip; CPU per round trip {cpu:.0f} us here, {echo_cpu:.0f} us in the echo: "
          f"{per_message:.0f} us per message published or taken")
    split = one_process_split(args.domain, args.round_trips)
    print(f"BodyMotion in one process ({args.round_trips} messages; no transport or wake-ups): publish "
          f"{split['publish']:.0f} us with no reader, {split['publish to a reader']:.0f} us to one; take "
          f"{split['message']:.0f} us as a message, {split['raw']:.0f} us as raw bytes: building the Python "
          f"message is {split['message'] - split['raw']:.0f} us of a take")
    period = 1.0 / scenario.timing.control_rate_hz
    total = 0
    print(f"{args.scenario}: messages per step (published + taken), {vehicles} vehicles, {len(scenario.edges())} edges")
    for kind, (published, taken) in step_traffic(scenario).items():
        total += published + taken
        print(f"  {kind:10s} {published:4d} + {taken:4d}")
    need = total * per_message * 1e-6
    print(f"  {total} message ends x {per_message:.0f} us = {need * 1e3:.1f} ms of CPU per step; two cores give "
          f"{2 * period * 1e3:.0f} ms per {period * 1e3:g} ms period: at most {2 * period / need:.2f}x real time "
          f"from messages alone")


if __name__ == "__main__":
    main()
