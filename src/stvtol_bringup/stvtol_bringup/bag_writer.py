"""rosbag2 directory writer with MCAP storage, fed with raw CDR payloads (docs/design.md §9).

Layout (what ``ros2 bag record -s mcap`` produces, rosbag2 format version 9)::

    <dir>/metadata.yaml        written on close (and by ``stvtol-bag repair``)
    <dir>/<dir name>_0.mcap    profile ``ros2``; schemas ``ros2msg`` (ROS 2 .msg text with the
                               nested definitions), channels ``cdr`` with ``offered_qos_profiles``
                               and ``topic_type_hash`` metadata

Payloads are written exactly as received (never decoded). Messages go into CRC-checked MCAP chunks
of ``chunk_size`` bytes; :meth:`BagWriter.flush` closes the open chunk and pushes it to the file,
so a process killed without warning loses at most what arrived since the last flush — every
chunk already in the file stays readable (see :mod:`stvtol_bringup.bag_repair`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, Writer

from stvtol_bringup.msgdefs import MessageDefinitions

ROSBAG2_VERSION = 9
COMPRESSIONS = {
    "none": CompressionType.NONE,
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
}

#: rosbag2's QoS dict (metadata v9) for an unknown/offered profile.
QosDict = dict[str, Any]


def qos_dict(
    reliability: str = "reliable",
    durability: str = "volatile",
    history: str = "keep_last",
    depth: int = 1000,
) -> QosDict:
    """A rosbag2 v9 ``offered_qos_profiles`` entry (infinite deadline/lifespan/lease)."""
    infinite = {"sec": 2147483647, "nsec": 4294967295}
    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(infinite),
        "lifespan": dict(infinite),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(infinite),
        "avoid_ros_namespace_conventions": False,
    }


@dataclass
class TopicRecord:
    """One recorded topic (an MCAP channel) and its running statistics."""

    channel_id: int
    name: str
    msgtype: str
    rihs01: str
    qos_profiles: list[QosDict]
    message_count: int = 0


class BagWriter:
    """Write one rosbag2/MCAP bag directory; use as a context manager or call :meth:`close`."""

    def __init__(
        self,
        directory: str | os.PathLike[str],
        *,
        chunk_size: int = 256 * 1024,
        compression: str = "none",
        definitions: MessageDefinitions | None = None,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression '{compression}' is not one of {sorted(COMPRESSIONS)}")
        self.directory = Path(directory)
        if self.directory.exists() and any(self.directory.iterdir()):
            raise FileExistsError(f"{self.directory}: exists and is not empty; not overwriting")
        self.directory.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.directory / f"{self.directory.name}_0.mcap"
        self.definitions = definitions if definitions is not None else MessageDefinitions()
        self.compression = compression
        self._file = open(self.mcap_path, "xb")  # noqa: SIM115 - closed in close()
        self._mcap = Writer(
            self._file, chunk_size=chunk_size, compression=COMPRESSIONS[compression],
            enable_crcs=True,
        )
        self._mcap.start(profile="ros2", library="stvtol_bringup")
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, TopicRecord] = {}
        self._by_channel: dict[int, TopicRecord] = {}
        self.custom_data: dict[str, str] = {}
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.closed = False

    # -- set-up -------------------------------------------------------------------------------
    def add_topic(
        self,
        name: str,
        msgtype: str,
        qos_profiles: Sequence[QosDict] = (),
        *,
        schema_text: str | None = None,
        rihs01: str | None = None,
    ) -> int:
        """Register a topic and return its channel id (idempotent for the same name and type).

        The schema is the type's definition from :class:`MessageDefinitions` unless
        ``schema_text``/``rihs01`` are given (repair keeps the schema found in the damaged file).
        """
        existing = self.topics.get(name)
        if existing is not None:
            if existing.msgtype != msgtype:
                raise ValueError(
                    f"topic {name} already recorded as {existing.msgtype}, not {msgtype}"
                )
            return existing.channel_id
        if schema_text is None or rihs01 is None:
            definition = self.definitions.get(msgtype)
            schema_text, rihs01 = definition.text, definition.rihs01
        schema_id = self._schemas.get(msgtype)
        if schema_id is None:
            schema_id = self._mcap.register_schema(msgtype, "ros2msg", schema_text.encode())
            self._schemas[msgtype] = schema_id
        profiles = [dict(p) for p in qos_profiles]
        channel_id = self._mcap.register_channel(
            name,
            "cdr",
            schema_id,
            metadata={
                "offered_qos_profiles": yaml.safe_dump(profiles, sort_keys=False).strip()
                if profiles else "",
                "topic_type_hash": rihs01,
            },
        )
        record = TopicRecord(channel_id, name, msgtype, rihs01, profiles)
        self.topics[name] = record
        self._by_channel[channel_id] = record
        return channel_id

    def set_custom_data(self, key: str, value: str) -> None:
        """A string entry of metadata.yaml ``custom_data`` (e.g. the run info YAML)."""
        self.custom_data[str(key)] = str(value)

    # -- data ---------------------------------------------------------------------------------
    def write(
        self, channel_id: int, log_time_ns: int, data: bytes, publish_time_ns: int | None = None
    ) -> None:
        """Append one serialized (CDR) message; ``log_time_ns`` is the receive time [ns]."""
        record = self._by_channel[channel_id]
        self._mcap.add_message(
            channel_id=channel_id,
            log_time=int(log_time_ns),
            data=data,
            publish_time=int(log_time_ns if publish_time_ns is None else publish_time_ns),
            sequence=record.message_count,
        )
        record.message_count += 1
        if self.start_ns is None or log_time_ns < self.start_ns:
            self.start_ns = int(log_time_ns)
        if self.end_ns is None or log_time_ns > self.end_ns:
            self.end_ns = int(log_time_ns)

    @property
    def message_count(self) -> int:
        """Messages written so far (all topics)."""
        return sum(t.message_count for t in self.topics.values())

    def flush(self) -> None:
        """Close the open chunk and push it to the file (no fsync)."""
        if not self.closed:
            self._mcap.flush()

    # -- finish -------------------------------------------------------------------------------
    def metadata(self) -> dict[str, Any]:
        """The ``metadata.yaml`` content (rosbag2 version 9) for what was written."""
        start = self.start_ns or 0
        duration = max(0, (self.end_ns or 0) - start)
        count = self.message_count
        file_name = self.mcap_path.name
        return {
            "rosbag2_bagfile_information": {
                "version": ROSBAG2_VERSION,
                "storage_identifier": "mcap",
                "duration": {"nanoseconds": duration},
                "starting_time": {"nanoseconds_since_epoch": start},
                "message_count": count,
                "topics_with_message_count": [
                    {
                        "topic_metadata": {
                            "name": t.name,
                            "type": t.msgtype,
                            "serialization_format": "cdr",
                            "offered_qos_profiles": t.qos_profiles,
                            "type_description_hash": t.rihs01,
                        },
                        "message_count": t.message_count,
                    }
                    for t in self.topics.values()
                ],
                "compression_format": "",
                "compression_mode": "",
                "relative_file_paths": [file_name],
                "files": [
                    {
                        "path": file_name,
                        "starting_time": {"nanoseconds_since_epoch": start},
                        "duration": {"nanoseconds": duration},
                        "message_count": count,
                    }
                ],
                "custom_data": dict(self.custom_data),
                "ros_distro": "jazzy",
            }
        }

    def close(self) -> Path:
        """Finish the MCAP file (summary, indexes) and write metadata.yaml; returns the bag dir."""
        if self.closed:
            return self.directory
        self.closed = True
        info = self.metadata()
        self._mcap.add_metadata(
            "rosbag2",
            {"serialized_metadata": yaml.safe_dump(info["rosbag2_bagfile_information"])},
        )
        self._mcap.finish()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        write_metadata_yaml(self.directory, info)
        return self.directory

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_metadata_yaml(directory: Path, info: Mapping[str, Any]) -> Path:
    """Atomically write ``directory/metadata.yaml``."""
    target = directory / "metadata.yaml"
    temporary = directory / "metadata.yaml.tmp"
    temporary.write_text(yaml.safe_dump(dict(info), sort_keys=False), encoding="utf8")
    temporary.replace(target)
    return target
