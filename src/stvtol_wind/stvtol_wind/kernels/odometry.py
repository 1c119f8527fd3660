"""The wind nodes' check and decoding of a ground-truth odometry sample (docs/design.md §3).

Input: (p_N, p_E, p_D [m], q_x, q_y, q_z, q_w, v_F, v_R, v_D [m/s body FRD]). Valid when all
ten are finite and |‖q‖ − 1| ≤ 10⁻³. The body velocity is rotated into NED with the
normalised quaternion q̂ (body → NED), v_NED = R(q̂) v_body with the rotation matrix
R = [[x²−y²−z²+w², 2(xy−zw), 2(xz+yw)], [2(xy+zw), −x²+y²−z²+w², 2(yz−xw)],
[2(xz−yw), 2(yz+xw), −x²−y²+z²+w²]] (scalar-last convention, as
``scipy.spatial.transform.Rotation.from_quat``; Shuster, "A survey of attitude
representations", J. Astronaut. Sci. 41 (1993), eq. 161).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from stvtol_common.compiled import kernel

#: Largest accepted |‖q‖ − 1|.
QUATERNION_NORM_TOLERANCE = 1e-3


@kernel
def odometry_row(
    fields: NDArray[np.float64], position: NDArray[np.float64], velocity: NDArray[np.float64]
) -> bool:
    """Check ``fields`` (10,) (module docstring); when valid write the NED position and NED
    velocity (3,) and return True, else leave them and return False."""
    for i in range(10):
        if not np.isfinite(fields[i]):
            return False
    x, y, z, w = fields[3], fields[4], fields[5], fields[6]
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    if abs(norm - 1.0) > QUATERNION_NORM_TOLERANCE:
        return False
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    u, v, s = fields[7], fields[8], fields[9]
    xx, yy, zz, ww = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    for i in range(3):
        position[i] = fields[i]
    velocity[0] = (xx - yy - zz + ww) * u + 2.0 * (xy - zw) * v + 2.0 * (xz + yw) * s
    velocity[1] = 2.0 * (xy + zw) * u + (-xx + yy - zz + ww) * v + 2.0 * (yz - xw) * s
    velocity[2] = 2.0 * (xz - yw) * u + 2.0 * (yz + xw) * v + (-xx - yy + zz + ww) * s
    return True


def warm() -> None:
    """Compile for (10,) and (3,) float64 arrays."""
    fields = np.zeros(10)
    fields[6] = 1.0
    odometry_row(fields, np.empty(3), np.empty(3))
