"""Setpoint generators: hover point, step, sine, and a YAML waypoint list (docs/design.md §8).

Each generator maps sim time t [s] (scalar or array) to a NED position target (x, y, z) [m],
shape t.shape + (3,). The sine is the paper's tracking target (§4.2): p(t) = p₀ + A·sin(2πt/T)
along one axis. Waypoints are ``{t, x, y, z}`` entries with strictly increasing t, linearly
interpolated (``interpolation: linear``) or held (``hold``); before the first time the first
point holds, after the last the last.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

SETPOINT_KINDS = ("hover", "step", "sine", "waypoints")
AXES = {"x": 0, "y": 1, "z": 2}


def _vector3(name: str, value: Any) -> Array:
    v = np.asarray(value, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"setpoint '{name}' must be 3 finite numbers (x, y, z NED m), "
                         f"got {value!r}")
    return v


@dataclass(frozen=True)
class Setpoint:
    """Configured target. ``position`` is the hover point / step start / sine centre."""

    kind: str = "hover"
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    step_to: tuple[float, float, float] = (0.0, 0.0, -1.0)
    step_time: float = 1.0
    sine_axis: str = "z"
    sine_amplitude: float = 0.5
    sine_period: float = 10.0
    waypoint_times: tuple[float, ...] = ()
    waypoint_positions: tuple[tuple[float, float, float], ...] = ()
    interpolation: str = "linear"

    def __post_init__(self) -> None:
        if self.kind not in SETPOINT_KINDS:
            raise ValueError(f"setpoint kind '{self.kind}' is not one of {list(SETPOINT_KINDS)}")
        _vector3("position", self.position)
        _vector3("step_to", self.step_to)
        if self.sine_axis not in AXES:
            raise ValueError(f"sine_axis '{self.sine_axis}' is not one of {list(AXES)}")
        if not self.sine_period > 0.0:
            raise ValueError(f"sine_period {self.sine_period} s must be > 0")
        if not np.isfinite(self.sine_amplitude) or not np.isfinite(self.step_time):
            raise ValueError("sine_amplitude and step_time must be finite")
        if self.interpolation not in ("linear", "hold"):
            raise ValueError(f"interpolation '{self.interpolation}' is not linear or hold")
        if self.kind == "waypoints":
            times = np.asarray(self.waypoint_times, dtype=float)
            if times.size == 0 or times.size != len(self.waypoint_positions):
                raise ValueError(f"waypoints: {times.size} times for "
                                 f"{len(self.waypoint_positions)} positions (need ≥ 1, equal)")
            if not np.all(np.isfinite(times)) or np.any(np.diff(times) <= 0.0):
                raise ValueError(f"waypoint times {times.tolist()} must be finite and strictly "
                                 "increasing")
            for i, p in enumerate(self.waypoint_positions):
                _vector3(f"waypoints[{i}]", p)

    def at(self, time: ArrayLike) -> Array:
        """Target position(s) at sim time t [s]."""
        t = np.asarray(time, dtype=float)
        base = np.broadcast_to(np.asarray(self.position, float), t.shape + (3,)).copy()
        if self.kind == "hover":
            return base
        if self.kind == "step":
            after = (t >= self.step_time)[..., None]
            return np.where(after, np.asarray(self.step_to, float), base)
        if self.kind == "sine":
            base[..., AXES[self.sine_axis]] += self.sine_amplitude * np.sin(
                2.0 * np.pi * t / self.sine_period)
            return base
        times = np.asarray(self.waypoint_times, float)
        points = np.asarray(self.waypoint_positions, float)
        if self.interpolation == "linear":
            return np.stack([np.interp(t, times, points[:, k]) for k in range(3)], axis=-1)
        index = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 1)
        return points[index]


def load_waypoints(path: str | Path) -> tuple[tuple[float, ...], tuple[tuple[float, float,
                                                                            float], ...], str]:
    """Read ``{interpolation: linear|hold, waypoints: [{t, x, y, z}, …]}``; clear errors."""
    path = Path(path)
    try:
        document = yaml.safe_load(path.read_text())
    except OSError as error:
        raise ValueError(f"waypoint file {path}: cannot read: {error}") from error
    except yaml.YAMLError as error:
        raise ValueError(f"waypoint file {path}: not valid YAML: {error}") from error
    if not isinstance(document, dict) or not isinstance(document.get("waypoints"), list):
        raise ValueError(f"waypoint file {path}: expected a mapping with a 'waypoints' list")
    times, points = [], []
    for i, entry in enumerate(document["waypoints"]):
        if not isinstance(entry, dict) or set(entry) != {"t", "x", "y", "z"}:
            raise ValueError(f"waypoint file {path}: entry {i} must have exactly t, x, y, z; "
                             f"got {entry!r}")
        try:
            values = [float(entry[k]) for k in ("t", "x", "y", "z")]
        except (TypeError, ValueError) as error:
            raise ValueError(f"waypoint file {path}: entry {i} is not numeric: {entry!r}") \
                from error
        times.append(values[0])
        points.append(tuple(values[1:]))
    interpolation = document.get("interpolation", "linear")
    return tuple(times), tuple(points), str(interpolation)
