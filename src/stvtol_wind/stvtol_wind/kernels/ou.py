"""Ornstein–Uhlenbeck step, discretised exactly (docs/design.md §6, lumped mode).

Continuous model η̇ = −η/T + σ√(2/T)·ξ (ξ unit white noise): stationary variance σ²,
autocorrelation R(τ) = σ² exp(−|τ|/T). Exact step over Δt (any Δt, no Euler error) on the
normalised state z = η/σ: z_{k+1} = a z_k + √(1 − a²) ξ_k, a = exp(−Δt/T); output η = σ·z.
Source: Gillespie, "Exact numerical simulation of the Ornstein–Uhlenbeck process and its
integral", Phys. Rev. E 54 (1996), eq. (1.9).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from stvtol_common.compiled import kernel


@kernel
def ou_step_row(
    z: NDArray[np.float64],
    dt: NDArray[np.float64],
    time_constant: NDArray[np.float64],
    xi: NDArray[np.float64],
) -> None:
    """One run, in place: z_i ← a_i z_i + √(1 − a_i²) ξ_i, a_i = exp(−Δt_i/T_i) (Δt, T in s).

    All arguments 1-D of the channel count; z is dimensionless (unit variance)."""
    for i in range(z.shape[0]):
        a = np.exp(-dt[i] / time_constant[i])
        z[i] = a * z[i] + np.sqrt(1.0 - a * a) * xi[i]


@kernel
def ou_step_rows(
    z: NDArray[np.float64],
    dt: NDArray[np.float64],
    time_constant: NDArray[np.float64],
    xi: NDArray[np.float64],
) -> None:
    """:func:`ou_step_row` for each row b of (B, width) arrays."""
    for b in range(z.shape[0]):
        ou_step_row(z[b], dt[b], time_constant[b], xi[b])


@kernel
def ou_output_rows(
    z: NDArray[np.float64], sigma: NDArray[np.float64], out: NDArray[np.float64]
) -> None:
    """η = σ·z for each element of (B, width) arrays (σ in the output's unit)."""
    for b in range(z.shape[0]):
        for i in range(z.shape[1]):
            out[b, i] = sigma[b, i] * z[b, i]


def warm() -> None:
    """Compile the kernels for the callers' types ((B, width) float64, C-contiguous)."""
    z = np.zeros((1, 2))
    ones = np.ones((1, 2))
    ou_step_rows(z, ones, ones, ones)
    ou_output_rows(z, ones, np.empty((1, 2)))
