"""Read the streams of one stvtol run from a rosbag2/MCAP bag with rosbags (no ROS runtime).

Every message is reduced to its header stamp (integer ns; the sample time of docs/design.md §3) and
the numeric fields the metrics need, as numpy arrays. Problems — no such directory, no
metadata.yaml, a truncated or corrupted MCAP file, a payload that does not decode, a topic of the
wrong type, a bag without stvtol ground truth — raise :class:`AnalysisInputError` naming the file.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mcap.exceptions import McapError
from mcap.records import Message as McapMessage
from mcap.records import Statistics
from mcap.stream_reader import CRCValidationError, StreamReader
from numpy.typing import NDArray
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError
from rosbags.typesys import Stores, get_typestore

from stvtol_analysis.errors import AnalysisInputError

GROUND_TRUTH = "/stvtol/ground_truth/odom"
TRUE_DISTURBANCE = "/stvtol/ground_truth/disturbance"
OBSERVER_STATE = "/stvtol/observer/state"
OBSERVER_DISTURBANCE = "/stvtol/observer/disturbance"
REFERENCE = "/stvtol/controller/reference"
SETPOINT = "/stvtol/setpoint"
RUN_INFO = "/stvtol/run/info"
PLANT_STATUS = "/stvtol/plant/status"

#: Topics the analysis reads and the type each must have.
EXPECTED_TYPES = {
    GROUND_TRUTH: "nav_msgs/msg/Odometry",
    TRUE_DISTURBANCE: "geometry_msgs/msg/AccelStamped",
    OBSERVER_STATE: "nav_msgs/msg/Odometry",
    OBSERVER_DISTURBANCE: "geometry_msgs/msg/AccelStamped",
    REFERENCE: "nav_msgs/msg/Odometry",
    SETPOINT: "geometry_msgs/msg/PoseStamped",
    RUN_INFO: "std_msgs/msg/String",
    PLANT_STATUS: "diagnostic_msgs/msg/DiagnosticArray",
}

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)


@dataclass
class Series:
    """One topic: stamps [ns] (N,) and named float arrays with leading dimension N."""

    stamps: NDArray[np.int64]
    fields: dict[str, NDArray[np.float64]]

    def __len__(self) -> int:
        return int(self.stamps.shape[0])


@dataclass
class RunStreams:
    """What one bag holds for the analysis."""

    path: Path
    series: dict[str, Series] = field(default_factory=dict)
    run_info: dict[str, Any] = field(default_factory=dict)
    run_info_text: str = ""
    #: How the run ended, in the plant's words (its final status' ``outcome``: completed,
    #: diverged, hit the wind wall), and the reason; None when the bag does not say (a bag
    #: cut short, or recorded by an older plant).
    outcome: str | None = None
    outcome_reason: str = ""

    def has(self, topic: str) -> bool:
        """True when the topic was recorded with at least one message."""
        return topic in self.series and len(self.series[topic]) > 0


def _vector(v: Any) -> list[float]:
    return [float(v.x), float(v.y), float(v.z)]


def _stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def _extract(msgtype: str, message: Any) -> tuple[int, dict[str, list[float]]]:
    if msgtype == "nav_msgs/msg/Odometry":
        pose, twist = message.pose.pose, message.twist.twist
        o = pose.orientation
        return _stamp_ns(message.header), {
            "position": _vector(pose.position),
            "orientation": [float(o.x), float(o.y), float(o.z), float(o.w)],
            "linear": _vector(twist.linear),
            "angular": _vector(twist.angular),
        }
    if msgtype == "geometry_msgs/msg/AccelStamped":
        return _stamp_ns(message.header), {
            "linear": _vector(message.accel.linear),
            "angular": _vector(message.accel.angular),
        }
    if msgtype == "geometry_msgs/msg/PoseStamped":
        o = message.pose.orientation
        return _stamp_ns(message.header), {
            "position": _vector(message.pose.position),
            "orientation": [float(o.x), float(o.y), float(o.z), float(o.w)],
        }
    raise AssertionError(msgtype)  # pragma: no cover - EXPECTED_TYPES lists every case


def _check_directory(path: Path) -> Path:
    if not path.exists():
        raise AnalysisInputError(path, "no such bag directory")
    if path.is_file():
        raise AnalysisInputError(path, "is a file; give the bag directory (with metadata.yaml)")
    if not (path / "metadata.yaml").is_file():
        mcaps = sorted(path.glob("*.mcap"))
        hint = (f"; the recording was probably interrupted: run 'stvtol-bag repair {path}'"
                if mcaps else "")
        raise AnalysisInputError(path, f"no metadata.yaml: not a rosbag2 directory{hint}")
    try:
        metadata = yaml.safe_load((path / "metadata.yaml").read_text(encoding="utf8"))
        info = metadata["rosbag2_bagfile_information"]
        storage = info["storage_identifier"]
    except (yaml.YAMLError, KeyError, TypeError, UnicodeDecodeError) as error:
        raise AnalysisInputError(path / "metadata.yaml", f"not rosbag2 metadata ({error})") \
            from None
    if storage != "mcap":
        raise AnalysisInputError(path, f"storage is '{storage}', expected 'mcap'")
    for name in info.get("relative_file_paths") or []:
        if not (path / name).is_file():
            raise AnalysisInputError(path / name, "listed in metadata.yaml but missing")
    return path


def verify_mcap(mcap_file: Path) -> int:
    """Walk every record of ``mcap_file`` with the mcap library, checking CRCs and structure.

    rosbags reads messages through the summary's indexes and does not notice damaged data in
    between, so this pass runs first: it fails on a bad record, a chunk whose CRC does not
    match, or a message count that differs from the file's statistics record. Returns the
    number of messages.
    """
    messages = 0
    statistics: int | None = None
    try:
        with open(mcap_file, "rb") as stream:
            for record in StreamReader(stream, validate_crcs=True).records:
                if isinstance(record, McapMessage):
                    messages += 1
                elif isinstance(record, Statistics):
                    statistics = int(record.message_count)
    except (McapError, CRCValidationError, struct.error, ValueError, UnicodeDecodeError,
            IndexError, KeyError, MemoryError, OverflowError) as error:
        problem = f"{type(error).__name__}: {error}".rstrip(": ")
        raise AnalysisInputError(
            mcap_file, f"truncated or corrupted MCAP file ({problem}); if the recorder was "
            "killed, run 'stvtol-bag repair' on the bag directory") from None
    if statistics is not None and statistics != messages:
        raise AnalysisInputError(
            mcap_file, f"corrupted MCAP file: {messages} readable messages but the statistics "
            f"record says {statistics}")
    return messages


def _read_outcome(streams: RunStreams, message: Any) -> None:
    """Take the run's outcome from a plant status that carries one (the final status)."""
    for status in message.status:
        values = {kv.key: kv.value for kv in status.values}
        if values.get("outcome"):
            streams.outcome = str(values["outcome"])
            streams.outcome_reason = ("" if values["outcome"] == "completed"
                                      else str(status.message))


