"""``stvtol-bag``: small bag tools without a ROS runtime.

    stvtol-bag info BAG                 topics, types, counts, duration, run info
    stvtol-bag repair BAG [-o DIR] [--force]
                                        rebuild a bag cut short by SIGKILL (see bag_repair)

Errors print ``error: <path>: <problem>`` and exit 1 (no traceback).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import yaml

from stvtol_bringup.bag_repair import RepairError, repair_bag
from stvtol_bringup.playback import BagOpenError, BagSource

NS = 1e9


def _info(path: Path) -> int:
    source = BagSource(path)
    try:
        reader = source.reader
        print(f"bag:      {path}")
        print(f"duration: {(source.last_ns - source.first_ns) / NS:.3f} s")
        print(f"messages: {reader.message_count}")
        for connection in reader.connections:
            print(f"  {connection.topic}  [{connection.msgtype}]  {connection.msgcount}")
        metadata = yaml.safe_load((path / "metadata.yaml").read_text(encoding="utf8")) or {}
        custom = metadata.get("rosbag2_bagfile_information", {}).get("custom_data") or {}
        run_info = custom.get("stvtol/run_info")
        if run_info:
            print("run info:")
            for line in run_info.splitlines():
                print(f"  {line}")
    finally:
        source.close()
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``stvtol-bag``."""
    parser = argparse.ArgumentParser(
        prog="stvtol-bag", description="Bag tools (no ROS runtime): info, repair."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    info = commands.add_parser("info", help="summarise a bag")
    info.add_argument("bag", type=Path)
    repair = commands.add_parser("repair", help="rebuild a bag cut short (SIGKILL)")
    repair.add_argument("bag", type=Path, help="bag directory (or its .mcap file)")
    repair.add_argument("-o", "--output", type=Path, default=None,
                        help="write the repaired bag here instead of in place")
    repair.add_argument("--force", action="store_true", help="rebuild even a complete bag")
    args = parser.parse_args(argv)
    try:
        if args.command == "info":
            return _info(args.bag)
        report = repair_bag(args.bag, args.output, force=args.force)
        if report.was_complete:
            print(f"{args.bag}: {report.stop_reason}")
        else:
            print(report.summary())
        return 0
    except (RepairError, BagOpenError, FileExistsError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except OSError as error:
        print(f"error: {args.bag}: {error}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
