"""stvtol-bag repair and info on damaged bags (no ROS runtime)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from bringup_helpers import TYPESTORE, pose_stamped
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader

from stvtol_bringup.bag_cli import main as bag_main
from stvtol_bringup.bag_repair import RepairError, repair_bag
from stvtol_bringup.bag_writer import BagWriter, qos_dict

BIN = Path(sys.executable).parent
PER_CHUNK = 10
CHUNKS = 5


def chunked_bag(directory: Path) -> tuple[Path, list[tuple[int, int]]]:
    """A complete bag with CHUNKS chunks of PER_CHUNK setpoints (x = index); chunk byte ranges."""
    writer = BagWriter(directory)
    channel = writer.add_topic("/stvtol/setpoint", "geometry_msgs/msg/PoseStamped", [qos_dict()])
    for index in range(PER_CHUNK * CHUNKS):
        writer.write(channel, 1_000 + index, pose_stamped(index, float(index)))
        if (index + 1) % PER_CHUNK == 0:
            writer.flush()
    writer.close()
    with open(writer.mcap_path, "rb") as stream:
        summary = make_reader(stream).get_summary()
        ranges = [(c.chunk_start_offset, c.chunk_start_offset + c.chunk_length)
                  for c in summary.chunk_indexes]
    return writer.mcap_path, ranges


def xs(bag: Path) -> list[float]:
    with Reader(bag) as reader:
        return [TYPESTORE.deserialize_cdr(raw, c.msgtype).pose.position.x
                for c, _, raw in reader.messages()]


def test_truncation_inside_a_chunk_keeps_every_complete_chunk(tmp_path):
    mcap_file, ranges = chunked_bag(tmp_path / "cut")
    assert len(ranges) == CHUNKS
    (tmp_path / "cut" / "metadata.yaml").unlink()
    start, end = ranges[2]
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: (start + end) // 2])  # dies in the middle of chunk 3
    report = repair_bag(tmp_path / "cut")
    assert report.messages == 2 * PER_CHUNK and report.chunks == 2
    assert report.truncated_at is not None
    assert xs(tmp_path / "cut") == [float(i) for i in range(2 * PER_CHUNK)]


def test_cut_in_the_summary_recovers_all_messages_into_new_output(tmp_path):
    mcap_file, ranges = chunked_bag(tmp_path / "summary")
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: len(data) - 40])
    report = repair_bag(tmp_path / "summary", output=tmp_path / "fixed")
    assert report.messages == PER_CHUNK * CHUNKS
    assert xs(tmp_path / "fixed") == [float(i) for i in range(PER_CHUNK * CHUNKS)]
    assert mcap_file.stat().st_size == len(data) - 40  # source untouched when output is given


def test_corrupted_chunk_is_skipped_and_counted(tmp_path):
    mcap_file, ranges = chunked_bag(tmp_path / "flip")
    data = bytearray(mcap_file.read_bytes())
    start, end = ranges[1]
    data[end - 20] ^= 0xFF  # inside chunk 2's payload: its CRC no longer matches
    mcap_file.write_bytes(bytes(data[: ranges[4][0]]))  # and the file ends before chunk 5
    report = repair_bag(tmp_path / "flip", force=True)
    assert report.damaged_chunks == 1
    expected = [float(i) for i in range(PER_CHUNK)] + [
        float(i) for i in range(2 * PER_CHUNK, 4 * PER_CHUNK)
    ]
    assert xs(tmp_path / "flip") == expected


def test_complete_bag_is_left_alone(tmp_path):
    mcap_file, _ = chunked_bag(tmp_path / "fine")
    before = mcap_file.read_bytes()
    report = repair_bag(tmp_path / "fine")
    assert report.was_complete
    assert mcap_file.read_bytes() == before


def test_nothing_salvageable_is_an_error_and_restores_the_file(tmp_path):
    mcap_file, ranges = chunked_bag(tmp_path / "stub")
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: ranges[0][0] + 30])  # header and the start of chunk 1 only
    (tmp_path / "stub" / "metadata.yaml").unlink()
    with pytest.raises(RepairError, match="no intact message chunk"):
        repair_bag(tmp_path / "stub")
    assert mcap_file.read_bytes() == data[: ranges[0][0] + 30]


def test_cli_reports_problems_without_traceback(tmp_path, capsys):
    assert bag_main(["repair", str(tmp_path / "missing")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "missing" in err and "no such bag" in err
    (tmp_path / "empty").mkdir()
    assert bag_main(["repair", str(tmp_path / "empty")]) == 1
    assert "no .mcap file" in capsys.readouterr().err
    not_mcap = tmp_path / "junk"
    not_mcap.mkdir()
    (not_mcap / "junk_0.mcap").write_bytes(b"this is not an mcap file at all")
    result = subprocess.run([str(BIN / "stvtol-bag"), "repair", str(not_mcap)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 1
    assert "junk_0.mcap" in result.stderr and "Traceback" not in result.stderr


def test_info_lists_topics_and_run_info(tmp_path, capsys):
    chunked_bag(tmp_path / "listed")
    assert bag_main(["info", str(tmp_path / "listed")]) == 0
    out = capsys.readouterr().out
    assert "/stvtol/setpoint" in out and str(PER_CHUNK * CHUNKS) in out
    assert bag_main(["info", str(tmp_path / "nope")]) == 1
    assert "no such bag directory" in capsys.readouterr().err
