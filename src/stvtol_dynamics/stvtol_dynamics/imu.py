"""IMU measurement model: gyro and accelerometer with constant bias and white noise.

gyro  = ω_body + b_g + n_g,   b_g ~ N(0, σ_bg²) drawn once, n_g ~ N(0, σ_g²) per sample
accel = R(q)ᵀ(v̇ − g e_z) + b_a + n_a  (specific force in body FRD [m/s²])

One ``numpy.random.Generator`` per run (seeded), so a run is reproducible and row i of a batch
equals seed i alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ImuNoise:
    """Standard deviations: gyro noise [rad/s], gyro bias [rad/s], accel noise/bias [m/s²]."""

    gyro_noise: float = 0.002
    gyro_bias: float = 0.0005
    accel_noise: float = 0.02
    accel_bias: float = 0.005

    def __post_init__(self) -> None:
        for name in ("gyro_noise", "gyro_bias", "accel_noise", "accel_bias"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"IMU noise '{name}' = {value} must be finite and ≥ 0")


class ImuModel:
    """Seeded IMU for one run (``seeds`` may be a list for a batch of runs)."""

    def __init__(self, noise: ImuNoise, seeds: int | list[int]) -> None:
        seed_list = [seeds] if isinstance(seeds, int) else list(seeds)
        self.noise = noise
        self.generators = [np.random.default_rng(seed) for seed in seed_list]
        self.batched = not isinstance(seeds, int)
        self.gyro_bias = self._draw(noise.gyro_bias)
        self.accel_bias = self._draw(noise.accel_bias)

    def _draw(self, scale: float) -> Array:
        """3 standard normals per run times ``scale``: (3,) for one run, (runs, 3) else."""
        if not self.batched:
            return self.generators[0].normal(0.0, 1.0, 3) * scale
        return np.stack([g.normal(0.0, 1.0, 3) for g in self.generators]) * scale

    def draw_noise(self, samples: int | None = None) -> tuple[Array, Array]:
        """The white noise (n_g [rad/s], n_a [m/s²]) of one sample — or of ``samples``
        consecutive ones, with a leading axis — in the draw order of :meth:`measure`: per run
        and sample 3 gyro then 3 accelerometer standard normals (one ``normal`` call per run
        for all the samples gives the same stream; the batch engine draws a chunk of ticks
        ahead with it)."""
        count = 1 if samples is None else int(samples)
        draws = np.stack([g.normal(0.0, 1.0, (count, 6)) for g in self.generators], axis=1)
        gyro = draws[..., :3] * self.noise.gyro_noise
        accel = draws[..., 3:] * self.noise.accel_noise
        if not self.batched:
            gyro, accel = gyro[:, 0], accel[:, 0]
        if samples is None:
            return gyro[0], accel[0]
        return gyro, accel

    def measure(self, body_rates: Array, specific_force: Array) -> tuple[Array, Array]:
        """(gyro [rad/s], accelerometer [m/s²]) for true body rates and specific force."""
        gyro_noise, accel_noise = self.draw_noise()
        return (body_rates + self.gyro_bias + gyro_noise,
                specific_force + self.accel_bias + accel_noise)
