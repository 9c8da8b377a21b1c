"""Bags in the rosbag2 layout with MCAP storage: write, read, and recover after a crash.

A bag is a folder ``<name>/`` holding ``metadata.yaml`` (rosbag2 version 9) and
``<name>_0.mcap`` (profile ``ros2``; one ``ros2msg`` schema per type with the full definition
text; one ``cdr`` channel per topic whose metadata carries ``offered_qos_profiles`` and
``topic_type_hash``; zstd chunks). ``ros2 bag``, rosbags (``AnyReader``), mcap_ros2 and
Foxglove all open it. ``log_time`` is the recorder's receive time, ``publish_time`` the
source timestamp. Text attachments (the scenario, the generated parameter files) and a
``hetform`` metadata record make a bare ``.mcap`` explain itself; ``custom_data`` in
``metadata.yaml`` repeats the same strings.

Chunks are small (256 KiB before compression), every finished chunk goes straight to the OS,
and an open chunk is closed after a second, so a killed recorder loses at most the chunk it
had open; :func:`recover` reads such a file up to its last complete chunk and can write it out
again as a finalised bag.

This module has no ROS dependency beyond the interface files (``interfaces.py``): QoS
profiles are plain :class:`QosSpec` values here, laid out and parsed by rosbags' rosbag2
metadata functions (``dump_qos_v9``, ``parse_qos``), so ``offered_qos_profiles`` is exactly
what rosbags and ``ros2 bag`` read.

This module is the entry point (and ``python -m hetform_bringup.bag recover``); the parts are
:mod:`~hetform_bringup.bag_layout` (names, errors, records, CDR stamps),
:mod:`~hetform_bringup.bag_qos`, :mod:`~hetform_bringup.bag_writer`,
:mod:`~hetform_bringup.bag_reader` and :mod:`~hetform_bringup.bag_recover`.
"""
from __future__ import annotations

import sys
from typing import Sequence

from hetform_agent.common import EXIT_FAILED, EXIT_OK

from .bag_layout import (
    BAG_ARGUMENT_HELP, HETFORM_METADATA_RECORD, LIBRARY, METADATA_FILE, METADATA_VERSION, ROS_DISTRO, STORAGE_ID,
    BagError, BagMessage, TopicInfo, header_stamp_ns, stamp_first,
)
from .bag_qos import DEFAULT_QOS, INFINITE_NS, QosSpec, parse_qos_yaml, qos_yaml
from .bag_reader import BagReader
from .bag_recover import Recovery, recover
from .bag_writer import DEFAULT_CHUNK_SIZE, DEFAULT_FLUSH_INTERVAL_S, BagWriter


def bag_main(argv: Sequence[str] | None = None) -> int:
    """``python -m hetform_bringup.bag recover BAG OUT``: rescue a recording that was killed."""
    import argparse
    parser = argparse.ArgumentParser(prog="python -m hetform_bringup.bag")
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("recover", help="read a truncated recording up to its last chunk and write a new bag")
    rec.add_argument("bag", help="the damaged bag folder or .mcap file")
    rec.add_argument("out", help="the bag folder to write")
    args = parser.parse_args(argv)
    try:
        result = recover(args.bag, args.out)
    except BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_FAILED
    state = "complete" if result.complete else f"truncated ({result.stopped_by})"
    print(f"{args.bag}: {state}; {len(result.messages)} messages recovered into {result.output}")
    for topic, count in sorted(result.counts.items()):
        print(f"  {topic:<56} {count:>8}")
    return EXIT_OK


__all__ = [
    "BAG_ARGUMENT_HELP", "DEFAULT_CHUNK_SIZE", "DEFAULT_FLUSH_INTERVAL_S", "DEFAULT_QOS", "HETFORM_METADATA_RECORD",
    "INFINITE_NS",
    "LIBRARY", "METADATA_FILE", "METADATA_VERSION", "ROS_DISTRO", "STORAGE_ID", "BagError", "BagMessage",
    "BagReader", "BagWriter", "QosSpec", "Recovery", "TopicInfo", "bag_main", "header_stamp_ns", "parse_qos_yaml",
    "qos_yaml", "recover", "stamp_first",
]


if __name__ == "__main__":
    sys.exit(bag_main())
