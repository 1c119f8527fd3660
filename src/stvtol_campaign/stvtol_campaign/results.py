"""The results directory: one CSV per finished shard, a manifest, the tidy per-run table.

    <out>/campaign.yaml            copy of the campaign file as run
    <out>/manifest.json            {"campaign": name, "shards": {<shard key>: {file, seeds, …}}}
    <out>/shards/<key>.csv         rows of one finished shard (written atomically)
    <out>/runs.csv                 every run, sorted by (configuration, seed): the tidy table

A shard counts as finished when its key is in the manifest *and* its file exists; the
manifest is rewritten atomically after each shard, so an interruption at any point loses at
most the shards still running. Floats are written with ``repr`` (round-trip exact), so a table
is bit-identical however many workers produced it.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from stvtol_campaign.metrics import METRICS

MANIFEST = "manifest.json"
TABLE = "runs.csv"
LEADING = ("configuration", "scenario", "controller", "observer")
TRAILING = ("seed", "status", "reason", "ticks", "sim_time_s", *METRICS, "shard")


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def columns(grid_keys: Sequence[str]) -> list[str]:
    """Column order of the per-run table."""
    return [*LEADING, *grid_keys, *TRAILING]


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


def rows_to_csv(rows: Iterable[dict[str, Any]], header: Sequence[str]) -> str:
    """CSV text of ``rows`` with ``header`` (floats round-trip exact)."""
    lines: list[list[str]] = [list(header)]
    lines += [[_cell(row.get(key, "")) for key in header] for row in rows]
    from io import StringIO
    buffer = StringIO()
    csv.writer(buffer, lineterminator="\n").writerows(lines)
    return buffer.getvalue()


def _parse(key: str, text: str) -> Any:
    if key in ("scenario", "controller", "observer", "status", "reason", "shard"):
        return text
    if key in ("configuration", "seed", "ticks"):
        return int(text)
    return float(text)


def read_csv(path: Path) -> list[dict[str, Any]]:
    """Rows of a table written by :func:`rows_to_csv`."""
    with path.open(newline="") as stream:
        return [{k: _parse(k, v) for k, v in row.items()} for row in csv.DictReader(stream)]


class ResultsDirectory:
    """Finished shards of one campaign on disk (module docstring)."""

    def __init__(self, root: Path, campaign: str, grid_keys: Sequence[str]) -> None:
        self.root = Path(root)
        self.campaign = campaign
        self.header = columns(grid_keys)
        (self.root / "shards").mkdir(parents=True, exist_ok=True)
        self.manifest = self._load_manifest()

    def _load_manifest(self) -> dict[str, Any]:
        path = self.root / MANIFEST
        if path.is_file():
            data = json.loads(path.read_text())
            if data.get("campaign") not in (None, self.campaign):
                raise ValueError(f"{self.root}: holds campaign '{data.get('campaign')}', not "
                                 f"'{self.campaign}'; choose another --out")
            data.setdefault("shards", {})
            return data
        return {"campaign": self.campaign, "shards": {}}

    def finished(self, key: str) -> bool:
        """True when shard ``key`` is recorded and its file exists."""
        entry = self.manifest["shards"].get(key)
        return entry is not None and (self.root / entry["file"]).is_file()

    def store(self, key: str, rows: list[dict[str, Any]], info: dict[str, Any]) -> None:
        """Write a finished shard's rows, then record it in the manifest."""
        relative = f"shards/{key}.csv"
        _atomic_write(self.root / relative, rows_to_csv(rows, self.header))
        self.manifest["shards"][key] = {"file": relative, **info}
        _atomic_write(self.root / MANIFEST, json.dumps(self.manifest, indent=1, sort_keys=True))

    def load(self, keys: Iterable[str]) -> list[dict[str, Any]]:
        """Rows of the given finished shards, sorted by (configuration, seed)."""
        rows: list[dict[str, Any]] = []
        for key in keys:
            rows.extend(read_csv(self.root / self.manifest["shards"][key]["file"]))
        return sorted(rows, key=lambda r: (r["configuration"], r["seed"]))

    def write_table(self, rows: list[dict[str, Any]]) -> Path:
        """The tidy per-run table ``runs.csv``."""
        path = self.root / TABLE
        _atomic_write(path, rows_to_csv(rows, self.header))
        return path
