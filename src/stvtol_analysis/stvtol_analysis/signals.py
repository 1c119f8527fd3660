"""Turn a run's streams into aligned signals on the ground-truth timeline (docs/design.md §3).

States (longitudinal): X = x_NED [m], u = ẋ [m/s], θ = pitch [rad] (0 = nose horizontal,
hover π/2), q = pitch rate [rad/s], Z = z_NED [m], w = ż [m/s].

* truth: ``/stvtol/ground_truth/odom`` — position NED, θ from the body FRD→NED quaternion
  (``stvtol_common.frames.quaternion_to_pitch``), (u, ·, w) = R(quat)·v_body, q = ω_body,y.
* estimate: ``/stvtol/observer/state`` — x̂, ẑ from position, θ̂ from the quaternion, û, ŵ from
  twist.linear.x/z (inertial NED), q̂ = twist.angular.y.
* reference: ``/stvtol/controller/reference`` (same field layout) when recorded; otherwise the
  setpoint position for X and Z with u_r = w_r = q_r = 0 and θ_r = π/2 (hover attitude, marked
  "assumed" in the report).
* disturbance (truth and estimate, AccelStamped): d_u = linear.x [m/s²], d_q = angular.y
  [rad/s²], d_w = linear.z [m/s²].

Lateral (6-DOF, issue 8): φ, ψ [rad] are the body-x and body-z components of the rotation
vector of R_y(θ)ᵀR (R the body FRD→NED attitude, θ its nose pitch) — the controller's roll/yaw
split (stvtol_control.lateral): at hover φ turns the belly (heading), ψ tilts the nose sideways;
Y = y_NED [m]. References: the controller reference's attitude and position.y when recorded
(φ_r = 0, ψ_r from the lateral position loop, Y_r = y_d), else φ_r = ψ_r = 0 and Y_r = the
setpoint's y. A 3-DOF run has φ = ψ = Y = 0 throughout.

Tick streams are joined by stamp with a hold of at most one ground-truth period (exact in
lockstep); the setpoint is held indefinitely.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from stvtol_analysis.align import hold_align
from stvtol_analysis.bag_reader import (
    GROUND_TRUTH,
    OBSERVER_DISTURBANCE,
    OBSERVER_STATE,
    REFERENCE,
    SETPOINT,
    TRUE_DISTURBANCE,
    RunStreams,
    Series,
)
from stvtol_analysis.errors import AnalysisInputError
from stvtol_common.frames import HOVER_PITCH, quaternion_to_pitch

STATES = ("X", "u", "theta", "q", "Z", "w")
LATERAL = ("phi", "psi", "Y")
DISTURBANCES = ("d_u", "d_q", "d_w")
Array = NDArray[np.float64]


@dataclass
class RunSignals:
    """Aligned signals of one run; every array has the ground-truth length N."""

    path: Path
    label: str
    seed: Any
    run_info: dict[str, Any]
    stamps_ns: NDArray[np.int64]
    t: Array
    truth: dict[str, Array]
    reference: dict[str, Array]
    reference_source: dict[str, str]
    estimate: dict[str, Array] = field(default_factory=dict)
    true_disturbance: dict[str, Array] = field(default_factory=dict)
    estimated_disturbance: dict[str, Array] = field(default_factory=dict)
    position: Array | None = None
    target: Array | None = None
    #: φ, ψ [rad], Y [m] of the truth and of the reference (see the module docstring).
    lateral_truth: dict[str, Array] = field(default_factory=dict)
    lateral_reference: dict[str, Array] = field(default_factory=dict)
    lateral_reference_source: str = "none"
    #: How the run ended (``RunStreams.outcome``: completed, diverged, hit the wind wall;
    #: None when the bag does not say) and the plant's reason.
    outcome: str | None = None
    outcome_reason: str = ""
    #: Data problems found while aligning (non-finite samples, repeated stamps); the samples
    #: concerned are left out of the metrics and the report lists these lines.
    warnings: list[str] = field(default_factory=list)


def _pitch(path: Path, topic: str, quaternions: Array) -> Array:
    finite = np.all(np.isfinite(quaternions), axis=1)
    norms = np.linalg.norm(quaternions, axis=1)
    if np.any(finite & (norms < 1e-9)):
        raise AnalysisInputError(path, f"{topic}: zero-norm orientation quaternion")
    pitch = np.full(quaternions.shape[0], np.nan)
    if np.any(finite):
        pitch[finite] = quaternion_to_pitch(quaternions[finite])
    return pitch


def roll_yaw(quaternions: Array) -> Array:
    """(φ, ψ) [rad], shape (N, 2), of body FRD→NED quaternions (x, y, z, w) (N, 4): body-x and
    body-z parts of the rotation vector of R_y(θ)ᵀR; NaN rows stay NaN."""
    out = np.full((quaternions.shape[0], 2), np.nan)
    finite = np.all(np.isfinite(quaternions), axis=1)
    if np.any(finite):
        q = quaternions[finite]
        half = 0.5 * quaternion_to_pitch(q)
        zeros = np.zeros_like(half)
        pitch_only = Rotation.from_quat(np.stack([zeros, np.sin(half), zeros, np.cos(half)], -1))
        residual = (pitch_only.inv() * Rotation.from_quat(q)).as_rotvec()
        out[finite] = residual[:, [0, 2]]
    return out


def _lateral(series: Series) -> dict[str, Array]:
    angles = roll_yaw(series.fields["orientation"])
    return {"phi": angles[:, 0], "psi": angles[:, 1], "Y": series.fields["position"][:, 1]}


def _odometry_states(path: Path, topic: str, series: Series, body_velocity: bool) -> dict:
    f = series.fields
    theta = _pitch(path, topic, f["orientation"])
    velocity = f["linear"]
    if body_velocity:
        finite = np.all(np.isfinite(f["orientation"]), axis=1) & np.all(np.isfinite(velocity), 1)
        ned = np.full_like(velocity, np.nan)
        if np.any(finite):
            ned[finite] = Rotation.from_quat(f["orientation"][finite]).apply(velocity[finite])
        velocity = ned
    return {
        "X": f["position"][:, 0],
        "u": velocity[:, 0],
        "theta": theta,
        "q": f["angular"][:, 1],
        "Z": f["position"][:, 2],
        "w": velocity[:, 2],
    }


def _disturbance(series: Series) -> dict[str, Array]:
    return {
        "d_u": series.fields["linear"][:, 0],
        "d_q": series.fields["angular"][:, 1],
        "d_w": series.fields["linear"][:, 2],
    }


def _data_warnings(streams: RunStreams) -> list[str]:
    warnings = []
    for topic, series in sorted(streams.series.items()):
        bad = np.zeros(len(series), dtype=bool)
        for values in series.fields.values():
            bad |= ~np.all(np.isfinite(values.reshape(len(series), -1)), axis=1)
        if np.any(bad):
            warnings.append(f"{topic}: {int(bad.sum())} of {len(series)} messages hold NaN/Inf "
                            "(left out of the metrics)")
        repeated = int(np.sum(np.diff(series.stamps) == 0))
        if repeated and topic != SETPOINT:
            warnings.append(f"{topic}: {repeated} repeated header stamps (a tick recorded twice?)")
    return warnings


def default_label(streams: RunStreams) -> str:
    """Run label: run info ``label``, else ``scenario`` (+ observer/controller), else dir name."""
    info = streams.run_info
    if isinstance(info.get("label"), str) and info["label"]:
        return info["label"]
    parts = [str(info["scenario"])] if info.get("scenario") else []
    params = info.get("parameters") if isinstance(info.get("parameters"), dict) else {}
    for key in ("controller", "observer"):
        value = params.get(key) or info.get(key)
        if isinstance(value, dict):
            value = value.get("type") or value.get("kind")
        if isinstance(value, str) and value:
            parts.append(value)
    return "/".join(parts) if parts else streams.path.name


def build_signals(
    streams: RunStreams, label: str | None = None, max_age_ns: int | None = None
) -> RunSignals:
    """Align every stream of ``streams`` onto the ground-truth stamps."""
    path = streams.path
    truth_series = streams.series[GROUND_TRUTH]
    stamps = truth_series.stamps
    if max_age_ns is None:
        max_age_ns = int(np.median(np.diff(stamps))) if len(stamps) > 1 else 0
    t = (stamps - stamps[0]) / 1e9
    truth = _odometry_states(path, GROUND_TRUTH, truth_series, body_velocity=True)

    def aligned(series: Series, values: dict[str, Array], hold: int | None) -> dict[str, Array]:
        return {k: hold_align(stamps, series.stamps, v, hold) for k, v in values.items()}

    reference: dict[str, Array]
    source: dict[str, str]
    position = truth_series.fields["position"]
    target = None
    if streams.has(SETPOINT):
        setpoint = streams.series[SETPOINT]
        target = hold_align(stamps, setpoint.stamps, setpoint.fields["position"], None)
    if streams.has(REFERENCE):
        series = streams.series[REFERENCE]
        reference = aligned(series, _odometry_states(path, REFERENCE, series, False), max_age_ns)
        source = dict.fromkeys(STATES, "controller reference")
    elif target is not None:
        zeros = np.where(np.isfinite(target[:, 0]), 0.0, np.nan)
        reference = {"X": target[:, 0], "u": zeros, "theta": zeros + HOVER_PITCH, "q": zeros,
                     "Z": target[:, 2], "w": zeros}
        source = {"X": "setpoint", "Z": "setpoint", "u": "0 (hover, assumed)",
                  "w": "0 (hover, assumed)", "q": "0 (hover, assumed)",
                  "theta": "π/2 (hover, assumed)"}
    else:
        reference = {k: np.full(len(stamps), np.nan) for k in STATES}
        source = dict.fromkeys(STATES, "none recorded")
    signals = RunSignals(
        path=path,
        label=label or default_label(streams),
        seed=streams.run_info.get("seed"),
        run_info=streams.run_info,
        stamps_ns=stamps,
        t=t,
        truth=truth,
        reference=reference,
        reference_source=source,
        position=position,
        target=target,
        outcome=streams.outcome,
        outcome_reason=streams.outcome_reason,
    )
    signals.warnings.extend(_data_warnings(streams))
    signals.lateral_truth = _lateral(truth_series)
    if streams.has(REFERENCE):
        series = streams.series[REFERENCE]
        signals.lateral_reference = aligned(series, _lateral(series), max_age_ns)
        signals.lateral_reference_source = "controller reference"
    elif target is not None:
        zeros = np.where(np.isfinite(target[:, 1]), 0.0, np.nan)
        signals.lateral_reference = {"phi": zeros, "psi": zeros, "Y": target[:, 1]}
        signals.lateral_reference_source = "0 (hold) / setpoint y"
    else:
        signals.lateral_reference = {k: np.zeros(len(stamps)) for k in LATERAL}
        signals.lateral_reference_source = "0 (hold)"
    if streams.has(OBSERVER_STATE):
        series = streams.series[OBSERVER_STATE]
        signals.estimate = aligned(
            series, _odometry_states(path, OBSERVER_STATE, series, False), max_age_ns)
    if streams.has(TRUE_DISTURBANCE):
        signals.true_disturbance = aligned(
            streams.series[TRUE_DISTURBANCE], _disturbance(streams.series[TRUE_DISTURBANCE]),
            max_age_ns)
    if streams.has(OBSERVER_DISTURBANCE):
        signals.estimated_disturbance = aligned(
            streams.series[OBSERVER_DISTURBANCE],
            _disturbance(streams.series[OBSERVER_DISTURBANCE]), max_age_ns)
    return signals
