"""Quaternion algebra on components, compiled (``stvtol_common.compiled.kernel``).

Quaternions are 4-tuples (x, y, z, w) of floats (scalar last, scipy's order), rotation vectors
and vectors 3-tuples, rotation matrices 9-tuples in row-major order. Every function is a
scalar kernel the other kernels of the package inline; the formulas are the ones scipy's
``Rotation`` evaluates (scipy/spatial/transform/_rotation_xp.py, scipy 1.17), so results agree
with it to rounding (tested against ``Rotation`` in test_mocap_frames.py).
"""

from __future__ import annotations

import math

from stvtol_common.compiled import kernel

#: Below this rotation angle [rad] Exp and Log use their Taylor series (scipy's threshold).
SMALL_ANGLE_RAD = 1e-3


@kernel
def quaternion_product(p: tuple, q: tuple) -> tuple:
    """Hamilton product p ⊗ q (not normalised) — scipy's composition ``P * Q`` before its
    normalisation:

        (p ⊗ q)_xyz = p_w q_xyz + q_w p_xyz + p_xyz × q_xyz,    (p ⊗ q)_w = p_w q_w − p_xyz · q_xyz
    """
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    return (pw * qx + qw * px + (py * qz - pz * qy),
            pw * qy + qw * py + (pz * qx - px * qz),
            pw * qz + qw * pz + (px * qy - py * qx),
            pw * qw - px * qx - py * qy - pz * qz)


@kernel
def normalised(q: tuple) -> tuple:
    """q / ‖q‖, the norm summed left to right (x, y, z, w). A zero q gives NaN (no raise)."""
    x, y, z, w = q
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    return (x / norm, y / norm, z / norm, w / norm)


@kernel
def canonical(q: tuple) -> tuple:
    """q/‖q‖, negated when w < 0 (q and −q are the same rotation; the frame maps' form)."""
    x, y, z, w = normalised(q)
    sign = -1.0 if w < 0.0 else 1.0
    return (x * sign, y * sign, z * sign, w * sign)


@kernel
def scipy_canonical(q: tuple) -> tuple:
    """q or −q as scipy's ``as_quat(canonical=True)`` returns it: −q when w < 0, or when w = 0
    and the first nonzero of x, y, z is negative (not normalised here)."""
    x, y, z, w = q
    first = w
    if first == 0.0:
        first = x
        if first == 0.0:
            first = y
            if first == 0.0:
                first = z
    if first < 0.0:
        return (-x, -y, -z, -w)
    return (x, y, z, w)


@kernel
def rotvec_to_quaternion(v: tuple) -> tuple:
    """Exp: rotation vector v [rad] → unit quaternion (scipy ``Rotation.from_rotvec``):

        q = (s(θ)·v, cos(θ/2)),  θ = ‖v‖,  s = sin(θ/2)/θ, or 1/2 − θ²/48 + θ⁴/3840 for θ ≤ 1e-3
    """
    vx, vy, vz = v
    angle = math.sqrt(vx * vx + vy * vy + vz * vz)
    if angle <= SMALL_ANGLE_RAD:
        angle2 = angle * angle
        scale = 0.5 - angle2 / 48.0 + angle2 * angle2 / 3840.0
    else:
        scale = math.sin(angle / 2.0) / angle
    return (scale * vx, scale * vy, scale * vz, math.cos(angle / 2.0))


@kernel
def quaternion_to_rotvec(q: tuple) -> tuple:
    """Log: unit quaternion → rotation vector [rad] (scipy ``Rotation.as_rotvec``): q taken with
    w ≥ 0, θ = 2·atan2(‖q_xyz‖, w), v = s(θ)·q_xyz with s = θ/sin(θ/2), or
    2 + θ²/12 + 7θ⁴/2880 for θ ≤ 1e-3."""
    x, y, z, w = q
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    angle = 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), w)
    if angle <= SMALL_ANGLE_RAD:
        angle2 = angle * angle
        scale = 2.0 + angle2 / 12.0 + 7.0 * angle2 * angle2 / 2880.0
    else:
        scale = angle / math.sin(angle / 2.0)
    return (scale * x, scale * y, scale * z)


@kernel
def quaternion_to_matrix(q: tuple) -> tuple:
    """R(q) of a unit quaternion as 9 floats, row-major (scipy ``Rotation.as_matrix``):

        R = [[x²−y²−z²+w², 2(xy−zw), 2(xz+yw)], [2(xy+zw), −x²+y²−z²+w², 2(yz−xw)],
             [2(xz−yw), 2(yz+xw), −x²−y²+z²+w²]]
    """
    x, y, z, w = q
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    return (x2 - y2 - z2 + w2, 2.0 * (xy - zw), 2.0 * (xz + yw),
            2.0 * (xy + zw), -x2 + y2 - z2 + w2, 2.0 * (yz - xw),
            2.0 * (xz - yw), 2.0 * (yz + xw), -x2 - y2 + z2 + w2)


def warm() -> None:
    """Compile the kernels for the argument types the callers pass (float tuples)."""
    q = (0.0, 0.0, 0.0, 1.0)
    quaternion_product(q, q)
    normalised(q)
    canonical(q)
    scipy_canonical(q)
    rotvec_to_quaternion((0.0, 0.0, 0.0))
    quaternion_to_rotvec(q)
    quaternion_to_matrix(q)
