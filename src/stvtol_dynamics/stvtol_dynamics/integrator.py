"""Fixed-step classical Runge–Kutta (RK4) integration with substeps (docs/design.md §4/§5).

Inputs (command, wind, lumped disturbance) are held constant over the step (zero-order hold,
the plant applies the tick-k command over [t_k, t_{k+1})).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class Model(Protocol):
    """What the integrator needs from a plant model."""

    size: int

    def derivative(self, state: Array, command: Array, wind: Array, lumped: Array) -> Array:
        """ẋ = f(x, command, wind, lumped)."""

    def normalize(self, state: Array) -> Array:
        """Project the state back onto its manifold (e.g. unit quaternion)."""


def rk4_step(
    model: Model,
    state: Array,
    command: Array,
    wind: Array,
    lumped: Array,
    duration: float,
    substeps: int,
    initial_rate: Array | None = None,
) -> Array:
    """Advance ``state`` by ``duration`` [s] in ``substeps`` RK4 steps; returns a new array.

    ``initial_rate``: f(state, inputs), the first stage k₁ of the first substep, when the
    caller has already evaluated it (the plant computes it for the disturbance truth).
    """
    h = duration / substeps
    x = np.array(state, dtype=float, copy=True)
    for substep in range(substeps):
        if substep == 0 and initial_rate is not None:
            k1 = initial_rate
        else:
            k1 = model.derivative(x, command, wind, lumped)
        k2 = model.derivative(x + 0.5 * h * k1, command, wind, lumped)
        k3 = model.derivative(x + 0.5 * h * k2, command, wind, lumped)
        k4 = model.derivative(x + h * k3, command, wind, lumped)
        x = model.normalize(x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4))
    return x
