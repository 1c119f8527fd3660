"""The control-oriented view of the nominal model (docs/design.md §7, §8).

Channels: x₁ = (θ, z), x₂ = (q, w), accelerations a = (q̇, ẇ), virtual inputs u = (δ, σ_T)
(common deflection [rad], common throttle [0..1]). The nominal model of ``stvtol_dynamics``
gives a(x, u), which is nonlinear in u. Two affine splits are used, one per job:

* **Observers** split about a *fixed* reference input u₀ (the still-air hover trim):
  f(x) = a(x, u₀) and the input effect b(x, u) = a(x, u) − a(x, u₀) (docs/design.md's "B u";
  exact, not linearised). Then F = f(x) + d does not jump when the command changes, the Jacobians
  J₁ = ∂f/∂x₁, J₂ = ∂f/∂x₂ are exactly ``state_jacobians(x, u₀)``, and d̂ = x̂₃ − f(x̂) is the
  same quantity as the plant's ground truth d = (actual acceleration) − a(x, u_cmd).
* **Controllers** (ESMC) split about the previous command u_p, where the vehicle is:
  a(x, u) ≈ a(x, u_p) + B(x, u_p)(u − u_p), i.e. f_p(x) = a(x, u_p) − B(x, u_p) u_p and
  B = ∂a/∂u at (x, u_p); solving for u is one Newton step per tick on the nonlinear model.

Full nominal state: (x, z, u, w, θ, q) NED; the horizontal pair (x, u) is not estimated by the
observers and comes from the measurement (``horizontal``).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_control.kernels.model import (
    ChannelConstants,
    accelerations_and_input_matrix_rows,
    accelerations_rows,
    f_and_jacobians_rows,
    interior_input_rows,
    split_rows,
)
from stvtol_control.rows import as_rows
from stvtol_dynamics import layout as L
from stvtol_dynamics.kernels import vehicle_constants
from stvtol_dynamics.nominal import INPUT_STEPS, STATE_STEPS
from stvtol_dynamics.parameters import VehicleParameters
from stvtol_dynamics.trim import hover_trim

Array = NDArray[np.float64]

#: Distance [rad, throttle] kept from the actuator limits when B is evaluated.
INTERIOR_MARGIN = 1e-5

#: The state columns :meth:`ChannelModel.f_and_jacobians` differences for J₁ = ∂f/∂(θ, z) and
#: J₂ = ∂f/∂(q, w): the nominal model has no altitude term (constant air density, no ground
#: effect), so ∂f/∂z ≡ 0 — its central difference would be exactly 0 — and those two rows are
#: not evaluated (tested).
DIFFERENCED_COLUMNS = (L.LON_PITCH, L.LON_PITCH_RATE, L.LON_W)

#: Channel indices inside x₁, x₂, a and d̂.
PITCH, ALTITUDE = 0, 1


def full_state(x1: ArrayLike, x2: ArrayLike, horizontal: ArrayLike | None = None) -> Array:
    """(x, z, u, w, θ, q) from x₁ = (θ, z), x₂ = (q, w) and horizontal (x, u) (default 0)."""
    x1 = np.asarray(x1, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    shape = np.broadcast_shapes(x1.shape, x2.shape)
    state = np.zeros(shape[:-1] + (6,))
    state[..., L.LON_PITCH] = x1[..., PITCH]
    state[..., L.LON_Z] = x1[..., ALTITUDE]
    state[..., L.LON_PITCH_RATE] = x2[..., PITCH]
    state[..., L.LON_W] = x2[..., ALTITUDE]
    if horizontal is not None:
        h = np.asarray(horizontal, dtype=float)
        state[..., L.LON_X] = h[..., 0]
        state[..., L.LON_U] = h[..., 1]
    return state


def _batch_shape(*arrays: Array) -> tuple[int, ...]:
    return np.broadcast_shapes(*(a.shape[:-1] for a in arrays))


class ChannelModel:
    """a(x, u), f(x), b(x, u), B and J₁, J₂ on the (θ, z) channels, for one run (1-D
    arrays) or a batch (leading batch shape) through the same rows kernels
    (:mod:`stvtol_control.kernels.model`)."""

    def __init__(self, params: VehicleParameters, reference_input: ArrayLike | None = None) -> None:
        self.params = params
        trim = hover_trim(params)
        self.trim = trim
        #: u₀ = (δ₀, σ₀): the observers' fixed split point (still-air hover trim by default).
        self.reference_input: Array = (
            np.array([trim.deflection, trim.throttle]) if reference_input is None
            else np.asarray(reference_input, dtype=float)
        )
        #: Still-air hover state (θ₀, z=0, q=0, w=0) — where gains are designed.
        self.hover_x1 = np.array([trim.pitch, 0.0])

    @cached_property
    def constants(self) -> ChannelConstants:
        """The kernels' parameters (built once per model)."""
        p = self.params
        return ChannelConstants(
            vehicle_constants(p), float(self.reference_input[0]),
            float(self.reference_input[1]), float(STATE_STEPS[L.LON_PITCH]),
            float(STATE_STEPS[L.LON_PITCH_RATE]), float(STATE_STEPS[L.LON_W]),
            float(INPUT_STEPS[0]), float(INPUT_STEPS[1]),
            float(p.servo_max_deflection) - INTERIOR_MARGIN, INTERIOR_MARGIN)

    def accelerations(self, state: ArrayLike, inputs: ArrayLike) -> Array:
        """a = (q̇, ẇ), shape (..., 2)."""
        x = np.asarray(state, dtype=float)
        u = np.asarray(inputs, dtype=float)
        shape = _batch_shape(x, u)
        out = np.empty(shape + (2,))
        accelerations_rows(self.constants, as_rows(x, shape, 6), as_rows(u, shape, 2),
                           out.reshape(-1, 2))
        return out

    def split(self, state: ArrayLike, inputs: ArrayLike) -> tuple[Array, Array]:
        """(f(x), b(x, u)) of the observers' split: f = a(x, u₀), b = a(x, u) − a(x, u₀)."""
        x = np.asarray(state, dtype=float)
        u = np.asarray(inputs, dtype=float)
        shape = _batch_shape(x, u)
        f = np.empty(shape + (2,))
        b = np.empty(shape + (2,))
        split_rows(self.constants, as_rows(x, shape, 6), as_rows(u, shape, 2),
                   f.reshape(-1, 2), b.reshape(-1, 2))
        return f, b

    def f_and_jacobians(self, state: ArrayLike) -> tuple[Array, Array, Array]:
        """(f, J₁, J₂) at (x, u₀): J₁ = ∂f/∂(θ, z), J₂ = ∂f/∂(q, w) by central differences
        with the nominal model's steps (∂f/∂z ≡ 0, see ``DIFFERENCED_COLUMNS``)."""
        x = np.asarray(state, dtype=float)
        shape = x.shape[:-1]
        f = np.empty(shape + (2,))
        j1 = np.empty(shape + (2, 2))
        j2 = np.empty(shape + (2, 2))
        f_and_jacobians_rows(self.constants, as_rows(x, shape, 6), f.reshape(-1, 2),
                             j1.reshape(-1, 4), j2.reshape(-1, 4))
        return f, j1, j2

    def accelerations_and_input_matrix(self, state: ArrayLike, inputs: ArrayLike,
                                       matrix_inputs: ArrayLike | None = None
                                       ) -> tuple[Array, Array]:
        """(a(x, u), B(x, u_B)): B by central differences in u about u_B = ``matrix_inputs``
        (default u)."""
        x = np.asarray(state, dtype=float)
        u = np.asarray(inputs, dtype=float)
        u_b = u if matrix_inputs is None else np.asarray(matrix_inputs, dtype=float)
        shape = _batch_shape(x, u, u_b)
        a = np.empty(shape + (2,))
        b = np.empty(shape + (2, 2))
        accelerations_and_input_matrix_rows(self.constants, as_rows(x, shape, 6),
                                            as_rows(u, shape, 2), as_rows(u_b, shape, 2),
                                            a.reshape(-1, 2), b.reshape(-1, 4))
        return a, b

    def interior_input(self, inputs: ArrayLike) -> Array:
        """u pulled 10⁻⁵ inside the actuator box: the nominal model clips its inputs, so a
        central difference at a limit would see half (or no) slope."""
        u = np.asarray(inputs, dtype=float)
        out = np.empty(u.shape)
        interior_input_rows(self.constants, as_rows(u, u.shape[:-1], 2), out.reshape(-1, 2))
        return out

    def input_matrix(self, state: ArrayLike, inputs: ArrayLike) -> Array:
        """B = ∂a/∂u at (x, u), shape (..., 2, 2); rows (q̇, ẇ), columns (δ, σ_T)."""
        return self.accelerations_and_input_matrix(state, inputs)[1]

    def hover_jacobians(self) -> tuple[Array, Array]:
        """(J₁, J₂) at the still-air hover trim: the operating point of the gain design."""
        _, j1, j2 = self.f_and_jacobians(full_state(self.hover_x1, np.zeros(2)))
        return j1, j2
