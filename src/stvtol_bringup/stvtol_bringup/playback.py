"""ROS-free playback core: what to publish when, from a rosbag2 bag (docs/design.md §9 player).

Messages keep their recorded spacing: a message logged at bag time t is due at wall time
``wall_start + (t − t_begin) / rate`` with ``t_begin = t_first + start_offset`` (the start offset
skips the beginning of the bag). Payloads stay serialized (CDR bytes as recorded).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

from rosbags.interfaces import Connection, QosDurability, QosReliability
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError

from stvtol_bringup.contract import under_prefix

NS = 1_000_000_000


class BagOpenError(RuntimeError):
    """The bag cannot be played; the message names the path and the problem."""


@dataclass(frozen=True)
class PlayedTopic:
    """A recorded topic selected for playback and the name it goes out on."""

    source: str
    target: str
    msgtype: str
    reliable: bool
    transient_local: bool


@dataclass(frozen=True)
class PlaybackItem:
    """One message to publish: bag log time [ns], output topic, raw CDR bytes."""

    bag_time_ns: int
    topic: str
    data: bytes


def due_offset_ns(bag_time_ns: int, begin_ns: int, rate: float) -> int:
    """Wall-clock delay after the playback start at which a message is due [ns]."""
    return round((bag_time_ns - begin_ns) / rate)


def bag_time_at(wall_elapsed_ns: int, begin_ns: int, rate: float) -> int:
    """Bag time [ns] reached ``wall_elapsed_ns`` after the playback start (for /clock)."""
    return begin_ns + round(wall_elapsed_ns * rate)


class BagSource:
    """An opened bag with a topic selection and remapping; iterate with :meth:`items`."""

    def __init__(
        self,
        path: str | Path,
        selection: Sequence[str] = ("/",),
        remappings: dict[str, str] | None = None,
        exclude: Sequence[str] = (),
    ) -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise BagOpenError(f"{self.path}: no such bag directory")
        if not (self.path / "metadata.yaml").is_file():
            raise BagOpenError(
                f"{self.path}: no metadata.yaml (an interrupted recording? run "
                f"'stvtol-bag repair {self.path}')"
            )
        try:
            self.reader = Reader(self.path)
            self.reader.open()
        except (ReaderError, OSError, ValueError, KeyError) as error:
            raise BagOpenError(f"{self.path}: cannot open bag: {error}") from None
        remappings = remappings or {}
        self.connections: list[Connection] = []
        topics: dict[str, PlayedTopic] = {}
        for connection in self.reader.connections:
            name = connection.topic
            if name in exclude or not any(under_prefix(name, s) for s in selection):
                continue
            qos = list(getattr(connection.ext, "offered_qos_profiles", []) or [])
            reliable = not qos or all(q.reliability != QosReliability.BEST_EFFORT for q in qos)
            latched = bool(qos) and all(q.durability == QosDurability.TRANSIENT_LOCAL for q in qos)
            topics[name] = PlayedTopic(
                name, remappings.get(name, name), connection.msgtype, reliable, latched
            )
            self.connections.append(connection)
        if not self.connections:
            available = sorted({c.topic for c in self.reader.connections})
            raise BagOpenError(
                f"{self.path}: no recorded topic matches the selection {list(selection)} "
                f"(bag has {available})"
            )
        self.topics = topics
        self.first_ns = int(self.reader.start_time)
        # rosbags' end_time is exclusive (the last message's time + 1 ns).
        self.last_ns = int(self.reader.end_time) - 1

    def begin_ns(self, start_offset_s: float) -> int:
        """Bag time at which playback starts [ns]."""
        return self.first_ns + round(start_offset_s * NS)

    def items(self, start_offset_s: float = 0.0) -> Iterator[PlaybackItem]:
        """Selected messages from ``start_offset_s`` on, in log-time order."""
        begin = self.begin_ns(start_offset_s)
        try:
            for connection, timestamp, data in self.reader.messages(
                connections=self.connections, start=begin
            ):
                target = self.topics[connection.topic].target
                yield PlaybackItem(int(timestamp), target, bytes(data))
        except (ReaderError, OSError, ValueError) as error:
            raise BagOpenError(f"{self.path}: error while reading messages: {error}") from None

    def close(self) -> None:
        """Close the underlying reader."""
        self.reader.close()
