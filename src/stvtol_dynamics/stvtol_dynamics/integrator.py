"""Fixed-step classical Runge–Kutta (RK4) integration with substeps (docs/design.md §4/§5).

Inputs (command, wind, lumped disturbance) are held constant over the step (zero-order hold,
the plant applies the tick-k command over [t_k, t_{k+1})). The stages run in the compiled
:func:`stvtol_dynamics.kernels.rk4_rows` (one run is a batch of one).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_dynamics import layout as L
from stvtol_dynamics.kernels import rk4_rows
from stvtol_dynamics.model import Model
from stvtol_dynamics.rows import as_rows, from_rows

Array = NDArray[np.float64]


def rk4_step(
    model: Model,
    state: ArrayLike,
    command: ArrayLike,
    wind: ArrayLike,
    lumped: ArrayLike,
    duration: float,
    substeps: int,
    initial_rate: ArrayLike | None = None,
) -> Array:
    """Advance ``state`` by ``duration`` [s] in ``substeps`` RK4 steps; returns a new array.

    ``initial_rate``: f(state, inputs), the first stage k₁ of the first substep, when the
    caller has already evaluated it (the plant computes it for the disturbance truth).
    """
    first = state if initial_rate is None else initial_rate
    lead, (states, commands, winds, lumpeds, firsts) = as_rows(
        (state, model.size), (command, L.COMMAND_SIZE), (wind, 3), (lumped, L.DISTURBANCE_SIZE),
        (first, model.size))
    if firsts.shape[0] != states.shape[0]:
        firsts = np.ascontiguousarray(np.broadcast_to(firsts, states.shape))
    out = np.empty_like(states)
    rk4_rows(model.kind, model.constants, states, commands, winds, lumpeds, float(duration),
             int(substeps), firsts, initial_rate is not None, out)
    return from_rows(lead, out)
