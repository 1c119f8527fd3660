"""The mocap emulator's measurement model for one capture, compiled (``emulator_core``).

Per capture of a run, in NED/FRD, then converted to the mocap convention
(p_m = Wᵀ p, q_m = M⁻¹ q, canonical; ``kernels.frames``):

    p_meas = p_true + σ_p·n_p + o·d/‖d‖   (the last term on outlier captures only)
    q_meas = q_true ⊗ Exp(σ_θ·n_θ)         (body-side attitude noise)

with the run's variates of this capture: normals (n_p, n_θ, d) = n[0:3], n[3:6], n[6:9] and
uniforms u; the capture is delivered when u[0] ≥ p_drop and no scheduled window covers it, and
is an outlier when u[1] < p_outlier or one is scheduled. The draws come from one generator per
run, taken in a fixed order by :func:`draw_captures`; the capture kernels only do the
arithmetic.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stvtol_common.compiled import kernel
from stvtol_mocap_bridge.kernels.frames import constant_matrix, map_quaternion, map_vector
from stvtol_mocap_bridge.kernels.quaternion import quaternion_product, rotvec_to_quaternion

#: Variates per capture and run (the draw order of ``emulator_core``).
NORMALS, UNIFORMS = 9, 2


class EmulatorConstants(NamedTuple):
    """The numbers of ``EmulatorConfig`` the capture model uses (SI units)."""

    position_noise_m: float
    attitude_noise_rad: float
    dropout_probability: float
    outlier_probability: float
    outlier_magnitude_m: float


@kernel
def valid_attitudes(quaternions: np.ndarray) -> bool:
    """True when every row of (B, 4) ``quaternions`` is finite and not all zero (what scipy's
    ``Rotation.from_quat`` accepts); the caller refuses the others."""
    for b in range(quaternions.shape[0]):
        nonzero = False
        for i in range(4):
            value = quaternions[b, i]
            if not np.isfinite(value):
                return False
            nonzero = nonzero or value != 0.0
        if not nonzero:
            return False
    return True


@kernel
def _noisy(value: float, sigma: float, normal: float, outlier: bool, magnitude: float,
           direction: float, direction_norm: float) -> float:
    """p + σ·n + o·d/‖d‖ for one axis; the offset is +0.0 on a normal capture."""
    offset = magnitude * (direction / direction_norm) if outlier else 0.0
    return value + sigma * normal + offset


@kernel
def draw_captures(generator: np.random.Generator, normals: np.ndarray,
                  uniforms: np.ndarray) -> None:
    """The variates of consecutive captures of one run, in the emulator's draw order: for each
    capture c, ``NORMALS`` standard normals into ``normals[c]`` then ``UNIFORMS`` uniforms on
    [0, 1) into ``uniforms[c]``, from the run's generator (NumPy's own algorithms, so the
    stream is the one ``Generator.standard_normal``/``random`` give)."""
    for c in range(normals.shape[0]):
        for j in range(NORMALS):
            normals[c, j] = generator.standard_normal()
        for j in range(UNIFORMS):
            uniforms[c, j] = generator.random()


@kernel
def capture_row(c: EmulatorConstants, world_inverse: np.ndarray, backward: np.ndarray,
                position: np.ndarray, quaternion: np.ndarray, normals: np.ndarray,
                uniforms: np.ndarray, scheduled_drop: bool, scheduled_outlier: bool,
                out_position: np.ndarray, out_quaternion: np.ndarray) -> tuple:
    """One run's capture (module docstring): writes the mocap-frame position (3) and
    quaternion (4); returns (delivered, outlier)."""
    delivered = uniforms[0] >= c.dropout_probability and not scheduled_drop
    outlier = uniforms[1] < c.outlier_probability or scheduled_outlier
    d_x, d_y, d_z = normals[6], normals[7], normals[8]
    direction_norm = math.sqrt(d_x * d_x + d_y * d_y + d_z * d_z)
    magnitude = c.outlier_magnitude_m
    noisy = (_noisy(position[0], c.position_noise_m, normals[0], outlier, magnitude, d_x,
                    direction_norm),
             _noisy(position[1], c.position_noise_m, normals[1], outlier, magnitude, d_y,
                    direction_norm),
             _noisy(position[2], c.position_noise_m, normals[2], outlier, magnitude, d_z,
                    direction_norm))
    noise = rotvec_to_quaternion((c.attitude_noise_rad * normals[3],
                                  c.attitude_noise_rad * normals[4],
                                  c.attitude_noise_rad * normals[5]))
    attitude = quaternion_product((quaternion[0], quaternion[1], quaternion[2], quaternion[3]),
                                  noise)
    p = map_vector(world_inverse, noisy)
    q = map_quaternion(backward, attitude)
    for i in range(3):
        out_position[i] = p[i]
    for i in range(4):
        out_quaternion[i] = q[i]
    return delivered, outlier


@kernel
def capture_rows(c: EmulatorConstants, world_inverse: np.ndarray, backward: np.ndarray,
                 positions: np.ndarray, quaternions: np.ndarray, normals: np.ndarray,
                 uniforms: np.ndarray, scheduled_drop: bool, scheduled_outlier: bool,
                 out_positions: np.ndarray, out_quaternions: np.ndarray,
                 delivered: np.ndarray, outlier: np.ndarray) -> None:
    """:func:`capture_row` for each of B runs: (B, 3), (B, 4), (B, 9), (B, 2) in; (B, 3),
    (B, 4) and the (B,) flags out."""
    for b in range(positions.shape[0]):
        delivered[b], outlier[b] = capture_row(
            c, world_inverse, backward, positions[b], quaternions[b], normals[b], uniforms[b],
            scheduled_drop, scheduled_outlier, out_positions[b], out_quaternions[b])


def warm() -> None:
    """Compile :func:`capture_rows` and :func:`draw_captures` for the types ``MocapEmulator``
    passes."""
    draw_captures(np.random.default_rng(0), np.empty((1, NORMALS)), np.empty((1, UNIFORMS)))
    constants = EmulatorConstants(0.001, 0.002, 0.0, 0.0, 0.3)
    valid_attitudes(np.array([[0.0, 0.0, 0.0, 1.0]]))
    capture_rows(constants, constant_matrix(3), constant_matrix(4), np.zeros((1, 3)),
                 np.array([[0.0, 0.0, 0.0, 1.0]]), np.ones((1, NORMALS)),
                 np.ones((1, UNIFORMS)), False, False, np.empty((1, 3)), np.empty((1, 4)),
                 np.empty(1, dtype=np.bool_), np.empty(1, dtype=np.bool_))
