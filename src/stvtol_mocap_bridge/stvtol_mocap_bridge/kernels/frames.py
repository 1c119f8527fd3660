"""The mocap ↔ NED/FRD pose maps, compiled (docs/design.md §3, ``mocap_frames`` module docstring).

Both maps are linear in the components: p ↦ W p (3×3) for positions and q ↦ M q (4×4) for
quaternions, where M is the matrix of the bilinear Hamilton product q ↦ W ⊗ q ⊗ B (or its
inverse) with the constant frame rotations W, B. ``mocap_frames.frame_maps`` builds the
matrices once per convention (from scipy ``Rotation``); these kernels apply them. Each row is
summed left to right over every column, zeros included.
"""

from __future__ import annotations

import numpy as np

from stvtol_common.compiled import kernel
from stvtol_mocap_bridge.kernels.quaternion import canonical


@kernel
def map_vector(matrix: np.ndarray, v: tuple) -> tuple:
    """matrix · v for a 3×3 matrix and a 3-vector (a position [m])."""
    x, y, z = v
    return (matrix[0, 0] * x + matrix[0, 1] * y + matrix[0, 2] * z,
            matrix[1, 0] * x + matrix[1, 1] * y + matrix[1, 2] * z,
            matrix[2, 0] * x + matrix[2, 1] * y + matrix[2, 2] * z)


@kernel
def map_quaternion(matrix: np.ndarray, q: tuple) -> tuple:
    """The quaternion map q ↦ M q (4×4), then the canonical form: unit, w ≥ 0."""
    x, y, z, w = q
    return canonical((
        matrix[0, 0] * x + matrix[0, 1] * y + matrix[0, 2] * z + matrix[0, 3] * w,
        matrix[1, 0] * x + matrix[1, 1] * y + matrix[1, 2] * z + matrix[1, 3] * w,
        matrix[2, 0] * x + matrix[2, 1] * y + matrix[2, 2] * z + matrix[2, 3] * w,
        matrix[3, 0] * x + matrix[3, 1] * y + matrix[3, 2] * z + matrix[3, 3] * w))


@kernel
def map_vectors_rows(matrix: np.ndarray, vectors: np.ndarray, out: np.ndarray) -> None:
    """:func:`map_vector` on each row of (N, 3) ``vectors`` into (N, 3) ``out``."""
    for b in range(vectors.shape[0]):
        x, y, z = map_vector(matrix, (vectors[b, 0], vectors[b, 1], vectors[b, 2]))
        out[b, 0] = x
        out[b, 1] = y
        out[b, 2] = z


@kernel
def map_quaternions_rows(matrix: np.ndarray, quaternions: np.ndarray, out: np.ndarray) -> None:
    """:func:`map_quaternion` on each row of (N, 4) ``quaternions`` into (N, 4) ``out``."""
    for b in range(quaternions.shape[0]):
        x, y, z, w = map_quaternion(matrix, (quaternions[b, 0], quaternions[b, 1],
                                             quaternions[b, 2], quaternions[b, 3]))
        out[b, 0] = x
        out[b, 1] = y
        out[b, 2] = z
        out[b, 3] = w


def constant_matrix(size: int) -> np.ndarray:
    """A read-only (size, size) float64 C array: the type of ``mocap_frames.frame_maps``' maps,
    for the warm-ups."""
    matrix = np.eye(size)
    matrix.flags.writeable = False
    return matrix


def warm() -> None:
    """Compile the rows kernels for (N, n) float64 C arrays and read-only maps (the
    ``mocap_frames`` callers)."""
    vectors = np.zeros((1, 3))
    quaternions = np.array([[0.0, 0.0, 0.0, 1.0]])
    map_vectors_rows(constant_matrix(3), vectors, np.empty((1, 3)))
    map_quaternions_rows(constant_matrix(4), quaternions, np.empty((1, 4)))
