"""Constant-velocity Kalman filter (white-noise acceleration model), batch-ready.

Per axis the state is s = (value, rate) with the continuous model
ṡ = [[0, 1], [0, 0]] s + [0, 1]ᵀ a, a white acceleration of power spectral density
q [unit²/s³]. The exact discretisation over Δt (Bar-Shalom, Li & Kirubarajan, *Estimation
with Applications to Tracking and Navigation*, §6.2.2) is

    F = [[1, Δt], [0, 1]],    Q = q · [[Δt³/3, Δt²/2], [Δt²/2, Δt]],

and the measurement is z = value + v, v ~ N(0, r), H = [1, 0]. Three axes share one 2×2
covariance because the measurement noise and q are isotropic (the same r and q on every axis),
so P (..., 2, 2) and the state S (..., 2, 3) (row 0 = value, row 1 = rate, one column per axis)
carry any leading batch shape (P symmetric: P[0, 1] serves both off-diagonal terms). The update
uses the Joseph form, which keeps P symmetric positive definite for any gain.

Why a Kalman filter and not finite differences: with σ = 1 mm and Δt = 5 ms, a first difference
has a velocity noise of √2·σ/Δt ≈ 0.28 m/s; the filter's steady-state velocity standard deviation
(:func:`steady_state_covariance`) is an order of magnitude lower at the default q, at the cost of
a lag that q sets (tests state both).

The filter itself is one compiled kernel pair (``kernels.cv_filter``: :func:`predict` and
:func:`update` here pack the arrays into its blocks and call its rows kernels); the bridge's
estimator calls the same kernels per stream. The rest of this module is the offline analysis
(steady state, noise figures) in scipy.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import solve_discrete_are

from stvtol_mocap_bridge.arrays import kernel_array
from stvtol_mocap_bridge.kernels import cv_filter as kernels


def transition(dt: ArrayLike) -> NDArray[np.float64]:
    """F(Δt) of the constant-velocity model, shape (..., 2, 2); Δt in seconds."""
    dt = np.asarray(dt, dtype=float)
    f = np.zeros(dt.shape + (2, 2))
    f[..., 0, 0] = 1.0
    f[..., 0, 1] = dt
    f[..., 1, 1] = 1.0
    return f


def process_noise(dt: ArrayLike, acceleration_psd: float) -> NDArray[np.float64]:
    """Q(Δt) = q·[[Δt³/3, Δt²/2], [Δt²/2, Δt]] (q in unit²/s³), shape (..., 2, 2)."""
    dt = np.asarray(dt, dtype=float)
    q = np.empty(dt.shape + (2, 2))
    q[..., 0, 0] = dt**3 / 3.0
    q[..., 0, 1] = q[..., 1, 0] = dt**2 / 2.0
    q[..., 1, 1] = dt
    return acceleration_psd * q


def _blocks(state: NDArray[np.float64], covariance: NDArray[np.float64]
            ) -> tuple[NDArray[np.float64], tuple[int, ...]]:
    """(..., 2, 3) states and (..., 2, 2) covariances → (B, 9) kernel blocks, leading shape."""
    state = np.asarray(state, dtype=np.float64)
    covariance = np.asarray(covariance, dtype=np.float64)
    shape = np.broadcast_shapes(state.shape[:-2], covariance.shape[:-2])
    blocks = np.empty(shape + (kernels.BLOCK_SIZE,))
    blocks[..., kernels.VALUE:kernels.VALUE + 3] = state[..., 0, :]
    blocks[..., kernels.RATE:kernels.RATE + 3] = state[..., 1, :]
    blocks[..., kernels.P_VV] = covariance[..., 0, 0]
    blocks[..., kernels.P_VR] = covariance[..., 0, 1]
    blocks[..., kernels.P_RR] = covariance[..., 1, 1]
    return blocks.reshape(-1, kernels.BLOCK_SIZE), shape


def _unblock(blocks: NDArray[np.float64], shape: tuple[int, ...]
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(B, 9) kernel blocks → (..., 2, 3) states and (..., 2, 2) covariances."""
    blocks = blocks.reshape(shape + (kernels.BLOCK_SIZE,))
    state = np.stack([blocks[..., kernels.VALUE:kernels.VALUE + 3],
                      blocks[..., kernels.RATE:kernels.RATE + 3]], axis=-2)
    p_vv, p_vr, p_rr = (blocks[..., i] for i in (kernels.P_VV, kernels.P_VR, kernels.P_RR))
    covariance = np.stack([np.stack([p_vv, p_vr], -1), np.stack([p_vr, p_rr], -1)], axis=-2)
    return state, covariance


