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

The maps are linear in the components (p ↦ W p, q ↦ M q with M the 4×4 matrix of the bilinear
q ↦ W ⊗ q ⊗ B): :func:`frame_maps` builds the matrices once per convention and the compiled
kernels (``kernels.frames``) apply them, for one pose and for a batch alike.
"""

from __future__ import annotations

from enum import StrEnum
from functools import cache
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation

from stvtol_mocap_bridge.arrays import kernel_array
from stvtol_mocap_bridge.kernels.frames import map_quaternions_rows, map_vectors_rows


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


class FrameMaps(NamedTuple):
    """The linear maps of one convention (float64, C order, read-only): p_ned = world · p_m,
    q_ned ∝ forward · q_m, p_m = world_inverse · p_ned, q_m ∝ backward · q_ned."""

    world: NDArray[np.float64]  # W (3×3)
    forward: NDArray[np.float64]  # matrix of q ↦ W ⊗ q ⊗ B (4×4)
    world_inverse: NDArray[np.float64]  # Wᵀ
    backward: NDArray[np.float64]  # matrix of q ↦ W⁻¹ ⊗ q ⊗ B⁻¹


def frame_maps(frame: MocapFrame | str) -> FrameMaps:
    """The :class:`FrameMaps` of a mocap convention (built once per convention)."""
    return _frame_maps(MocapFrame(frame))


@cache
def _frame_maps(convention: MocapFrame) -> FrameMaps:
    """The quaternion product is bilinear, so q ↦ W ⊗ q ⊗ B is a constant linear map of the four
    quaternion components; its columns are scipy's compositions W · e_i · B of the basis
    quaternions e_i."""
    world, body = world_and_body_rotations(convention)
    basis = np.eye(4)
    forward = np.stack([(world * Rotation.from_quat(e) * body).as_quat() for e in basis], axis=1)
    backward = np.stack(
        [(world.inv() * Rotation.from_quat(e) * body.inv()).as_quat() for e in basis], axis=1)
    world_matrix = world.as_matrix()
    # Read-only C arrays, shared by every user of the convention: constants, not state (an
    # object-graph walk such as the envelope's state discovery must not take a 3×3 or 4×4 map
    # for per-row memory when B is 3 or 4). The kernels are warmed for read-only maps.
    maps = FrameMaps(*(np.ascontiguousarray(m, dtype=np.float64)
                       for m in (world_matrix, forward, world_matrix.T, backward)))
    for matrix in maps:
        matrix.flags.writeable = False
    return maps


def _map(vector_map: NDArray[np.float64], quaternion_map: NDArray[np.float64],
         positions: ArrayLike, quaternions: ArrayLike
         ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Apply the position and quaternion maps to (..., 3) and (..., 4) arrays (any leading
    shapes, each its own) with the compiled rows kernels."""
    p = np.asarray(positions, dtype=np.float64)
    q = np.asarray(quaternions, dtype=np.float64)
    p_rows = kernel_array(p.reshape(-1, 3), (p.size // 3, 3))
    q_rows = kernel_array(q.reshape(-1, 4), (q.size // 4, 4))
    p_out = np.empty_like(p_rows)
    q_out = np.empty_like(q_rows)
    map_vectors_rows(vector_map, p_rows, p_out)
    map_quaternions_rows(quaternion_map, q_rows, q_out)
    return p_out.reshape(p.shape), q_out.reshape(q.shape)


def mocap_to_ned(
    position_mocap: ArrayLike, quaternion_mocap_xyzw: ArrayLike, frame: MocapFrame | str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mocap pose → (position NED [m], quaternion FRD→NED (x, y, z, w)); shapes (..., 3), (..., 4).

    p_ned = W p_m and q_ned = W ⊗ q_m ⊗ B (module docstring). The quaternion must be a unit
    quaternion (validate first); the result is canonicalised to w ≥ 0 (and renormalised).
    """
    maps = frame_maps(frame)
    return _map(maps.world, maps.forward, position_mocap, quaternion_mocap_xyzw)


def ned_to_mocap(
    position_ned: ArrayLike, quaternion_frd_ned_xyzw: ArrayLike, frame: MocapFrame | str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """NED/FRD pose → mocap pose (position [m] in the mocap world, quaternion B_m → W_m).

    p_m = Wᵀ p_ned and q_m = W⁻¹ ⊗ q_ned ⊗ B⁻¹; canonical w ≥ 0.
    """
    maps = frame_maps(frame)
    return _map(maps.world_inverse, maps.backward, position_ned, quaternion_frd_ned_xyzw)
