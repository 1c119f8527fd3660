"""Fan-array wind generator kernels: the flow at a point, the fans' spin-up and the duty
command (docs/design.md §6 (2), (3); :mod:`stvtol_wind.fawg_flow`).

Flow. Fan i (centre (y_i, z_i) on the wall plane x = x_w, outlet speed U_i) issues a round
Gaussian jet along −x of width b(d) = b₀ + k·max(d, 0) at distance d = x_w − x, conserving
momentum flux (Pope, *Turbulent Flows*, §5.1). Jets add momentum flux:

    ‖v‖² = Σ_i U_i² (b₀/b)² exp(−2 r_i²/b²) over r_i ≤ 3b,  r_i² = (y − y_i)² + (z − z_i)²,
    v = (−‖v‖, 0, 0) in the wall frame, 0 behind the wall (d < 0),

a wall turned by β evaluated at R_z(−β)p and its wind rotated back by R_z(β).

Spin-up. U̇ = (U_cmd − U)/τ with U_cmd held over the step: U ← U_cmd + (U − U_cmd)e^{−Δt/τ}
(τ = 0: U = U_cmd). Duty: clip(U_target(1 + ε)/U_max, 0, 1) (NaN passes, as ``np.clip``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from stvtol_common.compiled import kernel

#: Jets are cut off beyond this many widths b (calm outside).
CUTOFF_WIDTHS = 3.0


class JetConstants(NamedTuple):
    """Wall x_w [m], outlet width b₀ [m], spread rate k, rotated (1 when β ≠ 0), cos β, sin β."""

    wall_x: float
    outlet_width: float
    spread_rate: float
    rotated: int
    cos_azimuth: float
    sin_azimuth: float


@kernel
def jet_wind_row(
    c: JetConstants, center_y: NDArray[np.float64], center_z: NDArray[np.float64],
    position: NDArray[np.float64], speeds: NDArray[np.float64], wind: NDArray[np.float64],
) -> None:
    """NED wind [m/s] at one NED ``position`` [m] for per-fan outlet ``speeds`` [m/s] (fan
    centres ``center_y``, ``center_z`` [m], wall frame, row-major) into ``wind`` (3,)."""
    x, y, z = position[0], position[1], position[2]
    if c.rotated:
        x, y = c.cos_azimuth * x + c.sin_azimuth * y, -c.sin_azimuth * x + c.cos_azimuth * y
    distance = c.wall_x - x
    clipped = 0.0 if distance < 0.0 else distance  # NaN stays NaN (as np.maximum)
    width = c.outlet_width + c.spread_rate * clipped
    cutoff = CUTOFF_WIDTHS * width
    cutoff2 = cutoff * cutoff
    width2 = width * width
    momentum = 0.0
    for i in range(speeds.shape[0]):
        dy = y - center_y[i]
        dz = z - center_z[i]
        r2 = dy * dy + dz * dz
        if r2 <= cutoff2:
            momentum += speeds[i] * speeds[i] * np.exp(-2.0 * r2 / width2)
    ratio = c.outlet_width / width
    magnitude = np.sqrt(momentum * (ratio * ratio)) if distance >= 0.0 else 0.0
    if c.rotated:
        wind[0] = c.cos_azimuth * -magnitude - c.sin_azimuth * 0.0
        wind[1] = c.sin_azimuth * -magnitude + c.cos_azimuth * 0.0
    else:
        wind[0] = -magnitude
        wind[1] = 0.0
    wind[2] = 0.0


@kernel
def jet_wind_rows(
    c: JetConstants, center_y: NDArray[np.float64], center_z: NDArray[np.float64],
    positions: NDArray[np.float64], speeds: NDArray[np.float64], wind: NDArray[np.float64],
) -> None:
    """:func:`jet_wind_row` for each row of (B, 3) positions and (B, R·C) speeds."""
    for b in range(positions.shape[0]):
        jet_wind_row(c, center_y, center_z, positions[b], speeds[b], wind[b])


@kernel
def spin_up_rows(
    speeds: NDArray[np.float64], commanded: NDArray[np.float64], dt: float, time_constant: float
) -> None:
    """In place for (B, n) outlet speeds [m/s]: U ← U_cmd + (U − U_cmd)·e^{−Δt/τ}
    (U ← U_cmd when τ = 0); ``commanded`` (B, n) [m/s], Δt, τ [s]."""
    decay = np.exp(-dt / time_constant) if time_constant > 0.0 else 0.0
    for b in range(speeds.shape[0]):
        for i in range(speeds.shape[1]):
            if time_constant > 0.0:
                speeds[b, i] = commanded[b, i] + (speeds[b, i] - commanded[b, i]) * decay
            else:
                speeds[b, i] = commanded[b, i]


@kernel
def duty_rows(
    target: NDArray[np.float64], turbulence: NDArray[np.float64], max_outlet_speed: float,
    duty: NDArray[np.float64],
) -> bool:
    """duty[b, i] = clip(U_target[i]·(1 + ε[b, i])/U_max, 0, 1) for (n,) targets [m/s] and
    (B, n) ε (zeros without turbulence: U·(1 + 0) = U exactly); True when any unclipped
    duty exceeded 1."""
    saturated = False
    for b in range(duty.shape[0]):
        for i in range(duty.shape[1]):
            value = target[i] * (1.0 + turbulence[b, i]) / max_outlet_speed
            if value > 1.0:
                saturated = True
                value = 1.0
            elif value < 0.0:
                value = 0.0
            duty[b, i] = value
    return saturated


def example_constants() -> JetConstants:
    """Constants of the types the callers pass (for :func:`warm` and tests)."""
    return JetConstants(1.5, 0.08, 0.11, 0, 1.0, 0.0)


def warm() -> None:
    """Compile the rows kernels for (B, ·) float64 arrays and the constants' types."""
    line = np.zeros(4)
    grid = np.zeros((1, 4))
    jet_wind_rows(example_constants(), line, line, np.zeros((1, 3)), grid, np.empty((1, 3)))
    spin_up_rows(grid, grid, 0.005, 0.3)
    duty_rows(line, grid, 10.0, np.empty((1, 4)))