Rows = dict[str, tuple[list[int], dict[str, list[list[float]]]]]


def _open_checked(path: str | Path) -> tuple[Path, Path]:
    """The bag directory, checked, with every MCAP file verified; and the file named in errors."""
    bag = _check_directory(Path(path))
    mcap_name = next(iter(sorted(bag.glob("*.mcap"))), bag)
    for mcap_file in sorted(bag.glob("*.mcap")):
        verify_mcap(mcap_file)
    return bag, mcap_name


def _decoded(reader: Reader, wanted: list[Any], mcap_name: Path) -> Iterator[tuple[Any, Any]]:
    """(connection, message) of every message on ``wanted``; a payload that does not decode
    raises :class:`AnalysisInputError` naming its index and topic."""
    for index, (connection, _, raw) in enumerate(reader.messages(connections=wanted)):
        try:
            message = _TYPESTORE.deserialize_cdr(raw, connection.msgtype)
        except Exception as error:  # noqa: BLE001 - any decode failure is bad input
            raise AnalysisInputError(
                mcap_name, f"message {index} on {connection.topic} does not decode as "
                f"{connection.msgtype} (corrupted data?): {error}") from None
        yield connection, message


def _append(rows: Rows, topic: str, msgtype: str, message: Any) -> None:
    """Add one message's stamp and values to ``rows[topic]``."""
    stamp, values = _extract(msgtype, message)
    stamps, columns = rows.setdefault(topic, ([], {}))
    stamps.append(stamp)
    for key, value in values.items():
        columns.setdefault(key, []).append(value)


