"""The one error type the CLI turns into ``error: <file>: <problem>`` and a non-zero exit."""

from __future__ import annotations

from pathlib import Path


class AnalysisInputError(Exception):
    """Bad input: names the file (bag directory or MCAP file) and what is wrong with it."""

    def __init__(self, path: str | Path, problem: str) -> None:
        super().__init__(f"{path}: {problem}")
        self.path = Path(path)
        self.problem = problem
