"""Argument checks shared by the cores: a failed check raises ``ValueError`` naming the key,
the value and the rule, so a node can pass the message straight to the user."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


def finite(name: str, value: float) -> float:
    """``value`` as float; ``ValueError`` unless it is finite."""
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name} = {value!r} must be a finite number")
    return number


def positive(name: str, value: float) -> float:
    """``value`` as float; ``ValueError`` unless finite and > 0."""
    number = finite(name, value)
    if not number > 0.0:
        raise ValueError(f"{name} = {value!r} must be > 0")
    return number


def non_negative(name: str, value: float) -> float:
    """``value`` as float; ``ValueError`` unless finite and ≥ 0."""
    number = finite(name, value)
    if number < 0.0:
        raise ValueError(f"{name} = {value!r} must be >= 0")
    return number


def array_non_negative(name: str, values: ArrayLike) -> NDArray[np.float64]:
    """``values`` as a float array; ``ValueError`` unless every element is finite and ≥ 0."""
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)) or np.any(array < 0.0):
        raise ValueError(f"{name} = {np.array2string(array)} must be finite and >= 0")
    return array


def array_positive(name: str, values: ArrayLike) -> NDArray[np.float64]:
    """``values`` as a float array; ``ValueError`` unless every element is finite and > 0."""
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)) or np.any(array <= 0.0):
        raise ValueError(f"{name} = {np.array2string(array)} must be finite and > 0")
    return array
