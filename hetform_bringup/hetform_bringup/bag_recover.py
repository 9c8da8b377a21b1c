"""Recovering a recording that was killed: read a truncated ``.mcap`` up to its last complete chunk."""
from __future__ import annotations

import os
import struct
from dataclasses import dataclass, field
from pathlib import Path

import zstandard
from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from .bag_layout import HETFORM_METADATA_RECORD, BagError, BagMessage, TopicInfo
from .bag_qos import DEFAULT_QOS, parse_qos_yaml
from .bag_writer import BagWriter


@dataclass
class Recovery:
    """What :func:`recover` could read from a possibly truncated ``.mcap`` file."""

    topics: dict[str, TopicInfo]
    messages: list[BagMessage]
    attachments: dict[str, bytes]
    custom_data: dict[str, str]
    complete: bool                  # the footer was reached: the file was not truncated
    stopped_by: str = ""            # why reading stopped early (the first damaged record)
    output: Path | None = None
    counts: dict[str, int] = field(default_factory=dict)


def _mcap_file(path: Path) -> Path:
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        if len(files) != 1:
            raise BagError(f"{path}: expected one .mcap file, found {len(files)}")
        return files[0]
    if not path.is_file():
        raise BagError(f"{path}: no such bag")
    return path


def recover(path: str | os.PathLike, out: str | os.PathLike | None = None) -> Recovery:
    """Read a truncated MCAP (e.g. the recorder was SIGKILLed) up to its last complete record.

    Reads records sequentially with CRC checks and stops at the first incomplete or damaged
    one: a chunk is only used whole, so the result is every message of every chunk that
    reached the disk. With ``out``, writes them as a new finalised bag there.

    :param path: the bag folder or its ``.mcap`` file.
    :param out: a bag folder to write the recovered messages to (must not exist).
    :raises BagError: not an MCAP file at all.
    """
    mcap_path = _mcap_file(Path(path))
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[BagMessage] = []
    attachments: dict[str, bytes] = {}
    custom: dict[str, str] = {}
    complete, stopped_by = False, ""
    with open(mcap_path, "rb") as handle:
        try:
            for record in StreamReader(handle, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message) and record.channel_id in channels:
                    channel = channels[record.channel_id]
                    messages.append(BagMessage(channel.topic, record.log_time, record.publish_time,
                                               record.sequence, record.data))
                elif isinstance(record, Attachment):
                    attachments[record.name] = record.data
                elif isinstance(record, Metadata) and record.name == HETFORM_METADATA_RECORD:
                    custom.update(record.metadata)
            complete = True
        except (McapError, struct.error, ValueError, zstandard.ZstdError) as exc:
            if not schemas and not messages and not attachments and handle.tell() <= 8:
                raise BagError(f"{mcap_path}: not an MCAP file") from exc
            stopped_by = f"{exc.__class__.__name__} at byte {handle.tell()}"
    counts: dict[str, int] = {}
    for message in messages:
        counts[message.topic] = counts.get(message.topic, 0) + 1
    topics = {}
    for channel in channels.values():
        schema = schemas.get(channel.schema_id)
        topics[channel.topic] = TopicInfo(
            channel.topic, schema.name if schema else "", counts.get(channel.topic, 0),
            tuple(parse_qos_yaml(channel.metadata.get("offered_qos_profiles", ""))),
            channel.metadata.get("topic_type_hash", ""), schema.data.decode() if schema else "")
    result = Recovery(topics, messages, attachments, custom, complete, stopped_by, counts=counts)
    if out is not None:
        result.output = _write_recovered(result, mcap_path, Path(out))
    return result


def _write_recovered(recovery: Recovery, source: Path, out: Path) -> Path:
    with BagWriter(out) as writer:
        ids = {t.topic: writer.add_channel(t.topic, t.type_name, t.qos or (DEFAULT_QOS,))
               for t in recovery.topics.values()}
        for name, data in recovery.attachments.items():
            writer.attach(name, data)
        for m in recovery.messages:
            writer.write(ids[m.topic], m.data, m.log_time_ns, m.publish_time_ns, m.sequence)
        writer.custom_data.update(recovery.custom_data)
        writer.custom_data["hetform.recovered_from"] = str(source)
    return out
