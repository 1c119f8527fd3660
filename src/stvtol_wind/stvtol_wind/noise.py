"""Per-run seeded Gaussian noise for batch cores (docs/design.md §2 "Random generators").

Each batch row owns one ``numpy.random.Generator`` (``default_rng(seed_i)``) and consumes its
own stream of standard normals in order, so row i of a batch produces exactly what the same
seed produces alone. Draws are served from a per-row buffer refilled in chunks; this is only a
speed-up, because ``Generator.standard_normal`` yields the same stream however it is split.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Normals drawn per row and refill (any value gives the same numbers).
CHUNK = 4096


class RowNormals:
    """Standard-normal draws of shape ``batch_shape + (width,)``, one generator per row.

    ``seeds`` is an int (batch shape ``()``) or an integer array of any shape (the batch
    shape). Seeds must be ≥ 0.
    """

    def __init__(self, seeds: ArrayLike, chunk: int = CHUNK) -> None:
        seed_array = np.asarray(seeds)
        if not np.issubdtype(seed_array.dtype, np.integer):
            raise ValueError(f"seeds = {seeds!r} must be integers")
        if np.any(seed_array < 0):
            raise ValueError(f"seeds = {seeds!r} must be >= 0")
        self.batch_shape: tuple[int, ...] = seed_array.shape
        self._generators = [np.random.default_rng(int(s)) for s in seed_array.reshape(-1)]
        self._chunk = int(chunk)
        self._buffer = np.empty((len(self._generators), 0))
        self._cursor = 0

    @property
    def size(self) -> int:
        """Number of rows (product of the batch shape)."""
        return len(self._generators)

    def draw(self, width: int) -> NDArray[np.float64]:
        """The next ``width`` normals of every row, shape ``batch_shape + (width,)``."""
        taken: list[NDArray[np.float64]] = []
        remaining = int(width)
        while remaining > 0:
            available = self._buffer.shape[1] - self._cursor
            if available == 0:
                self._buffer = np.stack(
                    [g.standard_normal(self._chunk) for g in self._generators]
                ) if self._generators else np.empty((0, self._chunk))
                self._cursor = 0
                available = self._chunk
            n = min(available, remaining)
            taken.append(self._buffer[:, self._cursor : self._cursor + n])
            self._cursor += n
            remaining -= n
        flat = np.concatenate(taken, axis=1) if taken else np.empty((self.size, 0))
        return flat.reshape(self.batch_shape + (int(width),))
