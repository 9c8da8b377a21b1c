"""Reading a finalised bag folder (or a bare ``.mcap`` file)."""
from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import Iterable, Iterator

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader

from .bag_layout import (HETFORM_METADATA_RECORD, METADATA_FILE, RUN_BAG_FOLDER, RUN_SCENARIO_FILE, STORAGE_ID,
                         BagError, BagMessage, TopicInfo)
from .bag_qos import parse_qos_yaml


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
        if (path / RUN_BAG_FOLDER).is_dir():
            return _resolve(path / RUN_BAG_FOLDER)
        if (path / RUN_SCENARIO_FILE).is_file():
            raise BagError(f"{path}: a run folder without a bag (the run was not recorded)")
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
