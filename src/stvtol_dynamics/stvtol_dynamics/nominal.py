"""The nominal longitudinal model that observers and controllers use (docs/design.md §5, §7).

It is the 3-DOF equations of :mod:`stvtol_dynamics.longitudinal` in still air, with no
disturbance and with the commanded inputs taken as achieved (no motor or servo lag): the
virtual inputs u = (δ, σ_T) are the common deflection [rad] and the common throttle [0..1],
so T_L = T_R = σ_T·T_max and δ_L = δ_R = δ. The measured/estimated channels are ordered as in
docs/design.md §7: x₁ = (θ, z), x₂ = (q, w), accelerations a = (q̇, ẇ).

For an observer or controller it provides the accelerations a(x, u), the input matrix
B = ∂a/∂u and the state Jacobians J₁ = ∂a/∂x₁, J₂ = ∂a/∂x₂ at any operating point (central
differences with fixed steps, vectorised over the batch; ``linearization.linearize`` gives the
full-state A, B with scipy.differentiate), and the true lumped disturbance is defined against
it: d = (actual acceleration) − a(x, u_commanded).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_dynamics import layout as L
from stvtol_dynamics.longitudinal import longitudinal_accelerations
from stvtol_dynamics.parameters import VehicleParameters

Array = NDArray[np.float64]

#: Central-difference steps: state (x, z, u, w, θ, q) and inputs (δ, σ_T).
STATE_STEPS = np.array([1e-4, 1e-4, 1e-4, 1e-4, 1e-6, 1e-5])
INPUT_STEPS = np.array([1e-6, 1e-6])


class NominalLongitudinalModel:
    """a(x, u) = (u̇, ẇ, q̇) of the nominal model; helpers for (q̇, ẇ) = f + B u splits."""

    def __init__(self, params: VehicleParameters) -> None:
        self.params = params

    def accelerations(self, state: ArrayLike, inputs: ArrayLike) -> Array:
        """(u̇, ẇ, q̇), shape (..., 3), for state (x, z, u, w, θ, q) and inputs (δ, σ_T).

        δ is clipped to ±δ_max and σ_T to [0, 1] (NaN passes through), T = σ_T·T_max on both
        units, still air. One run (1-D state and inputs) is evaluated on Python floats, a batch
        vectorised (:mod:`stvtol_dynamics.xp`)."""
        p = self.params
        x = np.asarray(state, dtype=float)
        u = np.asarray(inputs, dtype=float)
        if x.ndim == 1 and u.ndim == 1:
            return np.array(self.row_accelerations(x.tolist(), u.tolist()))
        limit = p.servo_max_deflection
        deflection = np.clip(u[..., 0], -limit, limit)
        thrust = np.clip(u[..., 1], 0.0, 1.0) * p.max_thrust_per_unit
        return np.stack(
            longitudinal_accelerations(
                x[..., L.LON_U], x[..., L.LON_W], x[..., L.LON_PITCH], x[..., L.LON_PITCH_RATE],
                thrust, thrust, deflection, deflection, 0.0, 0.0, p,
            ),
            axis=-1,
        )

    def row_accelerations(self, state: Sequence[float],
                          inputs: Sequence[float]) -> tuple[float, float, float]:
        """(u̇, ẇ, q̇) of one state (x, z, u, w, θ, q) and inputs (δ, σ_T) given as Python
        floats, on the scalar path (:meth:`accelerations`' input mapping)."""
        p = self.params
        _, _, velocity_x, velocity_z, pitch, pitch_rate = state
        deflection, throttle = inputs
        limit = p.servo_max_deflection
        deflection = min(max(deflection, -limit), limit)
        thrust = min(max(throttle, 0.0), 1.0) * p.max_thrust_per_unit
        return longitudinal_accelerations(velocity_x, velocity_z, pitch, pitch_rate, thrust,
                                          thrust, deflection, deflection, 0.0, 0.0, p)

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
