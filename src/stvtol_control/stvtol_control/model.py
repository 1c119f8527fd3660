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

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_dynamics import layout as L
from stvtol_dynamics.nominal import INPUT_STEPS, STATE_STEPS, NominalLongitudinalModel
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


def _float_rows(values: Array, shape: tuple[int, ...], count: int) -> list[list[float]]:
    """``values`` (..., n) broadcast to ``shape`` as ``count`` lists of n floats."""
    if values.ndim == 1:
        return [values.tolist()] * count
    if values.shape[:-1] != shape:
        values = np.broadcast_to(values, shape + values.shape[-1:])
    return values.reshape(count, values.shape[-1]).tolist()


class ChannelModel:
    """a(x, u), f(x), b(x, u), B and J₁, J₂ on the (θ, z) channels, batched."""

    def __init__(self, params: VehicleParameters, reference_input: ArrayLike | None = None) -> None:
        self.params = params
        self.nominal = NominalLongitudinalModel(params)
        trim = hover_trim(params)
        self.trim = trim
        #: u₀ = (δ₀, σ₀): the observers' fixed split point (still-air hover trim by default).
        self.reference_input: Array = (
            np.array([trim.deflection, trim.throttle]) if reference_input is None
            else np.asarray(reference_input, dtype=float)
        )
        #: Still-air hover state (θ₀, z=0, q=0, w=0) — where gains are designed.
        self.hover_x1 = np.array([trim.pitch, 0.0])

    def accelerations(self, state: ArrayLike, inputs: ArrayLike) -> Array:
        """a = (q̇, ẇ), shape (..., 2)."""
        return self.nominal.channel_accelerations(state, inputs)

    def split(self, state: ArrayLike, inputs: ArrayLike) -> tuple[Array, Array]:
        """(f(x), b(x, u)) of the observers' split: f = a(x, u₀), b = a(x, u) − a(x, u₀).

        One batched model call for both evaluations.
        """
        state = np.asarray(state, dtype=float)
        inputs = np.asarray(inputs, dtype=float)
        shape = np.broadcast_shapes(state.shape[:-1], inputs.shape[:-1])
        both_inputs = np.empty(shape + (2, 2))
        both_inputs[..., 0, :] = inputs
        both_inputs[..., 1, :] = self.reference_input
        values = self.accelerations(np.broadcast_to(state, shape + (6,))[..., None, :],
                                    both_inputs)
        f = values[..., 1, :]
        return f, values[..., 0, :] - f

    def f_and_jacobians(self, state: ArrayLike) -> tuple[Array, Array, Array]:
        """(f, J₁, J₂) at (x, u₀): J₁ = ∂f/∂(θ, z), J₂ = ∂f/∂(q, w) by central differences
        with the nominal model's steps (∂f/∂z ≡ 0, see ``DIFFERENCED_COLUMNS``), all seven
        evaluations in one model call."""
        state = np.asarray(state, dtype=float)
        count = 1 + 2 * len(DIFFERENCED_COLUMNS)
        rows = np.broadcast_to(state[..., None, :], state.shape[:-1] + (count, 6)).copy()
        for k, column in enumerate(DIFFERENCED_COLUMNS):
            rows[..., 1 + 2 * k, column] += STATE_STEPS[column]
            rows[..., 2 + 2 * k, column] -= STATE_STEPS[column]
        values = self.accelerations(rows, self.reference_input)
        steps = STATE_STEPS[list(DIFFERENCED_COLUMNS)]
        derivative = (values[..., 1::2, :] - values[..., 2::2, :]) / (2.0 * steps[:, None])
        jacobian = np.swapaxes(derivative, -1, -2)  # (..., 2 outputs, columns θ, q, w)
        j1 = np.zeros(jacobian.shape[:-1] + (2,))
        j1[..., 0] = jacobian[..., 0]
        return values[..., 0, :], j1, jacobian[..., 1:3]

    def accelerations_and_input_matrix(self, state: ArrayLike, inputs: ArrayLike,
                                       matrix_inputs: ArrayLike | None = None
                                       ) -> tuple[Array, Array]:
        """(a(x, u), B(x, u_B)) in one model call: B by central differences in u about
        u_B = ``matrix_inputs`` (default u) — five rows, a at u and B's four about u_B."""
        state = np.asarray(state, dtype=float)
        u = np.asarray(inputs, dtype=float)
        u_b = u if matrix_inputs is None else np.asarray(matrix_inputs, dtype=float)
        shape = np.broadcast_shapes(state.shape[:-1], u.shape[:-1], u_b.shape[:-1])
        rows = np.empty(shape + (5, 2))
        rows[..., 0, :] = u
        rows[..., 1:, :] = u_b[..., None, :]
        for k in range(2):
            rows[..., 1 + 2 * k, k] += INPUT_STEPS[k]
            rows[..., 2 + 2 * k, k] -= INPUT_STEPS[k]
        values = self.accelerations(np.broadcast_to(state, shape + (6,))[..., None, :], rows)
        derivative = (values[..., 1::2, :] - values[..., 2::2, :]) / (2.0 * INPUT_STEPS[:, None])
        return values[..., 0, :], np.swapaxes(derivative, -1, -2)

    def interior_input(self, inputs: ArrayLike) -> Array:
        """u pulled 10⁻⁵ inside the actuator box: the nominal model clips its inputs, so a
        central difference at a limit would see half (or no) slope."""
        u = np.asarray(inputs, dtype=float)
        limit = self.params.servo_max_deflection - INTERIOR_MARGIN
        return np.stack([np.clip(u[..., 0], -limit, limit),
                         np.clip(u[..., 1], INTERIOR_MARGIN, 1.0 - INTERIOR_MARGIN)], axis=-1)

    def input_matrix(self, state: ArrayLike, inputs: ArrayLike) -> Array:
        """B = ∂a/∂u at (x, u), shape (..., 2, 2); rows (q̇, ẇ), columns (δ, σ_T)."""
        return self.nominal.input_matrix(state, inputs)

    def hover_jacobians(self) -> tuple[Array, Array]:
        """(J₁, J₂) at the still-air hover trim: the operating point of the gain design."""
        state = full_state(self.hover_x1, np.zeros(2))
        return self.nominal.state_jacobians(state, self.reference_input)


