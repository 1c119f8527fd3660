"""FAWG profile programs: time → per-fan target outlet speed (docs/design.md §6 (1), paper §4.3).

A profile is a temporal envelope E(t) [m/s] (piecewise: steps, ramps, sinusoids) times a
spatial sinusoid across the array height, plus optional small turbulence (applied by the
generator, which owns the random streams):

    U_target(t, row j) = max(0, E(t)) · (1 + a·sin(2π c η_j + φ)),   η_j = (j + ½)/R

a ∈ [0, 1] amplitude, c > 0 cycles over the height, φ [rad] phase. With φ = 0 the factor is 1
at mid-height and its row mean is 1 for whole c, so E(t) is the array's mean outlet speed.
Time t [s] is measured from the profile start; outside [0, duration) the envelope is 0.

Envelope segments (a YAML list, applied in order of ``start``; each is active from its start
until the next segment's start):

* ``{type: step, start: t0, speed: U}`` — E = U;
* ``{type: ramp, start: t0, end: t1, from: U0, to: U1}`` — linear from U0 at t0 to U1 at t1,
  then holds U1;
* ``{type: sinusoid, start: t0, mean: Um, amplitude: Ua, period: P, phase: φ}`` —
  E = Um + Ua·sin(2π(t − t0)/P + φ) (clipped at 0).

YAML file layout (keys other than ``envelope`` optional)::

    name: gust_train
    duration: 60.0                # s; default: 10 s after the last segment start
    envelope: [ ...segments... ]
    spatial: {amplitude: 0.2, cycles: 1.0, phase: 0.0}
    turbulence: {intensity: 0.05, time_constant: 0.5}   # std of duty as a fraction; OU τ [s]

Built-in: ``paper`` — 0 → 6 → 0 m/s over 90 s in 13 layered steps of 90/13 s (levels 0, 1,
…, 6, …, 1, 0 m/s; the 6 m/s layer spans 41.5–48.5 s), spatial sinusoid a = 0.25, c = 1,
φ = 0 (the paper says "sinusoidal" and gives no numbers: a and c are assumed), no turbulence;
``calm`` — all fans off.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from stvtol_common.resources import package_file

STEP, RAMP, SINUSOID = "step", "ramp", "sinusoid"
SEGMENT_KEYS = {
    STEP: {"required": ("start", "speed"), "optional": ()},
    RAMP: {"required": ("start", "end", "from", "to"), "optional": ()},
    SINUSOID: {"required": ("start", "mean", "amplitude", "period"), "optional": ("phase",)},
}
#: Envelope duration [s] after the last segment start when ``duration`` is not given.
DEFAULT_TAIL_S = 10.0
PAPER_DURATION_S = 90.0
PAPER_PEAK_SPEED = 6.0
PAPER_LEVELS = (0, 1, 2, 3, 4, 5, 6, 5, 4, 3, 2, 1, 0)


class ProfileError(ValueError):
    """A profile is malformed; the message names the source, the entry and the rule."""


@dataclass(frozen=True)
class Segment:
    """One envelope segment (see the module docstring); values in s and m/s."""

    kind: str
    start: float
    values: Mapping[str, float]

    def evaluate(self, t: NDArray[np.float64]) -> NDArray[np.float64]:
        """E(t) [m/s] of this segment (ignoring when it is active)."""
        v = self.values
        if self.kind == STEP:
            return np.full_like(t, v["speed"])
        if self.kind == RAMP:
            fraction = np.clip((t - self.start) / (v["end"] - self.start), 0.0, 1.0)
            return v["from"] + (v["to"] - v["from"]) * fraction
        phase = v.get("phase", 0.0)
        return v["mean"] + v["amplitude"] * np.sin(
            2.0 * np.pi * (t - self.start) / v["period"] + phase
        )


@dataclass(frozen=True)
class SpatialSinusoid:
    """Height factor 1 + a·sin(2π c η + φ); a ∈ [0, 1], c > 0, φ [rad]."""

    amplitude: float = 0.0
    cycles: float = 1.0
    phase: float = 0.0

    def factor(self, height_fraction: ArrayLike) -> NDArray[np.float64]:
        """Factor at normalised heights η ∈ [0, 1]."""
        eta = np.asarray(height_fraction, dtype=float)
        return 1.0 + self.amplitude * np.sin(2.0 * np.pi * self.cycles * eta + self.phase)


@dataclass(frozen=True)
class Turbulence:
    """Per-fan multiplicative duty noise: std ``intensity`` (fraction), OU time constant [s]."""

    intensity: float = 0.0
    time_constant: float = 0.5


@dataclass(frozen=True)
class Profile:
    """A validated profile program."""

    name: str
    segments: tuple[Segment, ...]
    duration: float
    spatial: SpatialSinusoid = field(default_factory=SpatialSinusoid)
    turbulence: Turbulence = field(default_factory=Turbulence)

    def envelope(self, t: ArrayLike) -> NDArray[np.float64]:
        """E(t) [m/s] ≥ 0 at profile times t [s] (0 before the first segment and after
        ``duration``)."""
        times = np.asarray(t, dtype=float)
        result = np.zeros_like(times)
        starts = [segment.start for segment in self.segments]
        for index, segment in enumerate(self.segments):
            end = starts[index + 1] if index + 1 < len(starts) else math.inf
            active = (times >= segment.start) & (times < end)
            result = np.where(active, segment.evaluate(times), result)
        inside = (times >= 0.0) & (times < self.duration)
        return np.where(inside, np.maximum(result, 0.0), 0.0)

    def target_speeds(self, t: float, height_fraction: ArrayLike, cols: int) -> NDArray:
        """Per-fan target outlet speed [m/s], shape (R, C), at profile time t [s]."""
        row_factor = self.spatial.factor(height_fraction)
        envelope = float(self.envelope(np.array([t]))[0])
        return np.repeat((envelope * row_factor)[:, None], int(cols), axis=1)


def paper_profile() -> Profile:
    """The built-in ``paper`` profile (layered 0 → 6 → 0 m/s over 90 s)."""
    layer = PAPER_DURATION_S / len(PAPER_LEVELS)
    segments = tuple(
        Segment(STEP, index * layer, {"speed": float(level)})
        for index, level in enumerate(PAPER_LEVELS)
    )
    return Profile(
        name="paper",
        segments=segments,
        duration=PAPER_DURATION_S,
        spatial=SpatialSinusoid(amplitude=0.25, cycles=1.0, phase=0.0),
    )


def calm_profile() -> Profile:
    """The built-in ``calm`` profile (all fans off)."""
    return Profile(name="calm", segments=(Segment(STEP, 0.0, {"speed": 0.0}),), duration=math.inf)


BUILTIN_PROFILES = {"paper": paper_profile, "calm": calm_profile}


def shipped_profiles() -> dict[str, str]:
    """Name → path of the profile files shipped in ``share/stvtol_wind/profiles``."""
    directory = package_file("stvtol_wind", "profiles", Path(__file__).resolve().parent.parent)
    return {path.stem: str(path) for path in sorted(directory.glob("*.yaml"))}


def load_profile(source: str) -> Profile:
    """A built-in profile by name, a shipped profile file by name (``gusts``,
    ``steady_levels``), or a YAML profile file by path (``ProfileError`` if bad)."""
    if source in BUILTIN_PROFILES:
        return BUILTIN_PROFILES[source]()
    if not os.path.isfile(source):
        shipped = shipped_profiles()
        if source not in shipped:
            raise ProfileError(
                f"profile {source!r} is neither a built-in ({', '.join(BUILTIN_PROFILES)}), "
                f"nor a shipped profile ({', '.join(shipped)}), nor a readable file"
            )
        source = shipped[source]
    try:
        with open(source, encoding="utf-8") as handle:
            document = yaml.safe_load(handle)
    except (OSError, yaml.YAMLError) as error:
        raise ProfileError(f"profile file {source!r}: cannot read YAML: {error}") from error
    return profile_from_mapping(document, origin=source)


def _number(origin: str, where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ProfileError(f"{origin}: {where}: '{key}' = {value!r} must be a number")
    if not math.isfinite(float(value)):
        raise ProfileError(f"{origin}: {where}: '{key}' = {value!r} must be finite")
    return float(value)


def _parse_segment(origin: str, index: int, entry: Any) -> Segment:
    where = f"envelope[{index}]"
    if not isinstance(entry, Mapping):
        raise ProfileError(f"{origin}: {where} must be a mapping, got {entry!r}")
    kind = entry.get("type")
    if kind not in SEGMENT_KEYS:
        raise ProfileError(
            f"{origin}: {where}: 'type' = {kind!r} must be one of {sorted(SEGMENT_KEYS)}"
        )
    spec = SEGMENT_KEYS[kind]
    allowed = {"type", *spec["required"], *spec["optional"]}
    unknown = sorted(set(entry) - allowed)
    if unknown:
        raise ProfileError(f"{origin}: {where}: unknown key(s) {unknown} for a {kind} segment")
    values: dict[str, float] = {}
    for key in spec["required"]:
        if key not in entry:
            raise ProfileError(f"{origin}: {where}: missing '{key}' for a {kind} segment")
        values[key] = _number(origin, where, key, entry[key])
    for key in spec["optional"]:
        if key in entry:
            values[key] = _number(origin, where, key, entry[key])
    start = values.pop("start")
    if start < 0.0:
        raise ProfileError(f"{origin}: {where}: 'start' = {start} must be >= 0")
    for key in ("speed", "from", "to", "mean"):
        if key in values and values[key] < 0.0:
            raise ProfileError(f"{origin}: {where}: '{key}' = {values[key]} m/s must be >= 0")
    if kind == RAMP and not values["end"] > start:
        raise ProfileError(f"{origin}: {where}: 'end' = {values['end']} must be > start {start}")
    if kind == SINUSOID:
        if not values["period"] > 0.0:
            raise ProfileError(f"{origin}: {where}: 'period' = {values['period']} must be > 0")
        if values["amplitude"] < 0.0:
            raise ProfileError(f"{origin}: {where}: 'amplitude' must be >= 0")
    return Segment(kind, start, values)


def _parse_block(
    origin: str, name: str, block: Any, defaults: Mapping[str, float]
) -> dict[str, float]:
    if block is None:
        return dict(defaults)
    if not isinstance(block, Mapping):
        raise ProfileError(f"{origin}: '{name}' must be a mapping, got {block!r}")
    unknown = sorted(set(block) - set(defaults))
    if unknown:
        raise ProfileError(f"{origin}: '{name}': unknown key(s) {unknown}")
    values = dict(defaults)
    for key, value in block.items():
        values[key] = _number(origin, name, key, value)
    return values


def profile_from_mapping(document: Any, origin: str = "<profile>") -> Profile:
    """Validate a parsed YAML document (see the module docstring) into a :class:`Profile`."""
    if not isinstance(document, Mapping):
        raise ProfileError(f"{origin}: the profile must be a YAML mapping, got {document!r}")
    unknown = sorted(set(document) - {"name", "duration", "envelope", "spatial", "turbulence"})
    if unknown:
        raise ProfileError(f"{origin}: unknown top-level key(s) {unknown}")
    entries = document.get("envelope")
    if not isinstance(entries, Sequence) or isinstance(entries, str) or not entries:
        raise ProfileError(f"{origin}: 'envelope' must be a non-empty list of segments")
    segments = tuple(_parse_segment(origin, i, entry) for i, entry in enumerate(entries))
    for index in range(1, len(segments)):
        if not segments[index].start > segments[index - 1].start:
            raise ProfileError(
                f"{origin}: envelope[{index}]: 'start' = {segments[index].start} must be later "
                f"than the previous segment's start {segments[index - 1].start}"
            )
    if "duration" in document:
        duration = _number(origin, "profile", "duration", document["duration"])
        if not duration > 0.0:
            raise ProfileError(f"{origin}: 'duration' = {duration} must be > 0")
    else:
        duration = segments[-1].start + DEFAULT_TAIL_S
    spatial = _parse_block(
        origin, "spatial", document.get("spatial"), {"amplitude": 0.0, "cycles": 1.0, "phase": 0.0}
    )
    if not 0.0 <= spatial["amplitude"] <= 1.0:
        raise ProfileError(f"{origin}: 'spatial.amplitude' = {spatial['amplitude']} not in [0, 1]")
    if not spatial["cycles"] > 0.0:
        raise ProfileError(f"{origin}: 'spatial.cycles' = {spatial['cycles']} must be > 0")
    turbulence = _parse_block(
        origin, "turbulence", document.get("turbulence"), {"intensity": 0.0, "time_constant": 0.5}
    )
    if turbulence["intensity"] < 0.0:
        raise ProfileError(f"{origin}: 'turbulence.intensity' must be >= 0")
    if not turbulence["time_constant"] > 0.0:
        raise ProfileError(f"{origin}: 'turbulence.time_constant' must be > 0")
    name = document.get("name", os.path.splitext(os.path.basename(origin))[0])
    return Profile(
        name=str(name),
        segments=segments,
        duration=duration,
        spatial=SpatialSinusoid(**spatial),
        turbulence=Turbulence(**turbulence),
    )
