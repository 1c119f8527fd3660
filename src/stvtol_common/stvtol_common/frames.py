"""Frame conventions of the topic contract (DESIGN.md §3), on scipy's ``Rotation``.

World ``map_ned`` (x north = wind/heading direction, y east, z down); body ``base_link_frd``.
Orientation quaternions rotate body FRD vectors into NED and travel as (x, y, z, w). The
longitudinal pitch θ (0 = nose horizontal, +nose up, hover θ₀ = π/2) is a rotation about the
body y axis: nose direction in NED = (cos θ, 0, −sin θ).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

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
    """
    rotation = Rotation.from_quat(np.asarray(quaternion_xyzw, dtype=float))
    nose = rotation.apply(np.array([1.0, 0.0, 0.0]))
    return np.arctan2(-nose[..., 2], nose[..., 0])
