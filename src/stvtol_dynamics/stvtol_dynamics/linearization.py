"""Numerical linearization ẋ ≈ A δx + B δu at any operating point (docs/design.md §5).

A = ∂f/∂x and B = ∂f/∂command of a model's full state derivative, by
``scipy.differentiate.jacobian`` (adaptive central differences with Richardson extrapolation).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.differentiate import jacobian

from stvtol_dynamics.model import Model

Array = NDArray[np.float64]


def linearize(
    model: Model,
    state: ArrayLike,
    command: ArrayLike,
    wind: ArrayLike = (0.0, 0.0, 0.0),
    lumped: ArrayLike = (0.0, 0.0, 0.0),
    initial_step: float = 1e-3,
) -> tuple[Array, Array]:
    """(A, B) of ``model`` at one operating point (unbatched state and command)."""
    x0 = np.asarray(state, dtype=float)
    u0 = np.asarray(command, dtype=float)
    w = np.asarray(wind, dtype=float)
    d = np.asarray(lumped, dtype=float)

    def f_state(x: Array) -> Array:
        # scipy passes x with shape (n, ...); the model wants the state on the last axis.
        batch = np.moveaxis(x, 0, -1)
        return np.moveaxis(model.derivative(batch, u0, w, d), -1, 0)

    def f_command(u: Array) -> Array:
        batch = np.moveaxis(u, 0, -1)
        return np.moveaxis(model.derivative(np.broadcast_to(x0, batch.shape[:-1] + x0.shape),
                                            batch, w, d), -1, 0)

    a = jacobian(f_state, x0, initial_step=initial_step).df
    b = jacobian(f_command, u0, initial_step=initial_step).df
    return np.asarray(a), np.asarray(b)
