"""Constant-velocity Kalman filter (white-noise acceleration model), batch-ready.

Per axis the state is s = (value, rate) with the continuous model
ṡ = [[0, 1], [0, 0]] s + [0, 1]ᵀ a, a white acceleration of power spectral density
q [unit²/s³]. The exact discretisation over Δt (Bar-Shalom, Li & Kirubarajan, *Estimation
with Applications to Tracking and Navigation*, §6.2.2) is

    F = [[1, Δt], [0, 1]],    Q = q · [[Δt³/3, Δt²/2], [Δt²/2, Δt]],

and the measurement is z = value + v, v ~ N(0, r), H = [1, 0]. Three axes share one 2×2
covariance because the measurement noise and q are isotropic (the same r and q on every axis),
so P (..., 2, 2) and the state S (..., 2, 3) (row 0 = value, row 1 = rate, one column per axis)
carry any leading batch shape. The update uses the Joseph form, which keeps P symmetric
positive definite for any gain.

Why a Kalman filter and not finite differences: with σ = 1 mm and Δt = 5 ms, a first difference
has a velocity noise of √2·σ/Δt ≈ 0.28 m/s; the filter's steady-state velocity standard deviation
(:func:`steady_state_covariance`) is an order of magnitude lower at the default q, at the cost of
a lag that q sets (tests state both).

:class:`AxesFilter` is the same filter for one stream (one (2, 3) state, one 2×2 covariance) in
Python floats, with the matrix products written out: a per-sample numpy call on 2×2 matrices
costs microseconds where the closed form costs tenths of one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import solve_discrete_are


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


def predict(
    state: NDArray[np.float64], covariance: NDArray[np.float64], dt: ArrayLike,
    acceleration_psd: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Time update: S⁻ = F S, P⁻ = F P Fᵀ + Q."""
    f = transition(dt)
    predicted_state = f @ state
    predicted_cov = f @ covariance @ np.swapaxes(f, -1, -2) + process_noise(dt, acceleration_psd)
    return predicted_state, predicted_cov


def update(
    state: NDArray[np.float64], covariance: NDArray[np.float64], residual: ArrayLike,
    measurement_variance: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Measurement update with innovation ``residual`` = z − H S⁻ (shape (..., 3)).

    K = P⁻Hᵀ/(H P⁻ Hᵀ + r); S⁺ = S⁻ + K·residual; P⁺ = (I − KH) P⁻ (I − KH)ᵀ + K r Kᵀ.
    """
    innovation_var = covariance[..., 0, 0] + measurement_variance
    gain = covariance[..., :, 0] / innovation_var[..., None]  # (..., 2)
    new_state = state + gain[..., :, None] * np.asarray(residual, dtype=float)[..., None, :]
    i_kh = np.broadcast_to(np.eye(2), covariance.shape).copy()
    i_kh[..., :, 0] -= gain
    new_cov = i_kh @ covariance @ np.swapaxes(i_kh, -1, -2)
    new_cov += measurement_variance * gain[..., :, None] * gain[..., None, :]
    return new_state, new_cov


class AxesFilter:
    """:func:`predict` / :func:`update` for one stream of three axes, in Python floats.

    State: ``value`` and ``rate`` (three floats each, one per axis; row 0 and row 1 of the (2, 3)
    state), covariance P = [[p_vv, p_vr], [p_vr, p_rr]] shared by the axes. With F and Q as in
    the module docstring, the products written out are

        predict:  value ← value + Δt·rate
                  p_vv ← (p_vv + Δt p_vr) + (p_vr + Δt p_rr) Δt + q Δt³/3
                  p_vr ← p_vr + Δt p_rr + q Δt²/2,    p_rr ← p_rr + q Δt
        update:   K = (p_vv, p_vr)/(p_vv + r);  value += K₀·residual, rate += K₁·residual
                  P ← (I − KH) P (I − KH)ᵀ + r K Kᵀ  (Joseph form), with I − KH = [[1 − K₀, 0],
                  [−K₁, 1]]

    (tested against the array functions, which it equals to rounding).
    """

    __slots__ = ("value", "rate", "p_vv", "p_vr", "p_rr")

    def __init__(self, value: Sequence[float], measurement_variance: float,
                 rate_std: float) -> None:
        """(Re)start from one measurement: rate 0, P = :func:`initial_covariance`."""
        self.value = [float(v) for v in value]
        self.rate = [0.0, 0.0, 0.0]
        self.p_vv = float(measurement_variance)
        self.p_vr = 0.0
        self.p_rr = float(rate_std) ** 2

    @property
    def state(self) -> NDArray[np.float64]:
        """The (2, 3) state (row 0 value, row 1 rate)."""
        return np.array([self.value, self.rate])

    @property
    def covariance(self) -> NDArray[np.float64]:
        """The 2×2 covariance P."""
        return np.array([[self.p_vv, self.p_vr], [self.p_vr, self.p_rr]])

    def predict(self, dt: float, acceleration_psd: float) -> None:
        """Time update over Δt [s]: S ← F S, P ← F P Fᵀ + Q."""
        p_vv, p_vr, p_rr = self.p_vv, self.p_vr, self.p_rr
        self.value = [v + dt * r for v, r in zip(self.value, self.rate, strict=True)]
        self.p_vv = ((p_vv + dt * p_vr) + (p_vr + dt * p_rr) * dt
                     + acceleration_psd * (dt**3 / 3.0))
        self.p_vr = p_vr + dt * p_rr + acceleration_psd * (dt**2 / 2.0)
        self.p_rr = p_rr + acceleration_psd * dt

    def update(self, residual: Sequence[float], measurement_variance: float) -> None:
        """Measurement update with the innovation ``residual`` = z − value (three floats)."""
        p_vv, p_vr, p_rr = self.p_vv, self.p_vr, self.p_rr
        gain_value = p_vv / (p_vv + measurement_variance)
        gain_rate = p_vr / (p_vv + measurement_variance)
        self.value = [v + gain_value * e for v, e in zip(self.value, residual, strict=True)]
        self.rate = [r + gain_rate * e for r, e in zip(self.rate, residual, strict=True)]
        keep = 1.0 - gain_value
        # Row 1 of (I − KH) P; then the products with (I − KH)ᵀ, plus r K Kᵀ.
        cross = p_vr - gain_rate * p_vv
        self.p_vv = keep * keep * p_vv + measurement_variance * gain_value * gain_value
        self.p_vr = keep * cross + measurement_variance * gain_value * gain_rate
        self.p_rr = (-gain_rate * cross + (p_rr - gain_rate * p_vr)
                     + measurement_variance * gain_rate * gain_rate)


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
