"""Rebuild a usable rosbag2/MCAP bag from a recording cut short (SIGKILL, power loss, full disk).

A killed recorder leaves ``<dir>/<name>_0.mcap`` without its summary section, footer and
closing magic, and no ``metadata.yaml``. Every chunk that reached the file is complete and
CRC-checked, so :func:`repair_bag` streams the file record by record, keeps the schemas, channels
and messages of every intact chunk, stops at the first truncated record, skips (and counts) a
chunk whose CRC does not match, and writes a complete bag: a new MCAP file with summary and
indexes, plus ``metadata.yaml``. The damaged file is kept as ``<file>.damaged`` (in place) or left
untouched (``output`` given).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Schema
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk

from stvtol_bringup.bag_writer import BagWriter

READ_ERRORS = (McapError, CRCValidationError, struct.error, EOFError, ValueError, OSError)


class RepairError(RuntimeError):
    """The bag cannot be repaired; the message names the file and the problem."""


@dataclass
class RepairReport:
    """What :func:`repair_bag` found and wrote."""

    source: Path
    output: Path
    messages: int = 0
    chunks: int = 0
    damaged_chunks: int = 0
    topics: dict[str, int] = field(default_factory=dict)
    truncated_at: int | None = None
    stop_reason: str = ""
    was_complete: bool = False

    def summary(self) -> str:
        """One paragraph for the terminal."""
        lines = [
            f"repaired {self.source} -> {self.output}: {self.messages} messages in "
            f"{self.chunks} intact chunks, {len(self.topics)} topics"
        ]
        if self.damaged_chunks:
            lines.append(f"  skipped {self.damaged_chunks} chunk(s) with a bad CRC")
        if self.truncated_at is not None:
            lines.append(f"  file ends early at byte {self.truncated_at} ({self.stop_reason})")
        for topic, count in sorted(self.topics.items()):
            lines.append(f"  {topic}: {count}")
        return "\n".join(lines)


def find_mcap(path: Path) -> Path:
    """The single ``.mcap`` file of a bag directory (or ``path`` itself when it is one)."""
    if path.is_file():
        if path.suffix != ".mcap":
            raise RepairError(f"{path}: not an .mcap file")
        return path
    if not path.is_dir():
        raise RepairError(f"{path}: no such bag directory or .mcap file")
    files = sorted(path.glob("*.mcap"))
    if not files:
        raise RepairError(f"{path}: no .mcap file in the bag directory")
    if len(files) > 1:
        raise RepairError(f"{path}: {len(files)} .mcap files; split bags are not supported")
    return files[0]


def _qos_from_channel(channel: Channel) -> list[dict]:
    text = channel.metadata.get("offered_qos_profiles", "")
    if not text:
        return []
    try:
        loaded = yaml.safe_load(text)
    except yaml.YAMLError:
        return []
    return loaded if isinstance(loaded, list) else []


def _has_footer(mcap_file: Path) -> bool:
    with open(mcap_file, "rb") as stream:
        try:
            stream.seek(-8, 2)
        except OSError:
            return False
        return stream.read(8) == b"\x89MCAP0\r\n"


def repair_bag(
    path: str | Path, output: str | Path | None = None, force: bool = False
) -> RepairReport:
    """Rebuild the bag at ``path`` (directory or .mcap file).

    ``output`` None repairs in place (the damaged file is renamed ``*.damaged``); otherwise a new
    bag directory is written there. A bag that already has ``metadata.yaml`` and a complete MCAP
    file is left alone unless ``force``. Raises :class:`RepairError` when nothing is salvageable.
    """
    source_dir = Path(path)
    mcap_file = find_mcap(source_dir)
    bag_dir = mcap_file.parent
    complete = (bag_dir / "metadata.yaml").is_file() and _has_footer(mcap_file)
    if complete and not force:
        return RepairReport(mcap_file, bag_dir, was_complete=True,
                            stop_reason="bag is complete; nothing to repair (use --force)")
    in_place = output is None
    if in_place:
        damaged = mcap_file.with_name(mcap_file.name + ".damaged")
        if damaged.exists():
            raise RepairError(f"{damaged}: exists already; move it away first")
        mcap_file.replace(damaged)
        (bag_dir / "metadata.yaml").unlink(missing_ok=True)
        read_from = damaged
        staging = bag_dir.with_name(bag_dir.name + ".repair-tmp")
    else:
        read_from = mcap_file
        staging = Path(output)
    report = RepairReport(read_from, bag_dir if in_place else staging)
    try:
        _salvage(read_from, staging, report)
    except BaseException:
        if in_place:
            read_from.replace(mcap_file)
        raise
    if in_place:
        repaired = staging / f"{staging.name}_0.mcap"
        repaired.replace(mcap_file)
        info = yaml.safe_load((staging / "metadata.yaml").read_text(encoding="utf8"))
        entry = info["rosbag2_bagfile_information"]
        entry["relative_file_paths"] = [mcap_file.name]
        for item in entry["files"]:
            item["path"] = mcap_file.name
        (staging / "metadata.yaml").unlink()
        staging.rmdir()
        from stvtol_bringup.bag_writer import write_metadata_yaml

        write_metadata_yaml(bag_dir, info)
    return report


def _salvage(read_from: Path, staging: Path, report: RepairReport) -> None:
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    out_channels: dict[int, int] = {}
    writer = BagWriter(staging)

    def handle(record: object) -> None:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            out_id = out_channels.get(record.channel_id)
            if out_id is None:
                channel = channels.get(record.channel_id)
                if channel is None:
                    return
                schema = schemas.get(channel.schema_id)
                if schema is None:
                    return
                out_id = writer.add_topic(
                    channel.topic,
                    schema.name,
                    _qos_from_channel(channel),
                    schema_text=schema.data.decode("utf8", errors="replace"),
                    rihs01=channel.metadata.get("topic_type_hash", ""),
                )
                out_channels[record.channel_id] = out_id
            writer.write(out_id, record.log_time, record.data, record.publish_time)
            report.messages += 1
            topic = channels[record.channel_id].topic
            report.topics[topic] = report.topics.get(topic, 0) + 1

    try:
        with open(read_from, "rb") as stream:
            reader = StreamReader(stream, emit_chunks=True)
            records = reader.records
            while True:
                position = stream.tell()
                try:
                    record = next(records)
                except StopIteration:
                    break
                except READ_ERRORS as error:
                    report.truncated_at = position
                    report.stop_reason = f"{type(error).__name__}: {error}".strip(": ")
                    break
                if isinstance(record, Chunk):
                    try:
                        inner = breakup_chunk(record, validate_crc=True)
                    except READ_ERRORS:
                        report.damaged_chunks += 1
                        continue
                    report.chunks += 1
                    for item in inner:
                        handle(item)
                elif isinstance(record, DataEnd | Footer):
                    break
                else:
                    handle(record)
    except OSError as error:
        writer.close()
        raise RepairError(f"{read_from}: cannot read: {error}") from None
    if report.messages == 0:
        writer.close()
        _remove_tree(staging)
        raise RepairError(
            f"{read_from}: no intact message chunk found ({report.stop_reason or 'empty'}); "
            "nothing to rebuild"
        )
    writer.set_custom_data("stvtol/repaired_from", read_from.name)
    writer.close()


def _remove_tree(directory: Path) -> None:
    for child in directory.iterdir():
        child.unlink()
    directory.rmdir()
