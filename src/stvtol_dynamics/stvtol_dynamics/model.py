"""What a plant model is to the integrator, the linearisation and the simulator, and the calls
every model makes into the compiled rows kernels (:mod:`stvtol_dynamics.kernels.plant`).

A model names its equations (``kind``: ``kernels.THREE_DOF`` or ``kernels.SIX_DOF``), its
state ``size`` and its :class:`~stvtol_dynamics.kernels.VehicleConstants`; the functions below
take any leading batch shape and hand the kernels (N, n) rows (:mod:`stvtol_dynamics.rows`).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_dynamics import kernels as K
from stvtol_dynamics import layout as L
from stvtol_dynamics.rows import as_rows, from_rows

Array = NDArray[np.float64]


class Model(Protocol):
    """What the integrator and the linearisation need from a plant model."""

    size: int
    kind: int  # stvtol_dynamics.kernels.THREE_DOF or SIX_DOF
    constants: K.VehicleConstants

    def derivative(self, state: Array, command: Array, wind: Array, lumped: Array) -> Array:
        """ẋ = f(x, command, wind, lumped)."""

    def normalize(self, state: Array) -> Array:
        """Project the state back onto its manifold (e.g. unit quaternion)."""


def derivative(model: Model, state: ArrayLike, command: ArrayLike, wind: ArrayLike,
               lumped: ArrayLike) -> Array:
    """ẋ of ``model`` for state (..., n), command (..., 4), wind NED (..., 3), lumped d
    (..., 3): :func:`stvtol_dynamics.kernels.derivative_rows`."""
    lead, (states, commands, winds, lumpeds) = as_rows(
        (state, model.size), (command, L.COMMAND_SIZE), (wind, 3), (lumped, L.DISTURBANCE_SIZE))
    out = np.empty_like(states)
    K.derivative_rows(model.kind, model.constants, states, commands, winds, lumpeds, out)
    return from_rows(lead, out)


def normalize(model: Model, state: Array) -> Array:
    """The state projected back onto its manifold, in place when ``state`` is a C-contiguous
    float64 array (:func:`stvtol_dynamics.kernels.normalize_rows`)."""
    states = np.asarray(state, dtype=np.float64)
    if not states.flags.carray:
        states = states.copy()
    K.normalize_rows(model.kind, states.reshape(-1, model.size))
    return states


def longitudinal_state(model: Model, state: ArrayLike) -> Array:
    """(x, z, u, w, θ, q) of a model's state (..., n), shape (..., 6)."""
    lead, (states,) = as_rows((state, model.size))
    out = np.empty((states.shape[0], L.LON_RIGID_SIZE))
    K.longitudinal_state_rows(model.kind, states, out)
    return from_rows(lead, out)
