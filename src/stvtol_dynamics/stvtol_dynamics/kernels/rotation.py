"""Attitude kernels: rotation matrix and kinematics of a unit quaternion (x, y, z, w).

Body FRD → NED, Hamilton convention, scalar last. R = (w² − |v|²)I + 2vvᵀ + 2w[v]ₓ written out
element-wise (a test checks it against ``scipy.spatial.transform``).
"""

from __future__ import annotations

from stvtol_common.compiled import kernel
from stvtol_dynamics.kernels.constants import Array


@kernel
def rotation_row(
    x: float,
    y: float,
    z: float,
    w: float,
    out: Array,
) -> None:
    """R(q) of the quaternion (x, y, z, w) into ``out`` (3, 3)."""
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    out[0, 0] = 1 - 2 * (yy + zz)
    out[0, 1] = 2 * (xy - wz)
    out[0, 2] = 2 * (xz + wy)
    out[1, 0] = 2 * (xy + wz)
    out[1, 1] = 1 - 2 * (xx + zz)
    out[1, 2] = 2 * (yz - wx)
    out[2, 0] = 2 * (xz - wy)
    out[2, 1] = 2 * (yz + wx)
    out[2, 2] = 1 - 2 * (xx + yy)


@kernel
def rotation_rows(
    quaternions: Array,
    out: Array,
) -> None:
    """R of each row of ``quaternions`` (B, 4) into ``out`` (B, 3, 3)."""
    for b in range(quaternions.shape[0]):
        q = quaternions[b]
        rotation_row(q[0], q[1], q[2], q[3], out[b])


@kernel
def to_body(
    rotation: Array,
    north: float,
    east: float,
    down: float,
) -> tuple[float, float, float]:
    """Rᵀ v [same unit as v]: body FRD components of the NED vector v."""
    return (rotation[0, 0] * north + rotation[1, 0] * east + rotation[2, 0] * down,
            rotation[0, 1] * north + rotation[1, 1] * east + rotation[2, 1] * down,
            rotation[0, 2] * north + rotation[1, 2] * east + rotation[2, 2] * down)


@kernel
def quaternion_rate_row(
    quaternion: Array,
    rates: Array,
    out: Array,
    start: int,
) -> None:
    """q̇ = ½ q ⊗ (ω, 0) for body rates ω (3,) [rad/s] into ``out[start:start + 4]``."""
    x, y, z, w = quaternion[0], quaternion[1], quaternion[2], quaternion[3]
    p, q, r = 0.5 * rates[0], 0.5 * rates[1], 0.5 * rates[2]
    out[start] = w * p + y * r - z * q
    out[start + 1] = w * q + z * p - x * r
    out[start + 2] = w * r + x * q - y * p
    out[start + 3] = -x * p - y * q - z * r
