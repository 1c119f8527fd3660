"""The nominal longitudinal model that observers and controllers use (docs/design.md §5, §7).

It is the 3-DOF equations in still air, with no disturbance and with the commanded inputs
taken as achieved (no motor or servo lag): the virtual inputs u = (δ, σ_T) are the common
deflection [rad] and the common throttle [0..1], so T_L = T_R = σ_T·T_max and δ_L = δ_R = δ
(:func:`stvtol_dynamics.kernels.nominal_accelerations`). The measured/estimated channels are
ordered as in docs/design.md §7: x₁ = (θ, z), x₂ = (q, w), accelerations a = (q̇, ẇ).

For an observer or controller it provides the accelerations a(x, u), the input matrix
B = ∂a/∂u and the state Jacobians J₁ = ∂a/∂x₁, J₂ = ∂a/∂x₂ at any operating point (central
differences with fixed steps, one batched kernel call over all ± perturbations;
``linearization.linearize`` gives the full-state A, B with scipy.differentiate), and the true
lumped disturbance is defined against it: d = (actual acceleration) − a(x, u_commanded).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_dynamics import kernels as K
from stvtol_dynamics import layout as L
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.rows import as_rows, from_rows

Array = NDArray[np.float64]

#: Central-difference steps: state (x, z, u, w, θ, q) and inputs (δ, σ_T).
STATE_STEPS = np.array([1e-4, 1e-4, 1e-4, 1e-4, 1e-6, 1e-5])
INPUT_STEPS = np.array([1e-6, 1e-6])


class NominalLongitudinalModel:
    """a(x, u) = (u̇, ẇ, q̇) of the nominal model; helpers for (q̇, ẇ) = f + B u splits."""

    def __init__(self, params: VehicleParameters) -> None:
        self.params = params
        self.constants = K.vehicle_constants(params)

    def accelerations(self, state: ArrayLike, inputs: ArrayLike) -> Array:
        """(u̇, ẇ, q̇), shape (..., 3), for state (x, z, u, w, θ, q) and inputs (δ, σ_T).

        δ is clipped to ±δ_max and σ_T to [0, 1] (NaN passes through), T = σ_T·T_max on both
        units, still air; one run and a batch through the same rows kernel."""
        state = np.asarray(state, dtype=np.float64)[..., : L.LON_RIGID_SIZE]
        lead, (states, controls) = as_rows((state, L.LON_RIGID_SIZE), (inputs, 2))
        out = np.empty((states.shape[0], 3))
        K.nominal_accelerations_rows(self.constants, states, controls, out)
        return from_rows(lead, out)

    def row_accelerations(self, state: Sequence[float],
                          inputs: Sequence[float]) -> tuple[float, float, float]:
        """(u̇, ẇ, q̇) of one state (x, z, u, w, θ, q) and inputs (δ, σ_T) given as floats
        (the scalar kernel :func:`stvtol_dynamics.kernels.nominal_accelerations`)."""
        _, _, velocity_x, velocity_z, pitch, pitch_rate = (float(v) for v in state[:6])
        deflection, throttle = (float(v) for v in inputs)
        return K.nominal_accelerations(self.constants, velocity_x, velocity_z, pitch,
                                       pitch_rate, deflection, throttle)

    def channel_accelerations(self, state: ArrayLike, inputs: ArrayLike) -> Array:
        """a = (q̇, ẇ), shape (..., 2): the accelerations of the x₂ = (q, w) channels."""
        full = self.accelerations(state, inputs)
        return np.stack([full[..., 2], full[..., 1]], axis=-1)

    def input_matrix(self, state: ArrayLike, inputs: ArrayLike) -> Array:
        """B = ∂(q̇, ẇ)/∂(δ, σ_T), shape (..., 2, 2), by central differences."""
        return self._jacobian(state, inputs, wrt="inputs", columns=(0, 1))

    def state_jacobians(self, state: ArrayLike, inputs: ArrayLike) -> tuple[Array, Array]:
        """(J₁, J₂): ∂(q̇, ẇ)/∂(θ, z) and ∂(q̇, ẇ)/∂(q, w), each (..., 2, 2)."""
        j1 = self._jacobian(state, inputs, wrt="state", columns=(L.LON_PITCH, L.LON_Z))
        j2 = self._jacobian(state, inputs, wrt="state", columns=(L.LON_PITCH_RATE, L.LON_W))
        return j1, j2

    def _jacobian(
        self, state: ArrayLike, inputs: ArrayLike, wrt: str, columns: tuple[int, ...]
    ) -> Array:
        x = np.asarray(state, dtype=float)
        u = np.asarray(inputs, dtype=float)
        steps = STATE_STEPS if wrt == "state" else INPUT_STEPS
        base = x if wrt == "state" else u
        # One batched evaluation of all ± perturbations: axis −2 enumerates them.
        n = len(columns)
        perturbation = np.zeros((2 * n, base.shape[-1]))
        for k, column in enumerate(columns):
            perturbation[2 * k, column] = steps[column]
            perturbation[2 * k + 1, column] = -steps[column]
        perturbed = base[..., None, :] + perturbation
        if wrt == "state":
            values = self.channel_accelerations(perturbed, u[..., None, :])
        else:
            values = self.channel_accelerations(x[..., None, :], perturbed)
        differences = (values[..., 0::2, :] - values[..., 1::2, :]) / (
            2.0 * steps[list(columns)][:, None]
        )
        return np.swapaxes(differences, -1, -2)
