"""Per-fan first-order spin-up (docs/design.md §6 (2)).

Each fan's outlet speed U [m/s] follows its commanded speed U_cmd = duty·U_max with a
first-order lag τ: U̇ = (U_cmd − U)/τ. The command is held constant between 10 Hz updates, so
the exact solution over a step Δt is U ← U_cmd + (U − U_cmd)·exp(−Δt/τ) (τ = 0: no lag).
Assumed τ = 0.3 s (small brushless fans spin up in a few tenths of a second; the paper gives
no value); the same τ for spin-up and spin-down. The step is the compiled kernel
:func:`stvtol_wind.kernels.fawg.spin_up_rows`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_wind.checks import non_negative
from stvtol_wind.kernels.fawg import spin_up_rows


class FanSpinUp:
    """Outlet speeds of ``shape`` fans (e.g. batch + (R, C)), starting at rest."""

    def __init__(self, shape: tuple[int, ...], time_constant: float) -> None:
        self.time_constant = non_negative("spin_up_time_constant", time_constant)
        self.speeds = np.zeros(shape)

    def step(self, commanded_speeds: ArrayLike, dt: float) -> NDArray[np.float64]:
        """Advance by Δt [s] ≥ 0 towards ``commanded_speeds`` [m/s]; return the speeds."""
        dt = non_negative("dt", dt)
        target = np.asarray(commanded_speeds, dtype=float)
        if target.shape != self.speeds.shape:
            target = np.broadcast_to(target, self.speeds.shape)
        speeds = self.speeds.copy()  # a new array: a caller may hold the previous one
        width = speeds.shape[-1] if speeds.ndim else 1
        spin_up_rows(speeds.reshape(-1, width),
                     np.ascontiguousarray(target).reshape(-1, width), dt, self.time_constant)
        self.speeds = speeds
        return self.speeds
