"""Horizontal position loop, shared by SSMC and PID (docs/design.md §8).

    e_x = x_r − x,  e_u = u_r − u,
    θ_d = θ₀ − sat((k_x e_x + k_u e_u + k_i ∫e_x) / g, tilt_limit)

Tilting the nose toward +x (θ below θ₀) accelerates the vehicle toward +x. θ₀ is the still-air
hover trim pitch. The integrator carries the wind trim (≈ 40° of tilt in a 6 m/s belly wind),
so ``tilt_limit`` defaults to 60°, and it stops integrating while the tilt is saturated in the
direction of the error (anti-windup).

Gains from one bandwidth ω_x (:meth:`PositionLoopGains.from_bandwidth`): with the still-air
small-tilt model ẍ = g·tilt and ideal inner loops, the closed loop
s³ + k_u s² + k_x s + k_i = (s + ω_x)³ has a triple pole at −ω_x, i.e.
k_u = 3ω_x, k_x = 3ω_x², k_i = ω_x³. ω_x is the one number of the loop; its default
(:data:`DEFAULT_BANDWIDTH`) is calibrated on the PID baseline (docs/reproduction.md §2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_control.kernels.position_loop import PositionConstants, position_loop_rows
from stvtol_control.rows import as_column, own_state

Array = NDArray[np.float64]


#: Default ω_x [rad/s], calibrated on the PID's FAWG hover (docs/reproduction.md §2).
DEFAULT_BANDWIDTH = 0.647


@dataclass(frozen=True)
class PositionLoopGains:
    """k_x [1/s²], k_u [1/s], k_i [1/s³], tilt limit [rad], gravity g [m/s²]."""

    k_x: float = 3.0 * DEFAULT_BANDWIDTH**2
    k_u: float = 3.0 * DEFAULT_BANDWIDTH
    k_i: float = DEFAULT_BANDWIDTH**3
    tilt_limit: float = np.radians(60.0)
    gravity: float = 9.81

    @classmethod
    def from_bandwidth(cls, bandwidth: float, tilt_limit: float = np.radians(60.0),
                       gravity: float = 9.81) -> PositionLoopGains:
        """The triple-pole rule: (k_x, k_u, k_i) = (3ω², 3ω, ω³) for ω_x = ``bandwidth``
        [rad/s] (module docstring)."""
        if not (np.isfinite(bandwidth) and bandwidth > 0.0):
            raise ValueError(f"position loop bandwidth {bandwidth} rad/s must be > 0")
        return cls(3.0 * bandwidth**2, 3.0 * bandwidth, bandwidth**3, tilt_limit, gravity)

    def __post_init__(self) -> None:
        for name in ("k_x", "k_u", "k_i"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"position loop gain {name} = {getattr(self, name)} must be ≥ 0")
        if not 0.0 < self.tilt_limit < np.pi / 2:
            raise ValueError(f"tilt_limit {self.tilt_limit} rad must be in (0, π/2)")


class HorizontalPositionLoop:
    """Batch outer loop: (x, u, x_r, u_r) → θ_d
    (:func:`stvtol_control.kernels.position_loop.position_loop_rows`)."""

    def __init__(self, gains: PositionLoopGains, hover_pitch: float,
                 batch_shape: tuple[int, ...] = ()) -> None:
        self.gains = gains
        self.hover_pitch = float(hover_pitch)
        self.constants = PositionConstants(float(gains.k_x), float(gains.k_u), float(gains.k_i),
                                           float(gains.tilt_limit), float(gains.gravity),
                                           self.hover_pitch)
        self.batch_shape = tuple(batch_shape)
        self.integral: Array = np.zeros(self.batch_shape)

    def reset(self, integral: ArrayLike = 0.0) -> None:
        """Set ∫e_x [m·s]."""
        self.integral = np.broadcast_to(np.asarray(integral, float), self.integral.shape).copy()

    def step(self, x: ArrayLike, u: ArrayLike, x_ref: ArrayLike, u_ref: ArrayLike,
             dt: float, integrate: bool = True) -> tuple[Array, Array]:
        """θ_d [rad] and the saturation flag; integrates ∫e_x unless frozen/saturated."""
        shape = self.batch_shape
        self.integral = own_state(self.integral, shape)
        out = np.empty(shape)
        saturated = np.empty(shape)
        position_loop_rows(self.constants, as_column(x, shape), as_column(u, shape),
                           as_column(x_ref, shape), as_column(u_ref, shape), float(dt),
                           int(integrate), self.integral.reshape(-1), out.reshape(-1),
                           saturated.reshape(-1))
        return out, saturated != 0.0
