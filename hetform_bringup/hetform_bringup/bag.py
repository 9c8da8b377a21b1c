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
"""
from __future__ import annotations

import os
import shutil
import struct
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator, Mapping, Sequence

import yaml
import zstandard
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Attachment, Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos

from hetform_agent.common import ns_to_stamp, stamp_to_ns
from hetform_bringup.interfaces import InterfaceError, msg_definition, normalise_type, type_hash

METADATA_FILE = "metadata.yaml"
METADATA_VERSION = 9
STORAGE_ID = "mcap"
ROS_DISTRO = "jazzy"
LIBRARY = "hetform-bag"
HETFORM_METADATA_RECORD = "hetform"
DEFAULT_CHUNK_SIZE = 256 * 1024
DEFAULT_FLUSH_INTERVAL_S = 1.0
# rclpy's Infinite duration, as rosbag2 writes it for the default deadline/lifespan/lease.
INFINITE_NS = 2**63 - 1
# A Header (or a bare builtin_interfaces/Time) first: its stamp is the first 8 bytes after the
# 4-byte CDR encapsulation header.
_STAMP_FIRST_TYPES = ("std_msgs/Header", "builtin_interfaces/Time")


class BagError(Exception):
    """A bag that cannot be written or read: missing, not a bag, not finalised, bad topic."""


@dataclass(frozen=True)
class QosSpec:
    """One offered QoS profile as rosbag2 stores it (lower-case policy names, times in ns)."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"
    liveliness: str = "automatic"
    deadline_ns: int = INFINITE_NS
    lifespan_ns: int = INFINITE_NS
    liveliness_lease_duration_ns: int = INFINITE_NS
    avoid_ros_namespace_conventions: bool = False

    def as_dict(self) -> dict:
        """The rosbag2 v9 mapping (``offered_qos_profiles`` list item)."""
        return dict(dump_qos_v9([self.to_rosbags()])[0])

    def to_rosbags(self) -> Qos:
        """The same profile as a rosbags ``Qos`` (a policy name rosbags does not know is UNKNOWN)."""
        def policy(kind, name: str):
            return kind.__members__.get(name.upper(), kind.UNKNOWN)
        return Qos(policy(QosHistory, self.history), self.depth, policy(QosReliability, self.reliability),
                   policy(QosDurability, self.durability), _qos_time(self.deadline_ns), _qos_time(self.lifespan_ns),
                   policy(QosLiveliness, self.liveliness), _qos_time(self.liveliness_lease_duration_ns),
                   self.avoid_ros_namespace_conventions)

    @classmethod
    def from_rosbags(cls, qos: Qos) -> "QosSpec":
        """Inverse of :meth:`to_rosbags`."""
        return cls(history=qos.history.name.lower(), depth=int(qos.depth), reliability=qos.reliability.name.lower(),
                   durability=qos.durability.name.lower(), liveliness=qos.liveliness.name.lower(),
                   deadline_ns=_time_ns(qos.deadline), lifespan_ns=_time_ns(qos.lifespan),
                   liveliness_lease_duration_ns=_time_ns(qos.liveliness_lease_duration),
                   avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions))

    @classmethod
    def from_dict(cls, item: Mapping) -> "QosSpec":
        """Inverse of :meth:`as_dict`; numeric policies (rosbag2 v8) become their names, missing keys
        their defaults."""
        return cls.from_rosbags(parse_qos([{**_DEFAULT_ITEM, **item}])[0])


def _qos_time(ns: int) -> QosTime:
    return QosTime(*ns_to_stamp(ns))


def _time_ns(time: QosTime) -> int:
    return stamp_to_ns(int(time.sec), int(time.nsec))


def qos_yaml(profiles: Sequence[QosSpec]) -> str:
    """``offered_qos_profiles`` text of a channel, in rosbag2 v9 form (one list item per publisher).

    The mapping is rosbags' (``dump_qos_v9``); block style with flow-style times, as rosbag2 writes it.
    """
    if not profiles:
        return ""
    return yaml.safe_dump(dump_qos_v9([q.to_rosbags() for q in profiles]), sort_keys=False, default_flow_style=None)


