"""Mocap frame conventions ↔ the stack's NED/FRD frames (docs/design.md §3), on scipy ``Rotation``.

A mocap pose is the pose of the rigid body's frame B_m in the mocap world frame W_m: position
p_m (in W_m) and quaternion q_m rotating B_m vectors into W_m. The stack wants position in
``map_ned`` (N) and the quaternion body FRD (F) → NED. With the constant rotations
W = R_{N←W_m} and B = R_{B_m←F}:

    p_ned = W · p_m
    R_{N←F} = W · R_{W_m←B_m} · B

and the inverse (used by the emulator): p_m = Wᵀ p_ned, R_{W_m←B_m} = Wᵀ · R_{N←F} · Bᵀ.

Supported conventions (``MocapFrame``):

* ``enu`` — REP-103 z-up: world x east, y north, z up; body FLU (x forward, y left, z up).
  W = [[0,1,0],[1,0,0],[0,0,−1]] (ENU → NED swaps x/y and flips z), B = diag(1, −1, −1)
  (FRD → FLU).
* ``yup`` — the Y-up convention of OptiTrack Motive and similar systems, world and rigid body
  alike: (x, y, z)_yup = (x, z, −y)_zup, i.e. x east, y up, z south; body x forward, y up,
  z right. It is converted to ``enu`` first by the +90° rotation about x,
  R_{zup←yup} = [[1,0,0],[0,0,−1],[0,1,0]], applied to the world and the body side.

The world axes must be set up so that the z-up world's y axis points north (the wind/heading
direction, NED x); see the package README.

The ``*_components`` functions do the same on a pose given as components (x, y, z[, w]), each a
Python float (one sample: no numpy call, ≈ 3 µs instead of ≈ 25 µs) or an array (one batch
column), with the same IEEE-754 operations in the same order as the array functions, so their
results are bit-identical (tested). :func:`quaternion_product` is the closed-form Hamilton
product the per-sample paths compose with, where a scipy ``Rotation`` composition costs ≈ 20 µs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from enum import StrEnum
from functools import cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

#: One component of a pose: a float (one sample) or an array (a batch column). The component
#: functions below do the same IEEE-754 operations in the same order on either, so a batch row
#: is bit-identical to that sample alone, and one sample needs no numpy call.
Component = float | NDArray[np.float64]
Vector3 = tuple[Component, Component, Component]
Quaternion = tuple[Component, Component, Component, Component]
Matrix = tuple[tuple[float, ...], ...]


class MocapFrame(StrEnum):
    """Frame convention of a mocap driver's ``PoseStamped``."""

    ENU = "enu"
    YUP = "yup"


