"""What every part of the bag code shares: the rosbag2 layout's names, the error, the records
read back, and the stamp of a CDR message read without decoding it.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

from hetform_agent.common import stamp_to_ns

from .bag_qos import QosSpec

METADATA_FILE = "metadata.yaml"
METADATA_VERSION = 9
STORAGE_ID = "mcap"
ROS_DISTRO = "jazzy"
LIBRARY = "hetform-bag"
HETFORM_METADATA_RECORD = "hetform"
# Where `hetform run` puts a run's bag inside its run folder, so that the run folder itself can
# be handed to report, plot and replay.
RUN_BAG_FOLDER = "bag"
RUN_SCENARIO_FILE = "scenario.yaml"
BAG_ARGUMENT_HELP = "bag folder, .mcap file, or the run folder that holds the bag"
# A Header (or a bare builtin_interfaces/Time) first: its stamp is the first 8 bytes after the
# 4-byte CDR encapsulation header.
_STAMP_FIRST_TYPES = ("std_msgs/Header", "builtin_interfaces/Time")


class BagError(Exception):
    """A bag that cannot be written or read: missing, not a bag, not finalised, bad topic."""


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag."""

    topic: str
    type_name: str
    message_count: int
    qos: tuple[QosSpec, ...]
    type_hash: str
    definition: str


@dataclass(frozen=True)
class BagMessage:
    """One recorded message: serialized CDR plus its times [ns] and publisher sequence number."""

    topic: str
    log_time_ns: int
    publish_time_ns: int
    sequence: int
    data: bytes


def stamp_first(definition: str) -> bool:
    """True if a message's first field is a Header or a Time, so :func:`header_stamp_ns` applies."""
    for line in definition.splitlines():
        line = line.split("#", 1)[0].strip()
        if line and "=" not in line:
            field_type = line.split()[0]
            return any(field_type in (t, t.split("/")[1]) for t in _STAMP_FIRST_TYPES)
    return False


def header_stamp_ns(data: bytes) -> int:
    """Stamp [ns] of a CDR message whose first field is a Header or a Time, without decoding it."""
    sec, nanosec = struct.unpack_from("<iI" if data[1] == 1 else ">iI", data, 4)
    return stamp_to_ns(sec, nanosec)
