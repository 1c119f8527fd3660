"""The fair observer-comparison protocol (package README, "Fair comparison protocol").

Fixed before the asserted results were computed; every number here is part of the protocol:

* plant: 3-DOF, vehicle mass ×1.1 against the nominal model, still-air hover trim start,
  hover at the origin, ``DURATION`` s per run, the first ``SKIP`` s discarded;
* disturbance: lumped Dryden (docs/design.md §6) with the package defaults of
  :class:`LumpedDrydenParameters` (σ_q = 1 rad/s², L_q = 10 m, σ_w = 0.5 m/s², L_w = 20 m,
  V = 5 m/s), one seed per run;
* the plant is flown by the PID baseline on the measurement, and every observer runs on the
  *same* measurement sequence (same noise draws) and the same previous commands, so the data are
  identical and no observer changes the trajectory it is scored on;
* gains: one ω_o = ``OMEGA`` rad/s for all; LESO (3ω, 3ω², ω³); SCFO poles at −ω_o with the
  hover Jacobians; LESOF: LESO's β, α = (½, ¼) (docs/design.md §7), δ_f = 10× the mocap noise std
  of the channel = (0.02 rad, 0.01 m), never tuned per run;
* noise: "simulation-grade" sensing, 0.1× the mocap emulator's σ (θ 0.2 mrad, z 0.1 mm,
  velocity 3 mm/s, gyro 0.2 mrad/s) is the asserted condition; mocap-grade (1×) and noise-free
  are reported too;
* scores: RMSE of d̂_q, d̂_w, q̂, ŵ against the plant's ground truth, per seed.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from stvtol_control.controller import ControllerConfig
from stvtol_control.gains import ObserverStabilityError
from stvtol_control.model import ChannelModel
from stvtol_control.observers import ObserverConfig, make_observer
from stvtol_control.simulation import MeasurementNoise, Scenario, estimation_rmse, run
from stvtol_dynamics.parameters import VehicleParameters

OMEGA = 20.0
DURATION = 5.0
SKIP = 1.0
MASS_FACTOR = 1.1
FAL_DELTA = (0.02, 0.01)
MOCAP_NOISE = MeasurementNoise(pitch=0.002, position=0.001, velocity=0.03, gyro=0.002)
ASSERTED_NOISE_SCALE = 0.1
#: LESOF δ_f sweep: multiples of the rule's δ_f (reported, never asserted).
DELTA_FACTORS = (0.1, 0.3, 1.0, 3.0, 10.0, 50.0)
SCORES = ("d_q", "d_w", "q", "w")


def scaled_noise(scale: float) -> MeasurementNoise:
    """The mocap-grade noise times ``scale``."""
    n = MOCAP_NOISE
    return MeasurementNoise(n.pitch * scale, n.position * scale, n.velocity * scale,
                            n.gyro * scale)


def protocol_observers(model: ChannelModel, dt: float, sweep: bool = True,
                       actuator_model: bool = False
                       ) -> tuple[dict[str, tuple[str, ObserverConfig]], dict[str, str]]:
    """The observers of the protocol (+ LESOF δ sweep and SCFO ablations) and the ones refused
    by the stability check (name → reason). ``actuator_model`` switches the (reported, not
    asserted) actuator-aware variant on for all of them alike."""
    base = ObserverConfig(omega=OMEGA, dt=dt, fal_delta=FAL_DELTA, actuator_model=actuator_model)
    observers: dict[str, tuple[str, ObserverConfig]] = {
        "scfo": ("scfo", base), "leso": ("leso", base), "lesof": ("lesof", base)}
    if sweep:
        for factor in DELTA_FACTORS:
            delta = (FAL_DELTA[0] * factor, FAL_DELTA[1] * factor)
            observers[f"lesof δ×{factor:g}"] = ("lesof", replace(base, fal_delta=delta))
        observers["scfo −J"] = ("scfo", replace(base, use_jacobians=False))
        observers["scfo −x̂₄"] = ("scfo", replace(base, use_rate_state=False))
        observers["scfo −J −x̂₄"] = ("scfo", replace(base, use_jacobians=False,
                                                   use_rate_state=False))
    refused: dict[str, str] = {}
    for name, (kind, config) in list(observers.items()):
        try:
            make_observer(kind, model, config)
        except ObserverStabilityError as error:
            refused[name] = str(error).split(";")[0]
            del observers[name]
    return observers, refused


def run_comparison(params: VehicleParameters, seeds: tuple[int, ...], noise_scale: float,
                   sweep: bool = True, actuator_model: bool = False
                   ) -> tuple[dict[str, dict[str, NDArray[np.float64]]], dict[str, str]]:
    """Per observer, per score: RMSE per seed. Also the refused observers."""
    model = ChannelModel(params)
    dt = 0.005
    observers, refused = protocol_observers(model, dt, sweep, actuator_model)
    scenario = Scenario(seeds=tuple(seeds), duration=DURATION, dt=dt,
                        controller=ControllerConfig(law="pid"), observers=observers,
                        driver="", noise=scaled_noise(noise_scale))
    result = run(scenario, params, params.scaled(mass=MASS_FACTOR))
    if result.diverged is not None:
        raise RuntimeError(f"comparison run diverged: {result.diverged}")
    return {name: estimation_rmse(result, name, SKIP) for name in observers}, refused


def format_table(scores: dict[str, dict[str, NDArray[np.float64]]], seeds: tuple[int, ...],
                 refused: dict[str, str] | None = None) -> str:
    """Markdown table: mean ± std over seeds, and per-seed values of d_q."""
    lines = ["| observer | d_q [rad/s²] | d_w [m/s²] | q [rad/s] | w [m/s] | d_q per seed |",
             "|---|---|---|---|---|---|"]
    for name, score in scores.items():
        cells = [f"{np.mean(score[k]):.4f} ± {np.std(score[k]):.4f}" for k in SCORES]
        per_seed = ", ".join(f"{v:.3f}" for v in score["d_q"])
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {per_seed} |")
    for name, reason in (refused or {}).items():
        lines.append(f"| {name} | refused: {reason} | | | | |")
    lines.append(f"(seeds {list(seeds)}; mean ± std over seeds)")
    return "\n".join(lines)