def _sorted_series(rows: Rows) -> dict[str, Series]:
    """Each topic's rows as a :class:`Series` in stamp order (stable)."""
    series = {}
    for topic, (stamps, columns) in rows.items():
        order = np.argsort(np.asarray(stamps, dtype=np.int64), kind="stable")
        series[topic] = Series(np.asarray(stamps, dtype=np.int64)[order],
                               {k: np.asarray(v, dtype=float)[order] for k, v in columns.items()})
    return series


def load_run(path: str | Path) -> RunStreams:
    """Read the analysis topics of the bag at ``path``; raises AnalysisInputError."""
    bag, mcap_name = _open_checked(path)
    streams = RunStreams(bag)
    rows: Rows = {}
    try:
        with Reader(bag) as reader:
            topics = {c.topic: c.msgtype for c in reader.connections}
            if GROUND_TRUTH not in topics:
                stvtol = sorted(t for t in topics if t.startswith("/stvtol/"))
                what = ("no stvtol topics at all: a bag from another project?"
                        if not stvtol else f"stvtol topics present: {stvtol}")
                raise AnalysisInputError(
                    bag, f"missing topic {GROUND_TRUTH} (the ground truth every metric needs); "
                    f"{what}")
            for topic, msgtype in topics.items():
                expected = EXPECTED_TYPES.get(topic)
                if expected is not None and msgtype != expected:
                    raise AnalysisInputError(
                        bag, f"topic {topic} has type {msgtype}, expected {expected}")
            wanted = [c for c in reader.connections if c.topic in EXPECTED_TYPES]
            for connection, message in _decoded(reader, wanted, mcap_name):
                if connection.topic == RUN_INFO:
                    streams.run_info_text = str(message.data)
                elif connection.topic == PLANT_STATUS:
                    _read_outcome(streams, message)
                else:
                    _append(rows, connection.topic, connection.msgtype, message)
    except ReaderError as error:
        raise AnalysisInputError(
            mcap_name, f"truncated or corrupted MCAP file ({error}); if the recorder was "
            f"killed, run 'stvtol-bag repair {bag}'") from None
    except (OSError, ValueError, KeyError, IndexError) as error:
        raise AnalysisInputError(mcap_name, f"unreadable bag ({type(error).__name__}: {error})") \
            from None
    streams.series.update(_sorted_series(rows))
    if streams.run_info_text:
        try:
            loaded = yaml.safe_load(streams.run_info_text)
            streams.run_info = loaded if isinstance(loaded, dict) else {}
        except yaml.YAMLError:
            streams.run_info = {}
    if not streams.has(GROUND_TRUTH):
        raise AnalysisInputError(bag, f"topic {GROUND_TRUTH} has no messages")
    return streams


#: Message types :func:`read_series` can reduce to a :class:`Series`.
SERIES_TYPES = frozenset({"nav_msgs/msg/Odometry", "geometry_msgs/msg/AccelStamped",
                          "geometry_msgs/msg/PoseStamped"})


def read_series(path: str | Path, topics: dict[str, str]) -> dict[str, Series]:
    """Read the given topics (name → expected type, one of :data:`SERIES_TYPES`) of the bag at
    ``path`` as stamp-sorted :class:`Series`, whatever their names (e.g. a replay's
    ``/replay/<label>/observer/state``); a topic the bag lacks is left out of the result.

    The same checks as :func:`load_run` (directory, MCAP integrity, types, decoding) raise
    :class:`AnalysisInputError`; no ground truth is required.
    """
    for topic, msgtype in topics.items():
        if msgtype not in SERIES_TYPES:
            raise ValueError(f"{topic}: type {msgtype} is not one of {sorted(SERIES_TYPES)}")
    bag, mcap_name = _open_checked(path)
    rows: Rows = {}
    try:
        with Reader(bag) as reader:
            for connection in reader.connections:
                expected = topics.get(connection.topic)
                if expected is not None and connection.msgtype != expected:
                    raise AnalysisInputError(
                        bag, f"topic {connection.topic} has type {connection.msgtype}, "
                        f"expected {expected}")
            wanted = [c for c in reader.connections if c.topic in topics]
            for connection, message in _decoded(reader, wanted, mcap_name):
                _append(rows, connection.topic, connection.msgtype, message)
    except ReaderError as error:
        raise AnalysisInputError(mcap_name, f"truncated or corrupted MCAP file ({error})") \
            from None
    except (OSError, ValueError, KeyError, IndexError) as error:
        raise AnalysisInputError(mcap_name, f"unreadable bag ({type(error).__name__}: {error})") \
            from None
    return _sorted_series(rows)