def parse_qos_yaml(text: str) -> list[QosSpec]:
    """Inverse of :func:`qos_yaml` (also accepts rosbag2 v8 numeric policies)."""
    items = yaml.safe_load(text) if text else None
    return [QosSpec.from_dict(item) for item in items or []]


DEFAULT_QOS = QosSpec()
_DEFAULT_ITEM = DEFAULT_QOS.as_dict()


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


class _WriteThrough:
    """A file whose every write reaches the OS at once: a killed process loses only the open chunk.

    The MCAP writer buffers messages in its chunk builder and writes whole records, so this
    costs one system call per chunk, not per message.
    """

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._position = 0

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view):]
        self._position += len(data)
        return len(data)

    def tell(self) -> int:
        return self._position

    def flush(self) -> None:
        """Nothing is buffered here."""

    def close(self) -> None:
        os.close(self._fd)


@dataclass
class _ChannelState:
    topic: str
    type_name: str
    qos: str
    type_hash: str
    count: int = 0


class BagWriter:
    """Writes one bag folder; call :meth:`finish` (or use it as a context manager) to finalise it.

    :param path: the bag folder to create (its name names the ``.mcap`` file).
    :param chunk_size: uncompressed bytes per chunk before it is compressed and written.
    :param flush_interval_s: also close the open chunk once the last flush is this old (wall
        time; see :meth:`flush_if_due`), so a slow topic never sits unwritten for long.
    :param overwrite: replace an existing bag folder instead of refusing.
    :raises BagError: the folder exists (and ``overwrite`` is false) or cannot be created.
    """

    def __init__(self, path: str | os.PathLike, *, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 flush_interval_s: float = DEFAULT_FLUSH_INTERVAL_S, overwrite: bool = False,
                 library: str = LIBRARY) -> None:
        self.path = Path(path)
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            if not overwrite:
                raise BagError(f"{self.path} already exists")
            if self.path.is_dir():
                shutil.rmtree(self.path)
            else:
                self.path.unlink()
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self.mcap_path = self.path / f"{self.path.name}_0.mcap"
            self._file = _WriteThrough(self.mcap_path)
        except OSError as exc:
            raise BagError(f"cannot create bag {self.path}: {exc.strerror}") from exc
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library=library)
        self._flush_interval_s = flush_interval_s
        self._last_flush = time.monotonic()
        self._schemas: dict[str, int] = {}
        self._channels: dict[int, _ChannelState] = {}
        self._by_topic: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._finished = False
        self.custom_data: dict[str, str] = {}

    def add_channel(self, topic: str, type_name: str, qos: Sequence[QosSpec] | str = (DEFAULT_QOS,)) -> int:
        """Register a topic of a message type; returns the channel id for :meth:`write`.

        :param qos: the publishers' offered profiles (or their YAML text), stored verbatim in both
            the channel metadata and ``metadata.yaml`` (rosbags pairs the two by equality).
        :raises BagError: the topic is already in the bag, or its type is not installed.
        """
        if topic in self._by_topic:
            raise BagError(f"topic {topic} is already in the bag")
        try:
            full = normalise_type(type_name)
            if full not in self._schemas:
                self._schemas[full] = self._writer.register_schema(
                    name=full, encoding="ros2msg", data=msg_definition(full).encode())
            digest = type_hash(full)
        except InterfaceError as exc:
            raise BagError(str(exc)) from exc
        qos_text = qos if isinstance(qos, str) else qos_yaml(qos)
        channel_id = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self._schemas[full],
            metadata={"offered_qos_profiles": qos_text, "topic_type_hash": digest})
        self._channels[channel_id] = _ChannelState(topic, full, qos_text, digest)
        self._by_topic[topic] = channel_id
        return channel_id

    def write(self, channel_id: int, data: bytes, log_time_ns: int, publish_time_ns: int | None = None,
              sequence: int = 0) -> None:
        """Append one serialized (CDR) message.

        :param log_time_ns: receive time (the recorder's clock).
        :param publish_time_ns: source time; defaults to ``log_time_ns``.
        :param sequence: the publisher's sequence number, if known (kept modulo 2**32).
        """
        self._writer.add_message(
            channel_id=channel_id, log_time=log_time_ns, data=data,
            publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
            sequence=sequence & 0xFFFFFFFF)
        self._channels[channel_id].count += 1
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        self._end_ns = max(self._end_ns, log_time_ns)
        self.flush_if_due()

    def flush_if_due(self) -> None:
        """Close the open chunk and hand it to the OS if the last flush is ``flush_interval_s`` old.

        A recorder also calls this from a timer, so a chunk never waits for the next message.
        """
        now = time.monotonic()
        if not self._finished and now - self._last_flush > self._flush_interval_s:
            self._writer.flush()
            self._last_flush = now

    def attach(self, name: str, data: bytes | str, media_type: str = "text/plain", log_time_ns: int = 0) -> None:
        """Store a file (e.g. the scenario YAML) as an MCAP attachment, written at once."""
        payload = data.encode() if isinstance(data, str) else bytes(data)
        self._writer.add_attachment(create_time=time.time_ns(), log_time=log_time_ns, name=name,
                                    media_type=media_type, data=payload)

    @property
    def counts(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        return {c.topic: c.count for c in self._channels.values()}

    def channel_id(self, topic: str) -> int | None:
        """The channel id of ``topic``, or None if it has none yet."""
        return self._by_topic.get(topic)

    @property
    def finished(self) -> bool:
        """True once :meth:`finish` has run."""
        return self._finished

    def finish(self) -> Path:
        """Write the MCAP summary and ``metadata.yaml``; idempotent. Returns the bag folder."""
        if self._finished:
            return self.path
        self._finished = True
        if self.custom_data:
            self._writer.add_metadata(HETFORM_METADATA_RECORD, dict(self.custom_data))
        self._writer.finish()
        self._file.close()
        _write_metadata_yaml(self.path, self.mcap_path.name, list(self._channels.values()),
                             self._start_ns or 0, self._end_ns, self.custom_data)
        return self.path

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.finish()


class _LiteralDumper(yaml.SafeDumper):
    """Multi-line strings (the scenario text) as YAML literal blocks, readable in the file."""


_LiteralDumper.add_representer(
    str, lambda dumper, s: dumper.represent_scalar("tag:yaml.org,2002:str", s, style="|" if "\n" in s else None))


def _write_metadata_yaml(path: Path, mcap_name: str, channels: list[_ChannelState], start_ns: int, end_ns: int,
                         custom_data: Mapping[str, str]) -> None:
    total = sum(c.count for c in channels)
    duration = end_ns - start_ns if total else 0
    info = {
        "version": METADATA_VERSION,
        "storage_identifier": STORAGE_ID,
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start_ns if total else 0},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {"name": c.topic, "type": c.type_name, "serialization_format": "cdr",
                                "offered_qos_profiles": [q.as_dict() for q in parse_qos_yaml(c.qos)],
                                "type_description_hash": c.type_hash},
             "message_count": c.count}
            for c in channels],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [mcap_name],
        "files": [{"path": mcap_name, "starting_time": {"nanoseconds_since_epoch": start_ns if total else 0},
                   "duration": {"nanoseconds": duration}, "message_count": total}],
        "custom_data": dict(custom_data) or None,
        "ros_distro": ROS_DISTRO,
    }
    text = yaml.dump({"rosbag2_bagfile_information": info}, Dumper=_LiteralDumper, sort_keys=False,
                     allow_unicode=True, width=100)
    (path / METADATA_FILE).write_text(text, encoding="utf-8")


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


