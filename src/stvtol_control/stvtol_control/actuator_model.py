"""Nominal actuator model used by the controller (docs/design.md §5 actuators, §8 ESMC).

The plant's servos and motors lag their commands: servo first-order lag τ_s with rate limit
ω_max, motor thrust first-order lag τ_m. The controller runs the same nominal model on its own
commands to know where the actuators are, u_a = (δ_a, σ_a), so that the ESMC's Newton step is
taken about u_a rather than about the last command (an incremental law linearised about the
last command double-counts the lag and oscillates at high tilt in wind). Per period Δt with the
command held:  x ← c + (x − c)·e^(−Δt/τ), the servo change clipped to ±ω_max·Δt.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from stvtol_control.kernels.actuators import ActuatorConstants, actuator_rows
from stvtol_control.rows import as_rows

Array = NDArray[np.float64]


class ActuatorModel:
    """Batch (δ, σ_T) actuator state; τ = 0 means an ideal actuator (u_a = command). One step
    is :func:`stvtol_control.kernels.actuators.actuator_rows`."""

    def __init__(self, servo_time_constant: float, motor_time_constant: float,
                 servo_max_rate: float, dt: float, initial: ArrayLike) -> None:
        for name, value in (("servo_time_constant", servo_time_constant),
                            ("motor_time_constant", motor_time_constant)):
            if not value >= 0.0:
                raise ValueError(f"{name} {value} s must be ≥ 0")
        if not servo_max_rate > 0.0:
            raise ValueError(f"servo_max_rate {servo_max_rate} rad/s must be > 0")
        taus = np.array([servo_time_constant, motor_time_constant])
        self.decay = np.where(taus > 0.0, np.exp(-dt / np.where(taus > 0, taus, 1.0)), 0.0)
        self.max_step = servo_max_rate * dt
        self.constants = ActuatorConstants(float(self.decay[0]), float(self.decay[1]),
                                           float(self.max_step))
        self.state = initial

    @property
    def state(self) -> Array:
        """(δ_a [rad], σ_a), shape batch + (2,) (C-contiguous float64, updated in place)."""
        return self._state

    @state.setter
    def state(self, value: ArrayLike) -> None:
        self._state = np.array(value, dtype=np.float64, order="C", copy=True)

    def reset(self, value: ArrayLike) -> None:
        """Actuators at rest at ``value``."""
        self.state = value

    def step(self, command: ArrayLike) -> Array:
        """Advance one period with ``command`` held; returns the new (δ_a, σ_a)."""
        shape = self._state.shape[:-1]
        actuator_rows(self.constants, as_rows(command, shape, 2), self._state.reshape(-1, 2))
        return self._state.copy()