class OneRunChannelModel(ChannelModel):
    """The channel model of one run (an observer or controller node): the same a(x, u), each
    row of a call evaluated on Python floats — the scalar path of :mod:`stvtol_dynamics.xp`.

    One node tick asks for 2–7 rows at a time (13 in all for the SCFO, 5 for the ESMC); one row
    costs ≈ 13 µs on floats, one vectorised call on a handful of rows ≈ 150 µs. The results
    equal :class:`ChannelModel`'s to rounding (``math`` and numpy transcendentals may differ in
    the last bit; tested to 1e-12). Batches keep :class:`ChannelModel`: its vectorised
    operations are the same for every row whatever the batch size, which the campaign's
    batch-row-equals-single-run check relies on.
    """

    def accelerations(self, state: ArrayLike, inputs: ArrayLike) -> Array:
        """a = (q̇, ẇ), shape (..., 2), row by row on floats."""
        state = np.asarray(state, dtype=float)
        inputs = np.asarray(inputs, dtype=float)
        shape = np.broadcast_shapes(state.shape[:-1], inputs.shape[:-1])
        count = math.prod(shape)
        row_accelerations = self.nominal.row_accelerations
        values = [row_accelerations(x, u)[:0:-1] for x, u in  # (q̇, ẇ) of (u̇, ẇ, q̇)
                  zip(_float_rows(state, shape, count), _float_rows(inputs, shape, count),
                      strict=True)]
        return np.array(values, dtype=float).reshape(shape + (2,))