def _resolve(path: str | os.PathLike) -> tuple[Path, Path, dict | None]:
    """(bag folder or file, .mcap file, parsed metadata.yaml or None)."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such bag")
    if path.is_file():
        if path.name == METADATA_FILE:
            return _resolve(path.parent)
        return path, path, None
    meta_file = path / METADATA_FILE
    if not meta_file.is_file():
        if list(path.glob("*.mcap")):
            raise BagError(f"{path}: no {METADATA_FILE}, the recording was not finalised "
                           f"(recover it: python -m hetform_bringup.bag recover {path} OUT)")
        raise BagError(f"{path}: not a bag (no {METADATA_FILE})")
    try:
        meta = yaml.safe_load(meta_file.read_text(encoding="utf-8"))["rosbag2_bagfile_information"]
        files = meta["relative_file_paths"]
    except (yaml.YAMLError, KeyError, TypeError) as exc:
        raise BagError(f"{meta_file}: not rosbag2 metadata ({exc})") from exc
    if meta.get("storage_identifier") != STORAGE_ID or len(files) != 1:
        raise BagError(f"{path}: only single-file MCAP bags are supported")
    mcap_path = path / Path(files[0]).name
    if not mcap_path.is_file():
        raise BagError(f"{path}: {mcap_path.name} is missing")
    return path, mcap_path, meta


class BagReader:
    """Reads a finalised bag folder (or a bare ``.mcap`` file).

    :raises BagError: missing, not a bag, or not finalised.
    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path, self.mcap_path, meta = _resolve(path)
        self._file = open(self.mcap_path, "rb")
        try:
            self._reader = make_reader(self._file)
            summary = self._reader.get_summary()
            records = list(self._reader.iter_metadata())
            attachments = list(self._reader.iter_attachments())
        except (McapError, struct.error, ValueError, OSError) as exc:
            self._file.close()
            raise BagError(f"{self.mcap_path}: not a finalised MCAP file ({exc.__class__.__name__})") from exc
        if summary is None:
            self._file.close()
            raise BagError(f"{self.mcap_path}: MCAP file without a summary section")
        counts = summary.statistics.channel_message_counts if summary.statistics else {}
        self.topics: dict[str, TopicInfo] = {}
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            self.topics[channel.topic] = TopicInfo(
                topic=channel.topic, type_name=schema.name if schema else "",
                message_count=counts.get(channel.id, 0),
                qos=tuple(parse_qos_yaml(channel.metadata.get("offered_qos_profiles", ""))),
                type_hash=channel.metadata.get("topic_type_hash", ""),
                definition=schema.data.decode() if schema else "")
        self.custom_data: dict[str, str] = {}
        for record in records:
            if record.name == HETFORM_METADATA_RECORD:
                self.custom_data.update(record.metadata)
        if meta is not None:
            self.custom_data.update(meta.get("custom_data") or {})
        self.attachments: dict[str, bytes] = {a.name: a.data for a in attachments}
        stats = summary.statistics
        self.message_count = stats.message_count if stats else 0
        self.start_ns = stats.message_start_time if stats else 0
        self.end_ns = stats.message_end_time if stats else 0

    @property
    def counts(self) -> dict[str, int]:
        """Messages per topic."""
        return {t.topic: t.message_count for t in self.topics.values()}

    def check_topics(self, topics: Iterable[str]) -> list[str]:
        """The given topics, validated; raises :class:`BagError` naming the ones the bag lacks."""
        topics = list(topics)
        missing = [t for t in topics if t not in self.topics]
        if missing:
            raise BagError(f"not in {self.path}: {', '.join(missing)} (it has {len(self.topics)} topics)")
        return topics

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
        """Messages in log-time order (file order among equal times), optionally only some topics."""
        selected = None if topics is None else self.check_topics(topics)
        for _, channel, message in self._reader.iter_messages(topics=selected, log_time_order=True):
            yield BagMessage(channel.topic, message.log_time, message.publish_time, message.sequence, message.data)

    def close(self) -> None:
        """Close the file."""
        self._file.close()

    def __enter__(self) -> "BagReader":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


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
        return 1
    state = "complete" if result.complete else f"truncated ({result.stopped_by})"
    print(f"{args.bag}: {state}; {len(result.messages)} messages recovered into {result.output}")
    for topic, count in sorted(result.counts.items()):
        print(f"  {topic:<56} {count:>8}")
    return 0


if __name__ == "__main__":
    sys.exit(bag_main())