def predict(
    state: NDArray[np.float64], covariance: NDArray[np.float64], dt: ArrayLike,
    acceleration_psd: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Time update: S⁻ = F S, P⁻ = F P Fᵀ + Q (``kernels.cv_filter.cv_predict``)."""
    blocks, shape = _blocks(state, covariance)
    dts = kernel_array(np.broadcast_to(np.asarray(dt, dtype=np.float64), shape).reshape(-1),
                       (len(blocks),))
    kernels.cv_predict_rows(blocks, dts, float(acceleration_psd))
    return _unblock(blocks, shape)


def update(
    state: NDArray[np.float64], covariance: NDArray[np.float64], residual: ArrayLike,
    measurement_variance: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Measurement update with innovation ``residual`` = z − H S⁻ (shape (..., 3)).

    K = P⁻Hᵀ/(H P⁻ Hᵀ + r); S⁺ = S⁻ + K·residual; P⁺ = (I − KH) P⁻ (I − KH)ᵀ + K r Kᵀ
    (``kernels.cv_filter.cv_update``).
    """
    blocks, shape = _blocks(state, covariance)
    residuals = kernel_array(
        np.broadcast_to(np.asarray(residual, dtype=np.float64), shape + (3,)).reshape(-1, 3),
        (len(blocks), 3))
    kernels.cv_update_rows(blocks, residuals, float(measurement_variance))
    return _unblock(blocks, shape)


def initial_covariance(measurement_variance: float, rate_std: float) -> NDArray[np.float64]:
    """P after a (re)initialisation from one measurement: diag(r, σ_rate²)."""
    return np.diag([measurement_variance, rate_std**2])


def steady_state_covariance(
    dt: float, acceleration_psd: float, measurement_variance: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(P⁻, P⁺) of the filter at a constant rate 1/Δt, from the discrete Riccati equation.

    P⁻ solves P = F P Fᵀ − F P Hᵀ (H P Hᵀ + r)⁻¹ H P Fᵀ + Q (scipy ``solve_discrete_are`` on the
    dual system); P⁺ = P⁻ − P⁻Hᵀ(H P⁻ Hᵀ + r)⁻¹ H P⁻. √P⁺[1, 1] is the velocity error standard
    deviation that noise alone causes.
    """
    f = transition(dt)
    h = np.array([[1.0, 0.0]])
    prior = solve_discrete_are(f.T, h.T, process_noise(dt, acceleration_psd),
                               np.array([[measurement_variance]]))
    gain = prior @ h.T / (h @ prior @ h.T + measurement_variance)
    posterior = (np.eye(2) - gain @ h) @ prior
    return prior, posterior


def steady_state_error_figures(
    dt: float, acceleration_psd: float, measurement_variance: float
) -> tuple[float, float]:
    """(noise-only rate error std, rate lag per unit of constant acceleration [s]) at steady state.

    With the steady gain K and A = (I − KH)F, a true constant-rate signal gives the error
    recursion e⁺ₖ₊₁ = A e⁺ₖ + K vₖ₊₁, whose stationary covariance solves the Lyapunov equation
    Σ = A Σ Aᵀ + r K Kᵀ (scipy ``solve_discrete_lyapunov``). A constant acceleration a adds the
    model error w = a·(Δt²/2, Δt) per step; the steady bias is e = −(I − A)⁻¹ (I − KH) w, and the
    second figure is its rate component divided by a (negative: the estimate lags).
    """
    from scipy.linalg import solve_discrete_lyapunov

    prior, _ = steady_state_covariance(dt, acceleration_psd, measurement_variance)
    h = np.array([[1.0, 0.0]])
    gain = prior @ h.T / (prior[0, 0] + measurement_variance)
    i_kh = np.eye(2) - gain @ h
    a = i_kh @ transition(dt)
    noise_cov = solve_discrete_lyapunov(a, measurement_variance * gain @ gain.T)
    bias = -np.linalg.solve(np.eye(2) - a, i_kh @ np.array([[dt**2 / 2.0], [dt]]))
    return float(np.sqrt(noise_cov[1, 1])), float(bias[1, 0])