#: ENU → NED for vectors (a proper rotation: 180° about (1, 1, 0)/√2).
NED_FROM_ENU = Rotation.from_matrix([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FRD → FLU for vectors (180° about x); its own inverse.
FLU_FROM_FRD = Rotation.from_matrix([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
#: Y-up → Z-up for vectors (+90° about x).
ZUP_FROM_YUP = Rotation.from_matrix([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def world_and_body_rotations(frame: MocapFrame | str) -> tuple[Rotation, Rotation]:
    """(W, B) = (R_{N←W_m}, R_{B_m←F}) for a mocap convention (module docstring)."""
    return _world_and_body(MocapFrame(frame))


@cache
def _world_and_body(convention: MocapFrame) -> tuple[Rotation, Rotation]:
    if convention is MocapFrame.ENU:
        return NED_FROM_ENU, FLU_FROM_FRD
    return NED_FROM_ENU * ZUP_FROM_YUP, ZUP_FROM_YUP.inv() * FLU_FROM_FRD


@cache
def _linear_maps(convention: MocapFrame) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                   NDArray[np.float64], NDArray[np.float64]]:
    """(W as 3×3, M_q, Wᵀ, M_q⁻¹): matrices of p ↦ W p and q ↦ W ⊗ q ⊗ B and their inverses.

    The quaternion product is bilinear, so q ↦ W ⊗ q ⊗ B is a constant linear map of the four
    quaternion components; its columns are scipy's compositions W · e_i · B of the basis
    quaternions e_i. Applying a 4×4 matrix costs a few µs against ~100 µs for two scipy
    compositions per sample, and gives the same rotation.
    """
    world, body = world_and_body_rotations(convention)
    basis = np.eye(4)
    forward = np.stack([(world * Rotation.from_quat(e) * body).as_quat() for e in basis], axis=1)
    backward = np.stack(
        [(world.inv() * Rotation.from_quat(e) * body.inv()).as_quat() for e in basis], axis=1)
    world_matrix = world.as_matrix()
    return world_matrix, forward, world_matrix.T, backward


@cache
def _linear_map_rows(convention: MocapFrame) -> tuple[Matrix, Matrix, Matrix, Matrix]:
    """:func:`_linear_maps` as tuples of float rows (for :func:`_apply_rows`)."""
    return tuple(tuple(tuple(row) for row in matrix.tolist())  # type: ignore[return-value]
                 for matrix in _linear_maps(convention))


def _apply(matrix: NDArray[np.float64], vectors: ArrayLike) -> NDArray[np.float64]:
    """matrix · v for every v in (..., n); an elementwise sum, not BLAS, so each row's result is
    bit-identical whatever the batch shape (run i of a batch = that run alone)."""
    return np.sum(np.asarray(vectors, dtype=float)[..., None, :] * matrix, axis=-1)


def _apply_rows(matrix: Matrix, vector: Sequence[Component]) -> tuple[Component, ...]:
    """:func:`_apply` on components: each row summed left to right over every column, zeros
    included — the order of numpy's reduction over the last axis, so bit-identical to it."""
    if len(vector) == 3:
        x, y, z = vector
        return tuple(m0 * x + m1 * y + m2 * z for m0, m1, m2 in matrix)
    x, y, z, w = vector
    return tuple(m0 * x + m1 * y + m2 * z + m3 * w for m0, m1, m2, m3 in matrix)


def _canonical(quaternion: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit quaternion(s) with w ≥ 0 (q and −q are the same rotation)."""
    quaternion = quaternion / np.linalg.norm(quaternion, axis=-1, keepdims=True)
    return np.where(quaternion[..., 3:4] < 0.0, -quaternion, quaternion)


def mocap_to_ned(
    position_mocap: ArrayLike, quaternion_mocap_xyzw: ArrayLike, frame: MocapFrame | str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mocap pose → (position NED [m], quaternion FRD→NED (x, y, z, w)); shapes (..., 3), (..., 4).

    p_ned = W p_m and q_ned = W ⊗ q_m ⊗ B (module docstring). The quaternion must be a unit
    quaternion (validate first); the result is canonicalised to w ≥ 0.
    """
    world_matrix, forward, _, _ = _linear_maps(MocapFrame(frame))
    position_ned = _apply(world_matrix, position_mocap)
    quaternion_ned = _apply(forward, quaternion_mocap_xyzw)
    return position_ned, _canonical(quaternion_ned)


def ned_to_mocap(
    position_ned: ArrayLike, quaternion_frd_ned_xyzw: ArrayLike, frame: MocapFrame | str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """NED/FRD pose → mocap pose (position [m] in the mocap world, quaternion B_m → W_m).

    p_m = Wᵀ p_ned and q_m = W⁻¹ ⊗ q_ned ⊗ B⁻¹; canonical w ≥ 0.
    """
    _, _, world_inverse, backward = _linear_maps(MocapFrame(frame))
    position_mocap = _apply(world_inverse, position_ned)
    quaternion_mocap = _apply(backward, quaternion_frd_ned_xyzw)
    return position_mocap, _canonical(quaternion_mocap)


# ---- the same on components (one sample in Python floats, or batch columns) ----------------

def component_sqrt(value: Component) -> Component:
    """√value of a float (``math``) or of an array (numpy); both correctly rounded (IEEE)."""
    return math.sqrt(value) if isinstance(value, float) else np.sqrt(value)


def component_where(condition: bool | NDArray[np.bool_], if_true: Component,
                    if_false: Component) -> Component:
    """``if_true if condition else if_false`` for one sample, ``np.where`` for a batch."""
    if isinstance(condition, bool):
        return if_true if condition else if_false
    return np.where(condition, if_true, if_false)


def quaternion_product(p: Sequence[Component], q: Sequence[Component]) -> Quaternion:
    """Hamilton product p ⊗ q of quaternions (x, y, z, w) — scipy's ``Rotation`` composition
    ``P * Q`` before its normalisation (not normalised here):

        (p ⊗ q)_xyz = p_w q_xyz + q_w p_xyz + p_xyz × q_xyz,    (p ⊗ q)_w = p_w q_w − p_xyz · q_xyz
    """
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    return (pw * qx + qw * px + (py * qz - pz * qy),
            pw * qy + qw * py + (pz * qx - px * qz),
            pw * qz + qw * pz + (px * qy - py * qx),
            pw * qw - px * qx - py * qy - pz * qz)


def normalised_quaternion(q: Sequence[Component]) -> Quaternion:
    """q / ‖q‖, the norm summed left to right (the order of ``np.linalg.norm(q, axis=-1)``)."""
    x, y, z, w = q
    norm = component_sqrt(x * x + y * y + z * z + w * w)
    return (x / norm, y / norm, z / norm, w / norm)


def canonical_quaternion(q: Sequence[Component]) -> Quaternion:
    """:func:`_canonical` on components: q/‖q‖, negated where w < 0 (bit-identical to it)."""
    x, y, z, w = normalised_quaternion(q)
    sign = component_where(w < 0.0, -1.0, 1.0)
    return (x * sign, y * sign, z * sign, w * sign)


def mocap_to_ned_components(
    position_mocap: Sequence[Component], quaternion_mocap_xyzw: Sequence[Component],
    frame: MocapFrame | str,
) -> tuple[Vector3, Quaternion]:
    """:func:`mocap_to_ned` on components — floats for one sample (no numpy call on the way) or
    batch columns — with the same operations in the same order, so bit-identical to it."""
    world_matrix, forward, _, _ = _linear_map_rows(MocapFrame(frame))
    return (_apply_rows(world_matrix, position_mocap),  # type: ignore[return-value]
            canonical_quaternion(_apply_rows(forward, quaternion_mocap_xyzw)))


def ned_to_mocap_components(
    position_ned: Sequence[Component], quaternion_frd_ned_xyzw: Sequence[Component],
    frame: MocapFrame | str,
) -> tuple[Vector3, Quaternion]:
    """:func:`ned_to_mocap` on components (see :func:`mocap_to_ned_components`)."""
    _, _, world_inverse, backward = _linear_map_rows(MocapFrame(frame))
    return (_apply_rows(world_inverse, position_ned),  # type: ignore[return-value]
            canonical_quaternion(_apply_rows(backward, quaternion_frd_ned_xyzw)))
