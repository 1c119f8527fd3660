"""Constant-velocity Kalman filter for three axes sharing one 2×2 covariance, compiled.

Per axis the state is (value, rate) with F = [[1, Δt], [0, 1]],
Q = q·[[Δt³/3, Δt²/2], [Δt²/2, Δt]] (white acceleration of PSD q [unit²/s³]) and the
measurement z = value + v, v ~ N(0, r), H = [1, 0] (Bar-Shalom, Li & Kirubarajan, *Estimation
with Applications to Tracking and Navigation*, §6.2.2; ``cv_filter`` module docstring). The
three axes share P because r and q are isotropic.

A filter lives in a *block* of 9 floats: value (x, y, z), rate (x, y, z), then the covariance
(p_vv, p_vr, p_rr) of P = [[p_vv, p_vr], [p_vr, p_rr]]. The kernels update a block in place.
"""

from __future__ import annotations

import numpy as np

from stvtol_common.compiled import kernel

#: Offsets in a filter block.
VALUE, RATE, P_VV, P_VR, P_RR = 0, 3, 6, 7, 8
BLOCK_SIZE = 9


@kernel
def cv_initialise(block: np.ndarray, value: tuple, measurement_variance: float,
                  rate_variance: float) -> None:
    """(Re)start from one measurement: value, rate 0, P = diag(r, σ_rate²)."""
    for i in range(3):
        block[VALUE + i] = value[i]
        block[RATE + i] = 0.0
    block[P_VV] = measurement_variance
    block[P_VR] = 0.0
    block[P_RR] = rate_variance


@kernel
def cv_predict(block: np.ndarray, dt: float, acceleration_psd: float) -> None:
    """Time update over Δt [s]: S ← F S, P ← F P Fᵀ + Q, written out:

        value ← value + Δt·rate
        p_vv ← (p_vv + Δt p_vr) + (p_vr + Δt p_rr) Δt + q Δt³/3
        p_vr ← p_vr + Δt p_rr + q Δt²/2,    p_rr ← p_rr + q Δt
    """
    p_vv, p_vr, p_rr = block[P_VV], block[P_VR], block[P_RR]
    for i in range(3):
        block[VALUE + i] = block[VALUE + i] + dt * block[RATE + i]
    block[P_VV] = (p_vv + dt * p_vr) + (p_vr + dt * p_rr) * dt + acceleration_psd * (dt**3 / 3.0)
    block[P_VR] = p_vr + dt * p_rr + acceleration_psd * (dt**2 / 2.0)
    block[P_RR] = p_rr + acceleration_psd * dt


@kernel
def cv_update(block: np.ndarray, residual: tuple, measurement_variance: float) -> None:
    """Measurement update with the innovation ``residual`` = z − value (three floats):

        K = (p_vv, p_vr)/(p_vv + r);  value += K₀·residual, rate += K₁·residual
        P ← (I − KH) P (I − KH)ᵀ + r K Kᵀ  (Joseph form), I − KH = [[1 − K₀, 0], [−K₁, 1]]
    """
    p_vv, p_vr, p_rr = block[P_VV], block[P_VR], block[P_RR]
    r = measurement_variance
    gain_value = p_vv / (p_vv + r)
    gain_rate = p_vr / (p_vv + r)
    for i in range(3):
        block[VALUE + i] = block[VALUE + i] + gain_value * residual[i]
        block[RATE + i] = block[RATE + i] + gain_rate * residual[i]
    keep = 1.0 - gain_value
    # Row 1 of (I − KH) P; then the products with (I − KH)ᵀ, plus r K Kᵀ.
    cross = p_vr - gain_rate * p_vv
    block[P_VV] = keep * keep * p_vv + r * gain_value * gain_value
    block[P_VR] = keep * cross + r * gain_value * gain_rate
    block[P_RR] = -gain_rate * cross + (p_rr - gain_rate * p_vr) + r * gain_rate * gain_rate


@kernel
def cv_predict_rows(blocks: np.ndarray, dt: np.ndarray, acceleration_psd: float) -> None:
    """:func:`cv_predict` on each (9,) row of ``blocks`` (B, 9) with its Δt[b]."""
    for b in range(blocks.shape[0]):
        cv_predict(blocks[b], dt[b], acceleration_psd)


@kernel
def cv_update_rows(blocks: np.ndarray, residuals: np.ndarray,
                   measurement_variance: float) -> None:
    """:func:`cv_update` on each (9,) row of ``blocks`` (B, 9) with its residual row (B, 3)."""
    for b in range(blocks.shape[0]):
        cv_update(blocks[b], (residuals[b, 0], residuals[b, 1], residuals[b, 2]),
                  measurement_variance)


def warm() -> None:
    """Compile the rows kernels for (B, 9) / (B,) / (B, 3) float64 C arrays."""
    blocks = np.zeros((1, BLOCK_SIZE))
    blocks[:, P_VV] = blocks[:, P_RR] = 1.0
    cv_predict_rows(blocks, np.full(1, 0.005), 0.3)
    cv_update_rows(blocks, np.zeros((1, 3)), 1e-6)
