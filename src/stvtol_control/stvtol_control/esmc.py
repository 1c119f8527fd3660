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

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_control.model import ChannelModel, full_state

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

    @property
    def reaching_rate(self) -> NDArray[np.float64]:
        """K/ε per channel [1/s]: the boundary-layer pole."""
        return np.asarray(self.switching, float) / np.asarray(self.boundary, float)


def check_input_matrix(b: Array, min_det: float, max_condition: float) -> None:
    """Raise :class:`SingularInputMatrixError` naming the rows where B is not invertible."""
    det = np.linalg.det(b)
    cond = np.linalg.cond(b) if np.all(np.isfinite(b)) else np.full(b.shape[:-2], np.inf)
    bad = ~np.isfinite(det) | (np.abs(det) < min_det) | ~(cond < max_condition)
    if np.any(bad):
        index = tuple(int(i) for i in np.argwhere(np.atleast_1d(bad))[0])
        row_det = np.atleast_1d(det)[index] if np.ndim(det) else det
        row_cond = np.atleast_1d(cond)[index] if np.ndim(cond) else cond
        raise SingularInputMatrixError(
            f"ESMC: input matrix B = ∂(q̇, ẇ)/∂(δ, σ_T) is singular at batch row {index}: "
            f"det B = {float(row_det):.3g} (min {min_det:g}), cond B = {float(row_cond):.3g} "
            f"(max {max_condition:g}); the operating point leaves the controllable envelope"
        )


class ESMC:
    """Batch ESMC: ``control(x̂, d̂, reference, u_p, horizontal)`` → (u, s)."""

    def __init__(self, model: ChannelModel, gains: EsmcGains) -> None:
        self.model = model
        self.gains = gains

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
        g = self.gains
        x = np.asarray(estimate, dtype=float)
        x1, x2 = x[..., 0:2], x[..., 2:4]
        u_p = self.model.interior_input(previous_input)
        u_a = u_p if actuator_state is None else self.model.interior_input(actuator_state)
        state = full_state(x1, x2, horizontal)
        acceleration, b = self.model.accelerations_and_input_matrix(state, u_p, u_a)
        if g.decoupling == "diagonal":
            b = b * np.eye(2)
        check_input_matrix(b, g.min_det, g.max_condition)
        lam = np.asarray(g.lam, float)
        e1 = x1 - np.asarray(x1_ref, float)
        e2 = x2 - np.asarray(x2_ref, float)
        s = lam * e1 + e2
        f = acceleration - np.einsum("...ij,...j->...i", b, u_a)
        demand = (-f - lam * e2 + np.asarray(x2_ref_rate, float)
                  - np.asarray(g.switching, float) * np.tanh(s / np.asarray(g.boundary, float))
                  - np.asarray(disturbance, float))
        return np.linalg.solve(b, demand[..., None])[..., 0], s
