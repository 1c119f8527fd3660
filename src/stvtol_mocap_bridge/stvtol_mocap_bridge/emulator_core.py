"""Mocap emulator: what a motion-capture system would report of the true pose (batch-ready).

Timing, in control ticks of the lockstep clock (docs/design.md §4): the system *captures* at the
ticks k with k mod ``rate_divisor`` = 0 (rate = control rate / divisor) and *delivers* each
capture ``latency_ticks`` later — at tick k the sample of tick k − n is released, stamped with
its capture time t_{k−n} (every stamp is the sample time, docs/design.md §3).

Measurement model per capture, per batch row b, in NED/FRD then converted to the mocap
convention (``mocap_frames.ned_to_mocap``):

    p_meas = p_true + σ_p·n_p + o·u_o                n_p ~ N(0, I₃), o = outlier magnitude
    q_meas = q_true ⊗ Exp(σ_θ·n_θ)                   n_θ ~ N(0, I₃), body-side attitude noise

where o·u_o (u_o a random unit vector) is applied only on outlier captures — a marker swap or a
ghost body, a jump no vehicle can make. Outliers happen with probability ``outlier_probability``
per capture and at the first capture at or after each ``outlier_times_s`` entry. Captures are
dropped (never delivered) with probability ``dropout_probability`` and inside every scheduled
window ``[start, end)`` of ``dropout_windows_s``.

Randomness: one ``numpy.random.Generator`` per batch row, seeded from that row's seed; every
capture consumes the same fixed number of variates from each row's generator (9 normals,
2 uniforms) whatever happens, so row i of a batch is exactly the run of seed i alone.

The arithmetic of a capture is one compiled kernel (``kernels.emulator.capture_rows``, with
Exp as scipy's ``Rotation.from_rotvec`` and the frame map of ``kernels.frames``), called for a
batch and for a single run (B = 1) alike; the draws, the schedules and the release queue are
Python bookkeeping here.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_common.compiled import Specialised
from stvtol_mocap_bridge.arrays import kernel_array
from stvtol_mocap_bridge.kernels.emulator import (
    NORMALS,
    UNIFORMS,
    EmulatorConstants,
    capture_rows,
    draw_captures,
    valid_attitudes,
)
from stvtol_mocap_bridge.mocap_frames import MocapFrame, frame_maps

NANOSECONDS_PER_SECOND = 1_000_000_000


@dataclass(frozen=True)
class EmulatorConfig:
    """Settings of :class:`MocapEmulator` (units in the names; README has the table)."""

    frame: MocapFrame = MocapFrame.ENU
    rate_divisor: int = 1
    latency_ticks: int = 0
    position_noise_m: float = 0.001
    attitude_noise_rad: float = 0.002
    dropout_probability: float = 0.0
    dropout_windows_s: tuple[tuple[float, float], ...] = ()
    outlier_probability: float = 0.0
    outlier_times_s: tuple[float, ...] = ()
    outlier_magnitude_m: float = 0.3

    def __post_init__(self) -> None:
        object.__setattr__(self, "frame", MocapFrame(self.frame))
        object.__setattr__(
            self, "dropout_windows_s",
            tuple((float(a), float(b)) for a, b in self.dropout_windows_s))
        object.__setattr__(self, "outlier_times_s", tuple(sorted(map(float,
                                                                     self.outlier_times_s))))
        if self.rate_divisor < 1:
            raise ValueError(f"emulator setting 'rate_divisor' = {self.rate_divisor} must be >= 1")
        if self.latency_ticks < 0:
            raise ValueError(
                f"emulator setting 'latency_ticks' = {self.latency_ticks} must be >= 0")
        for name in ("position_noise_m", "attitude_noise_rad", "outlier_magnitude_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"emulator setting '{name}' = {value} must be finite and >= 0")
        for name in ("dropout_probability", "outlier_probability"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"emulator setting '{name}' = {value} must be in [0, 1]")
        for start, end in self.dropout_windows_s:
            if not (np.isfinite(start) and np.isfinite(end) and end >= start):
                raise ValueError(
                    f"emulator setting 'dropout_windows_s' has window [{start}, {end}): "
                    "need finite start <= end")

    def constants(self) -> EmulatorConstants:
        """The numbers the capture kernel uses."""
        return EmulatorConstants(
            float(self.position_noise_m), float(self.attitude_noise_rad),
            float(self.dropout_probability), float(self.outlier_probability),
            float(self.outlier_magnitude_m))


def dropout_windows_from_flat(values: Sequence[float]) -> tuple[tuple[float, float], ...]:
    """[s0, e0, s1, e1, …] → ((s0, e0), …); zero-length windows (s = e) are dropped.

    Raises ``ValueError`` for an odd count. (ROS parameters cannot hold nested lists.)
    """
    flat = [float(v) for v in values]
    if len(flat) % 2:
        raise ValueError(
            f"dropout_windows_s needs pairs [start, end, …], got {len(flat)} values: {flat}")
    return tuple((flat[i], flat[i + 1]) for i in range(0, len(flat), 2)
                 if flat[i + 1] != flat[i])


@dataclass(frozen=True)
class MocapSample:
    """One delivered capture for every batch row (positions/quaternions in the mocap frame)."""

    capture_tick: int
    stamp_ns: int
    position: NDArray[np.float64]  # (B, 3) [m]
    quaternion_xyzw: NDArray[np.float64]  # (B, 4), rigid body → mocap world
    delivered: NDArray[np.bool_]  # (B,) False where the capture was dropped
    outlier: NDArray[np.bool_]  # (B,) True where an outlier was injected


class MocapEmulator:
    """Delay line + noise/dropout/outlier model over a batch of runs (module docstring)."""

    def __init__(self, config: EmulatorConfig, seeds: int | Sequence[int]) -> None:
        self.config = config
        seed_list = [int(seeds)] if np.isscalar(seeds) else [int(s) for s in seeds]
        if not seed_list:
            raise ValueError("MocapEmulator needs at least one seed")
        self.generators = [np.random.default_rng(seed) for seed in seed_list]
        self._constants = config.constants()
        maps = frame_maps(config.frame)
        self._world_inverse, self._backward = maps.world_inverse, maps.backward
        self._pending: deque[MocapSample] = deque()
        self._next_outlier = 0
        self.captures = 0
        # One run (B = 1): the true pose's own kernel rows, and the kernels through the
        # specialisations of their arguments (the others are made the same way on every
        # capture), found on the first capture.
        self._rows = (np.empty((1, 3)), np.empty((1, 4)))
        self._one_run_kernels = (Specialised(valid_attitudes), Specialised(capture_rows))

    @property
    def batch_size(self) -> int:
        """Number of runs B."""
        return len(self.generators)

    def step(
        self, tick: int, stamp_ns: int, position_ned: ArrayLike, quaternion_frd_ned: ArrayLike
    ) -> list[MocapSample]:
        """Feed the true pose of tick ``tick`` (shapes (B, 3)/(B, 4) or (3,)/(4,)).

        Returns the samples released at this tick (captured ``latency_ticks`` earlier), oldest
        first; usually zero or one.
        """
        config = self.config
        if tick % config.rate_divisor == 0:
            self._pending.append(self._capture(tick, stamp_ns, position_ned, quaternion_frd_ned))
        released = []
        while self._pending and self._pending[0].capture_tick + config.latency_ticks <= tick:
            released.append(self._pending.popleft())
        return released

    def plan_capture(self, stamp_ns: int) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                   bool, bool]:
        """:meth:`plan_captures` of one capture: (B, 9) normals, (B, 2) uniforms, dropout
        window, outlier due. The variates come from NumPy's own calls here (the same stream
        as the compiled draw, tested; a call of that kernel costs ≈ 20 µs in argument
        conversion, more than the two NumPy calls of one capture)."""
        normals = np.empty((self.batch_size, NORMALS))
        uniforms = np.empty((self.batch_size, UNIFORMS))
        for row, generator in enumerate(self.generators):
            generator.standard_normal(out=normals[row])
            generator.random(out=uniforms[row])
        self.captures += 1
        drop, outlier = self._scheduled(stamp_ns)
        return normals, uniforms, drop, outlier

    def plan_captures(self, stamps_ns: Sequence[int]) -> tuple[
            NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        """What consecutive captures stamped ``stamps_ns`` draw and are scheduled for, in the
        order every capture takes them: each row's 9 normals then 2 uniforms per capture
        (:func:`~stvtol_mocap_bridge.kernels.emulator.draw_captures`), (C, B, 9) and
        (C, B, 2); whether a dropout window covers each and whether an outlier is due, (C,).
        The capture path and the batch engine (which plans a chunk of ticks ahead) both take
        their variates from here."""
        count = len(stamps_ns)
        normals = np.empty((self.batch_size, count, NORMALS))
        uniforms = np.empty((self.batch_size, count, UNIFORMS))
        for row, generator in enumerate(self.generators):
            draw_captures(generator, normals[row], uniforms[row])
        self.captures += count
        drop, outlier = self._schedule(stamps_ns)
        return (np.ascontiguousarray(normals.transpose(1, 0, 2)),
                np.ascontiguousarray(uniforms.transpose(1, 0, 2)), drop, outlier)

    def _schedule(self, stamps_ns: Sequence[int]) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
        """(C,) whether a dropout window covers each capture and whether an outlier is due
        (the first capture at or after each ``outlier_times_s`` entry)."""
        drop = np.zeros(len(stamps_ns), dtype=np.bool_)
        outlier = np.zeros(len(stamps_ns), dtype=np.bool_)
        for c, stamp_ns in enumerate(stamps_ns):
            drop[c], outlier[c] = self._scheduled(stamp_ns)
        return drop, outlier

    def _scheduled(self, stamp_ns: int) -> tuple[bool, bool]:
        """:meth:`_schedule` of the next capture, stamped ``stamp_ns``."""
        config = self.config
        time_s = stamp_ns / NANOSECONDS_PER_SECOND
        drop = any(start <= time_s < end for start, end in config.dropout_windows_s)
        outlier = False
        times = config.outlier_times_s
        while self._next_outlier < len(times) and times[self._next_outlier] <= time_s:
            outlier = True
            self._next_outlier += 1
        return drop, outlier

    def _capture(
        self, tick: int, stamp_ns: int, position_ned: ArrayLike, quaternion_frd_ned: ArrayLike
    ) -> MocapSample:
        batch = self.batch_size
        if batch == 1:
            position, quaternion = self._rows
            position[...] = np.asarray(position_ned, dtype=np.float64)
            quaternion[...] = np.asarray(quaternion_frd_ned, dtype=np.float64)
            check, capture = self._one_run_kernels
        else:
            position = kernel_array(position_ned, (batch, 3))
            quaternion = kernel_array(quaternion_frd_ned, (batch, 4))
            check, capture = valid_attitudes, capture_rows
        # scipy's Rotation.from_quat, which the model composed with, refuses a zero, NaN or Inf
        # quaternion: so does this (every component finite, not all zero, in every row).
        if not check(quaternion):
            raise ValueError("Found zero, NaN or Inf norm quaternions in the true attitude")
        normals, uniforms, scheduled_drop, scheduled_outlier = self.plan_capture(stamp_ns)
        out_position = np.empty((batch, 3))
        out_quaternion = np.empty((batch, 4))
        delivered = np.empty(batch, dtype=np.bool_)
        outlier = np.empty(batch, dtype=np.bool_)
        capture(self._constants, self._world_inverse, self._backward, position, quaternion,
                normals, uniforms, scheduled_drop, scheduled_outlier, out_position,
                out_quaternion, delivered, outlier)
        return MocapSample(
            capture_tick=int(tick), stamp_ns=int(stamp_ns), position=out_position,
            quaternion_xyzw=out_quaternion, delivered=delivered, outlier=outlier,
        )
