"""Frame conventions of the topic contract (docs/design.md §3).

World ``map_ned`` (x north = wind/heading direction, y east, z down); body ``base_link_frd``.
Orientation quaternions rotate body FRD vectors into NED and travel as (x, y, z, w). The
longitudinal pitch θ (0 = nose horizontal, +nose up, hover θ₀ = π/2) is a rotation about the
body y axis: nose direction in NED = (cos θ, 0, −sin θ).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

MAP_NED = "map_ned"
BASE_LINK_FRD = "base_link_frd"

#: Pitch of the hover attitude θ₀ [rad].
HOVER_PITCH = np.pi / 2


def pitch_to_quaternion(pitch: ArrayLike) -> NDArray[np.float64]:
    """Quaternion(s) (x, y, z, w), body FRD → NED, of a pure pitch θ [rad]; shape (..., 4)."""
    half = 0.5 * np.asarray(pitch, dtype=float)
    zeros = np.zeros_like(half)
    return np.stack([zeros, np.sin(half), zeros, np.cos(half)], axis=-1)


def quaternion_to_pitch(quaternion_xyzw: ArrayLike) -> NDArray[np.float64]:
    """Longitudinal pitch θ [rad] in (−π, π] of quaternion(s) (x, y, z, w).

    θ = atan2(−n_z, n_x) with n the body nose axis in NED. Unlike a ZYX Euler pitch it has no
    singularity at hover (θ = π/2) and recovers the angle of :func:`pitch_to_quaternion` exactly.
    n is the first column of the rotation matrix, which scaled by ‖q‖² (atan2 does not mind) is
    n_x = w² + x² − y² − z², n_z = 2(xz − wy): no ``Rotation`` object is built for a number the
    nodes need on every message (≈ 60 µs each; tested equal to ``Rotation.apply``). Raises
    ValueError, as ``Rotation.from_quat`` does, for a zero or NaN quaternion.
    """
    q = np.asarray(quaternion_xyzw, dtype=float)
    scale = np.max(np.abs(q), axis=-1, keepdims=True)
    if not np.all(scale > 0.0):
        raise ValueError(f"quaternion {q.tolist()} has zero or NaN norm")
    q = q / scale  # largest component ±1: the squares below cannot overflow or underflow
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2.0 * (w * y - x * z), w * w + x * x - y * y - z * z)


# One sample at a time (the nodes, per message): plain floats, the same numbers as the array
# functions above bit for bit (the same operations in the same order; tested), without their
# array overhead.
def pitch_quaternion(pitch: float) -> tuple[float, float, float, float]:
    """:func:`pitch_to_quaternion` of one pitch θ [rad]: (x, y, z, w)."""
    half = 0.5 * float(pitch)
    return (0.0, math.sin(half), 0.0, math.cos(half))


def pitch_of(x: float, y: float, z: float, w: float) -> float:
    """:func:`quaternion_to_pitch` of one quaternion (x, y, z, w) [rad]; ValueError for a zero
    or NaN one."""
    scale = max(abs(x), abs(y), abs(z), abs(w))
    if not scale > 0.0 or math.isnan(x) or math.isnan(y) or math.isnan(z) or math.isnan(w):
        raise ValueError(f"quaternion {[x, y, z, w]} has zero or NaN norm")
    x, y, z, w = x / scale, y / scale, z / scale, w / scale
    return math.atan2(2.0 * (w * y - x * z), w * w + x * x - y * y - z * z)
