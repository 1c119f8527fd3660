"""Batch-invariant products of small matrices.

``numpy.matmul``/``einsum`` may pick different kernels (BLAS or not, different summation
orders) for a stack of matrices and for a single one, which changes results in the last bit.
These helpers accumulate the sum over the inner index in a fixed order with elementwise
operations, so row i of a batch is bit-identical to the same inputs alone (docs/design.md §2:
run i of a batch equals that seed run alone). Meant for n ≤ 4.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def matvec(matrix: NDArray[np.float64], vector: NDArray[np.float64]) -> NDArray[np.float64]:
    """``matrix`` (..., m, n) times ``vector`` (..., n) → (..., m), broadcasting."""
    result = matrix[..., :, 0] * vector[..., None, 0]
    for k in range(1, matrix.shape[-1]):
        result = result + matrix[..., :, k] * vector[..., None, k]
    return result


def matmul(left: NDArray[np.float64], right: NDArray[np.float64]) -> NDArray[np.float64]:
    """``left`` (..., m, n) times ``right`` (..., n, p) → (..., m, p), broadcasting."""
    result = left[..., :, 0, None] * right[..., None, 0, :]
    for k in range(1, left.shape[-1]):
        result = result + left[..., :, k, None] * right[..., None, k, :]
    return result
