"""Mocap frame conventions ↔ the stack's NED/FRD frames (DESIGN.md §3), on scipy's ``Rotation``.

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
"""

from __future__ import annotations

from enum import StrEnum
from functools import cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation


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


def mocap_to_ned(
    position_mocap: ArrayLike, quaternion_mocap_xyzw: ArrayLike, frame: MocapFrame | str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Mocap pose → (position NED [m], quaternion FRD→NED (x, y, z, w)); shapes (..., 3), (..., 4).

    The quaternion must be a unit quaternion (validate first); the result is canonicalised to
    w ≥ 0.
    """
    world, body = world_and_body_rotations(frame)
    position_ned = world.apply(np.asarray(position_mocap, dtype=float))
    attitude = world * Rotation.from_quat(np.asarray(quaternion_mocap_xyzw, dtype=float)) * body
    return np.asarray(position_ned, dtype=float), attitude.as_quat(canonical=True)


def ned_to_mocap(
    position_ned: ArrayLike, quaternion_frd_ned_xyzw: ArrayLike, frame: MocapFrame | str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """NED/FRD pose → mocap pose (position [m] in the mocap world, quaternion B_m → W_m)."""
    world, body = world_and_body_rotations(frame)
    position_mocap = world.inv().apply(np.asarray(position_ned, dtype=float))
    attitude = (
        world.inv() * Rotation.from_quat(np.asarray(quaternion_frd_ned_xyzw, dtype=float))
        * body.inv()
    )
    return np.asarray(position_mocap, dtype=float), attitude.as_quat(canonical=True)
