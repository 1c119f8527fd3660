"""Roll and yaw errors of the 6-DOF attitude (docs/design.md §8 "Lateral").

R = R_y(θ)·R_res with θ = atan2(2(wy − xz), w² + x² − y² − z²) the longitudinal pitch (body
nose axis in the NED x–z plane, no singularity at hover); the residual r = p(θ)* ⊗ q̂ (q̂ the
unit quaternion, p(θ) the pure pitch, Hamilton product) as a rotation vector
2·atan2(|v|, w)·v/|v| (w ≥ 0 branch, the series 2 + a²/12 + 7a⁴/2880 for small angles a, as
scipy's ``Rotation.as_rotvec``); its body-x part is the roll φ and its body-z part the yaw ψ.
"""

from __future__ import annotations

import math

from stvtol_common.compiled import kernel
from stvtol_control.rows import Array


@kernel
def roll_yaw_row(x: float, y: float, z: float, w: float) -> tuple[float, float]:
    """(φ, ψ) [rad] of the quaternion (x, y, z, w) (any non-zero norm; module docstring)."""
    scale = max(max(abs(x), abs(y)), max(abs(z), abs(w)))
    x, y, z, w = x / scale, y / scale, z / scale, w / scale
    pitch = math.atan2(2.0 * (w * y - x * z), w * w + x * x - y * y - z * z)
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    s, c = math.sin(0.5 * pitch), math.cos(0.5 * pitch)
    # r = conj(p) ⊗ q with conj(p) = (0, −s, 0, c)
    rw = c * w + s * y
    rx = c * x - s * z
    ry = c * y - s * w
    rz = c * z + s * x
    if rw < 0.0:
        rx, ry, rz, rw = -rx, -ry, -rz, -rw
    angle = 2.0 * math.atan2(math.sqrt(rx * rx + ry * ry + rz * rz), rw)
    if angle <= 1e-3:
        factor = 2.0 + angle * angle / 12.0 + 7.0 * angle ** 4 / 2880.0
    else:
        factor = angle / math.sin(0.5 * angle)
    return factor * rx, factor * rz


@kernel
def roll_yaw_rows(quaternions: Array, out: Array) -> None:
    """:func:`roll_yaw_row` for each row of (N, 4) quaternions (x, y, z, w) into (N, 2)."""
    for n in range(quaternions.shape[0]):
        q = quaternions[n]
        out[n, 0], out[n, 1] = roll_yaw_row(q[0], q[1], q[2], q[3])
