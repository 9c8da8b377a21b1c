"""Writing a bag folder: ``<name>_0.mcap`` (zstd chunks, written through) and ``metadata.yaml``.

Chunks are small and every finished chunk goes straight to the OS, and an open chunk is closed
after a second, so a killed recorder loses at most the chunk it had open.
"""
from __future__ import annotations

import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import yaml
from mcap.writer import CompressionType, Writer

from hetform_bringup.interfaces import InterfaceError, msg_definition, normalise_type, type_hash

from .bag_layout import (
    HETFORM_METADATA_RECORD, LIBRARY, METADATA_FILE, METADATA_VERSION, ROS_DISTRO, STORAGE_ID, BagError,
)
from .bag_qos import DEFAULT_QOS, QosSpec, parse_qos_yaml, qos_yaml

DEFAULT_CHUNK_SIZE = 256 * 1024
DEFAULT_FLUSH_INTERVAL_S = 1.0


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
