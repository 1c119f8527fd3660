"""Equivalent sliding-mode control on (θ, q, z, w) (docs/design.md §8).

With e₁ = x₁ − x₁ᵣ, e₂ = x₂ − x₂ᵣ and the sliding variable s = λ∘e₁ + e₂:

    u_eq = B⁻¹(−f(x̂) − λ∘e₂ + ẋ₂ᵣ),  u_sw = −B⁻¹ K∘tanh(s/ε),  u_d = −B⁻¹ d̂,
    u = u_eq + u_sw + u_d  (then actuator saturation).

``EsmcGains.decoupling`` chooses the matrix that is inverted: the full B (docs/design.md) or, by
default, its diagonal (see the field's comment).

The nominal acceleration is nonlinear in u, so f and B come from the split about the previous
command u_p where the vehicle is (:mod:`stvtol_control.model`): f = a(x̂, u_p) − B u_p,
B = ∂a/∂u(x̂, u_p); u is then one Newton step on a(x̂, u) + d̂ = ẋ₂ᵣ − λ∘e₂ − K∘tanh(s/ε),
giving ṡ = −K∘tanh(s/ε) + (d − d̂) on the nominal model. In the boundary layer |s| < ε this is
ṡ ≈ −(K/ε)s, so the nominal error dynamics have poles −λ and −K/ε per channel (used by the PID
bandwidth rule). Guidelines (paper): K above the worst-case estimation error |d − d̂|; ε trades
chattering against accuracy. B must be nonsingular: |det B| below ``min_det`` or a condition
number above ``max_condition`` raises :class:`SingularInputMatrixError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_control.kernels.esmc import EsmcConstants, esmc_rows
from stvtol_control.model import ChannelModel
from stvtol_control.rows import as_rows

Array = NDArray[np.float64]


class SingularInputMatrixError(ValueError):
    """B(x̂, u_p) is (nearly) singular: the ESMC cannot invert it."""


@dataclass(frozen=True)
class EsmcGains:
    """λ [1/s], K [rad/s², m/s²], ε [rad/s, m/s] per channel (θ, z)."""

    lam: tuple[float, float] = (8.0, 3.0)
    switching: tuple[float, float] = (4.0, 1.0)
    boundary: tuple[float, float] = (0.4, 0.2)
    min_det: float = 1e-6
    max_condition: float = 1e6
    #: "full": invert B (docs/design.md §8); "diagonal": invert diag(B) — each channel uses its own
    #: input (δ for θ, σ_T for z) and the cross terms are left to the observer and the next
    #: tick's Newton step. Default "diagonal": the still-air model's cross term ∂q̇/∂σ_T
    #: (slipstream on the wing) is wrong in a belly wind, and inverting it destabilises the
    #: 5–6 m/s hover (README, "Decisions").
    decoupling: str = "diagonal"
    #: r_d: the ESMC compensates the external part of d̂ through a first-order low-pass at
    #: r_d·λ per channel (docs/design.md §8); 0: raw, as the study states the law.
    disturbance_ratio: float = 0.25
    #: r_i: the PID's integral pole at r_i·λ per channel (the bandwidth-matching rule).
    integral_ratio: float = 0.15
    #: The q in the ESMC's e₂ and model: "measured" (the gyro) or "estimate" (the observer's q̂,
    #: the study's law).
    pitch_rate: str = "measured"

    def __post_init__(self) -> None:
        for name in ("lam", "switching", "boundary"):
            values = np.asarray(getattr(self, name), dtype=float)
            if values.shape != (2,) or not np.all(np.isfinite(values)):
                raise ValueError(f"ESMC {name} must be 2 finite values, got {values.tolist()}")
        if np.any(np.asarray(self.lam) <= 0.0):
            raise ValueError(f"ESMC lam {list(self.lam)} must be > 0")
        if np.any(np.asarray(self.switching) < 0.0):
            raise ValueError(f"ESMC switching gain {list(self.switching)} must be ≥ 0")
        if np.any(np.asarray(self.boundary) <= 0.0):
            raise ValueError(f"ESMC boundary layer {list(self.boundary)} must be > 0")
        if self.decoupling not in ("full", "diagonal"):
            raise ValueError(f"ESMC decoupling '{self.decoupling}' is not full or diagonal")
        if not (np.isfinite(self.integral_ratio) and 0.0 < self.integral_ratio <= 1.0):
            raise ValueError(f"integral ratio {self.integral_ratio} must be in (0, 1]")
        if not (np.isfinite(self.disturbance_ratio) and 0.0 <= self.disturbance_ratio <= 1.0):
            raise ValueError(f"disturbance ratio {self.disturbance_ratio} must be in [0, 1]")
        if self.pitch_rate not in ("estimate", "measured"):
            raise ValueError(f"ESMC pitch rate '{self.pitch_rate}' is not estimate or measured")

    @property
    def reaching_rate(self) -> NDArray[np.float64]:
        """K/ε per channel [1/s]: the boundary-layer pole."""
        return np.asarray(self.switching, float) / np.asarray(self.boundary, float)


def _raise_singular(index: tuple[int, ...], det: float, cond: float, min_det: float,
                    max_condition: float) -> None:
    raise SingularInputMatrixError(
        f"ESMC: input matrix B = ∂(q̇, ẇ)/∂(δ, σ_T) is singular at batch row {index}: "
        f"det B = {det:.3g} (min {min_det:g}), cond B = {cond:.3g} "
        f"(max {max_condition:g}); the operating point leaves the controllable envelope"
    )


def _invertible(det: Any, cond: Any, min_det: float, max_condition: float) -> Any:
    """B invertible enough: min_det ≤ |det B| < ∞ and cond B < max_condition (NaN fails);
    elementwise for arrays, a bool for floats."""
    magnitude = abs(det)
    return (magnitude >= min_det) & (magnitude < math.inf) & (cond < max_condition)


def _bad_rows(det: Array, cond: Array, min_det: float, max_condition: float) -> Array:
    return ~_invertible(det, cond, min_det, max_condition)


def check_input_matrix(b: Array, min_det: float, max_condition: float) -> None:
    """Raise :class:`SingularInputMatrixError` naming the rows where B is not invertible."""
    det = np.linalg.det(b)
    cond = np.linalg.cond(b) if np.all(np.isfinite(b)) else np.full(b.shape[:-2], np.inf)
    bad = _bad_rows(det, cond, min_det, max_condition)
    if np.any(bad):
        index = tuple(int(i) for i in np.argwhere(np.atleast_1d(bad))[0])
        row_det = np.atleast_1d(det)[index] if np.ndim(det) else det
        row_cond = np.atleast_1d(cond)[index] if np.ndim(cond) else cond
        _raise_singular(index, float(row_det), float(row_cond), min_det, max_condition)


class ESMC:
    """Batch ESMC: ``control(x̂, d̂, reference, u_p, horizontal)`` → (u, s); one call is
    :func:`stvtol_control.kernels.esmc.esmc_rows` for a batch and one run alike."""

    def __init__(self, model: ChannelModel, gains: EsmcGains) -> None:
        self.model = model
        self.gains = gains
        self.constants = EsmcConstants(
            float(gains.lam[0]), float(gains.lam[1]), float(gains.switching[0]),
            float(gains.switching[1]), float(gains.boundary[0]), float(gains.boundary[1]),
            int(gains.decoupling == "diagonal"))

    def control(self, estimate: ArrayLike, disturbance: ArrayLike, x1_ref: ArrayLike,
                x2_ref: ArrayLike, x2_ref_rate: ArrayLike, previous_input: ArrayLike,
                horizontal: ArrayLike | None = None,
                actuator_state: ArrayLike | None = None) -> tuple[Array, Array]:
        """u = (δ, σ_T) before saturation and the sliding variable s, each (..., 2).

        ``estimate`` = (θ̂, ẑ, q̂, ŵ); references x₁ᵣ = (θ_r, z_r), x₂ᵣ = (q_r, w_r),
        ẋ₂ᵣ = (q̇_r, ẇ_r); ``previous_input`` = u_p, the command the observer's d̂ refers to
        (the acceleration now is a(x̂, u_p) + d̂); ``actuator_state`` = u_a, where the modelled
        actuators are (default u_p): the Newton step is taken about u_a with B = B(x̂, u_a),
        i.e. f = a(x̂, u_p) − B u_a in the docs/design.md formula.
        """
        x = np.asarray(estimate, dtype=float)
        arrays = [np.asarray(a, dtype=float) for a in (
            disturbance, x1_ref, x2_ref, x2_ref_rate, previous_input,
            0.0 if horizontal is None else horizontal,
            previous_input if actuator_state is None else actuator_state)]
        shape = np.broadcast_shapes(x.shape[:-1], *(a.shape[:-1] for a in arrays))
        u = np.empty(shape + (2,))
        s = np.empty(shape + (2,))
        check = np.empty(shape + (2,))
        esmc_rows(self.model.constants, self.constants, as_rows(x, shape, 4),
                  *(as_rows(a, shape, 2) for a in arrays),
                  u.reshape(-1, 2), s.reshape(-1, 2), check.reshape(-1, 2))
        self.check(check)
        return u, s

    def check(self, check: Array) -> None:
        """Raise :class:`SingularInputMatrixError` for the first row whose (det B, cond B) in
        ``check`` (..., 2) (the kernel's output) is not invertible enough."""
        g = self.gains
        if check.size == 2 and _invertible(check.item(0), check.item(1), g.min_det,
                                           g.max_condition):
            return  # one row, invertible: as the arrays' test below, on two floats
        bad = _bad_rows(check[..., 0], check[..., 1], g.min_det, g.max_condition)
        if np.any(bad):
            index = tuple(int(i) for i in np.argwhere(np.atleast_1d(bad))[0])
            det = np.atleast_1d(check[..., 0])[index]
            cond = np.atleast_1d(check[..., 1])[index]
            _raise_singular(index, float(det), float(cond), g.min_det, g.max_condition)
