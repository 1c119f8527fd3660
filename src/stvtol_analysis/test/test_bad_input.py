"""Every kind of bad input: a clear 'error: <file>: <problem>', exit 1, no traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from analysis_helpers import TS, Synthetic, T, odometry, write_run
from rosbags.rosbag2 import StoragePlugin, Writer

from stvtol_analysis.cli import main as report_main

BIN = Path(sys.executable).parent


def run_cli(capsys: pytest.CaptureFixture, *args: str) -> tuple[int, str]:
    status = report_main([*args, "--no-figures"])
    captured = capsys.readouterr()
    assert "Traceback" not in captured.err
    return status, captured.err


def small(path: Path) -> Path:
    return write_run(path, Synthetic(n=50))


def foreign_bag(path: Path, storage: StoragePlugin = StoragePlugin.MCAP) -> Path:
    with Writer(path, version=9, storage_plugin=storage) as writer:
        chatter = writer.add_connection("/chatter", "std_msgs/msg/String", typestore=TS)
        writer.write(chatter, 1, TS.serialize_cdr(T["std_msgs/msg/String"](data="hello"),
                                                  "std_msgs/msg/String"))
    return path


def test_missing_directory(tmp_path, capsys):
    status, err = run_cli(capsys, str(tmp_path / "nowhere"), "-o", str(tmp_path / "o"))
    assert status == 1 and f"error: {tmp_path / 'nowhere'}: no such bag directory" in err


def test_bag_from_another_project(tmp_path, capsys):
    bag = foreign_bag(tmp_path / "turtles")
    status, err = run_cli(capsys, str(bag), "-o", str(tmp_path / "o"))
    assert status == 1
    assert str(bag) in err and "missing topic /stvtol/ground_truth/odom" in err
    assert "another project" in err


def test_sqlite_bag_is_named_as_such(tmp_path, capsys):
    bag = foreign_bag(tmp_path / "db", StoragePlugin.SQLITE3)
    status, err = run_cli(capsys, str(bag), "-o", str(tmp_path / "o"))
    assert status == 1 and "storage is 'sqlite3', expected 'mcap'" in err


def test_missing_ground_truth_topic_in_an_stvtol_bag(tmp_path, capsys):
    with Writer(tmp_path / "partial", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        info = writer.add_connection("/stvtol/run/info", "std_msgs/msg/String", typestore=TS)
        writer.write(info, 1, TS.serialize_cdr(T["std_msgs/msg/String"](data="seed: 1"),
                                               "std_msgs/msg/String"))
    status, err = run_cli(capsys, str(tmp_path / "partial"), "-o", str(tmp_path / "o"))
    assert status == 1
    assert "missing topic /stvtol/ground_truth/odom" in err and "/stvtol/run/info" in err


def test_truncated_mcap(tmp_path, capsys):
    bag = small(tmp_path / "cut")
    mcap_file = next(bag.glob("*.mcap"))
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: len(data) // 2])
    status, err = run_cli(capsys, str(bag), "-o", str(tmp_path / "o"))
    assert status == 1
    assert str(mcap_file) in err and "truncated or corrupted MCAP" in err
    assert "stvtol-bag repair" in err


def test_corrupted_mcap_payload(tmp_path, capsys):
    bag = small(tmp_path / "garbled")
    mcap_file = next(bag.glob("*.mcap"))
    data = bytearray(mcap_file.read_bytes())
    rng = np.random.default_rng(5)
    middle = slice(len(data) // 4, len(data) // 2)
    data[middle] = rng.integers(0, 256, middle.stop - middle.start, dtype=np.uint8).tobytes()
    mcap_file.write_bytes(bytes(data))
    status, err = run_cli(capsys, str(bag), "-o", str(tmp_path / "o"))
    assert status == 1 and str(mcap_file) in err
    assert "corrupted" in err


def test_interrupted_recording_without_metadata(tmp_path, capsys):
    bag = small(tmp_path / "killed")
    (bag / "metadata.yaml").unlink()
    status, err = run_cli(capsys, str(bag), "-o", str(tmp_path / "o"))
    assert status == 1 and "no metadata.yaml" in err and f"stvtol-bag repair {bag}" in err


def test_garbage_metadata(tmp_path, capsys):
    bag = small(tmp_path / "meta")
    (bag / "metadata.yaml").write_text("just: [unbalanced", encoding="utf8")
    status, err = run_cli(capsys, str(bag), "-o", str(tmp_path / "o"))
    assert status == 1 and "metadata.yaml: not rosbag2 metadata" in err


def test_wrong_type_on_a_contract_topic(tmp_path, capsys):
    with Writer(tmp_path / "typed", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        gt = writer.add_connection("/stvtol/ground_truth/odom", "std_msgs/msg/String",
                                   typestore=TS)
        writer.write(gt, 1, TS.serialize_cdr(T["std_msgs/msg/String"](data="x"),
                                             "std_msgs/msg/String"))
    status, err = run_cli(capsys, str(tmp_path / "typed"), "-o", str(tmp_path / "o"))
    assert status == 1
    assert "/stvtol/ground_truth/odom has type std_msgs/msg/String" in err


def test_zero_norm_quaternion(tmp_path, capsys):
    bag = tmp_path / "zeroq"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        gt = writer.add_connection("/stvtol/ground_truth/odom", "nav_msgs/msg/Odometry",
                                   typestore=TS)
        for k in range(3):
            message = odometry(k * 5_000_000, 0.0, -1.0, 1.5, 0.0, 0.0, 0.0, "base_link_frd",
                               False)
            if k == 1:  # one sample with an all-zero orientation
                o = message.pose.pose.orientation
                o.x = o.y = o.z = o.w = 0.0
            writer.write(gt, k, TS.serialize_cdr(message, "nav_msgs/msg/Odometry"))
    status, err = run_cli(capsys, str(bag), "-o", str(tmp_path / "o"))
    assert status == 1 and str(bag) in err
    assert "/stvtol/ground_truth/odom: zero-norm orientation quaternion" in err


def test_unknown_baseline_and_bad_window(tmp_path, capsys):
    bag = small(tmp_path / "ok")
    status, err = run_cli(capsys, str(bag), "-o", str(tmp_path / "o"), "--baseline", "nope")
    assert status == 1 and "baseline 'nope'" in err
    status, err = run_cli(capsys, str(bag), "-o", str(tmp_path / "o"), "--window", "0")
    assert status == 1 and "--window" in err


def test_console_script_exit_status_and_no_traceback(tmp_path):
    bag = small(tmp_path / "cut")
    mcap_file = next(bag.glob("*.mcap"))
    mcap_file.write_bytes(mcap_file.read_bytes()[:100])
    result = subprocess.run([str(BIN / "stvtol-report"), str(bag), "-o", str(tmp_path / "o")],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 1
    assert result.stderr.startswith(f"error: {mcap_file}:")
    assert "Traceback" not in result.stderr
