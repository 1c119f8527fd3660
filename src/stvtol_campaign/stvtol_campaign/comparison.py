"""The fair observer-comparison protocol (README, "Fair observer comparison"), on the engine.

Every number here is part of the protocol:

* graph: ``paper_observers`` (3-DOF, mocap emulator → bridge → observer, lumped Dryden) flown by
  the PID baseline, hovering at the origin from the still-air hover trim, ``DURATION`` s per
  run, the first ``SKIP`` s discarded. The plant flies the nominal vehicle: its published
  disturbance truth is defined against its own vehicle (docs/design.md §5), so under a model
  mismatch every observer would be scored against a truth without the mismatch term;
* disturbance: lumped Dryden (docs/design.md §6) σ_q = 1 rad/s², L_q = 10 m, σ_w = 0.5 m/s²,
  L_w = 20 m (:data:`LUMPED`), one seed per run;
* same data: each observer configuration is a batch run of the engine on the same seeds. With
  the PID the observer feeds nothing back, and every random draw (IMU, mocap captures, lumped
  Dryden) depends only on the seed, so every configuration flies the same trajectory on the
  same measurements; :func:`run_comparison` checks that bit for bit and refuses otherwise;
* gains: one ω_o = ``OMEGA`` rad/s for all; LESO (3ω, 3ω², ω³); SCFO poles at −ω_o with the
  hover Jacobians; LESOF: LESO's β, α = (½, ¼) (docs/design.md §7), δ_f = 10× the mocap noise std
  of the channel = (0.02 rad, 0.01 m), never tuned per run;
* noise: the graph's sensing — the mocap emulator's σ (position 1 mm, attitude 2 mrad) through
  the bridge's filters, and the IMU's gyro noise and bias — times a scale: 0.1× (simulation
  grade) is the asserted condition, 1× and 0× are reported;
* scores: RMSE of d̂_q, d̂_w, q̂, ŵ, θ̂, ẑ against the plant's ground truth, per seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from stvtol_campaign.loop import DISTURBANCES, STATES, BatchTraces, run_batch
from stvtol_campaign.nodeconfig import LoopSetup
from stvtol_campaign.planning import setup_for
from stvtol_control.gains import ObserverStabilityError
from stvtol_control.model import ChannelModel
from stvtol_control.observers import ObserverConfig, make_observer
from stvtol_control.setpoints import Setpoint

Array = NDArray[np.float64]

SCENARIO = "paper_observers"
OMEGA = 20.0  # [rad/s]
DURATION = 5.0  # [s]
SKIP = 1.0  # [s]
FAL_DELTA = (0.02, 0.01)  # [rad], [m]
#: The lumped Dryden of the protocol (the dryden node's lumped-mode parameters).
LUMPED = {"sigma_q": 1.0, "length_q": 10.0, "sigma_w": 0.5, "length_w": 20.0}
ASSERTED_NOISE_SCALE = 0.1
#: LESOF δ_f sweep: multiples of the rule's δ_f (reported, never asserted).
DELTA_FACTORS = (0.1, 0.3, 1.0, 3.0, 10.0, 50.0)
SCORES = ("d_q", "d_w", "q", "w")


def protocol_setup(kind: str, config: ObserverConfig | None, noise_scale: float,
                   law: str = "pid", duration_s: float = DURATION,
                   setpoint: Setpoint | None = None) -> LoopSetup:
    """The engine setup of one protocol run: observer ``kind`` with ``config`` (None: the
    node's defaults), the graph's sensing noise times ``noise_scale``, ``law`` ``pid`` (the
    protocol) or ``ssmc`` (the observer driving the ESMC), hovering at the origin unless
    ``setpoint`` is given."""
    setup = setup_for(SCENARIO, law, kind, dict(LUMPED), duration_s)
    emulator = replace(setup.emulator,
                       position_noise_m=setup.emulator.position_noise_m * noise_scale,
                       attitude_noise_rad=setup.emulator.attitude_noise_rad * noise_scale)
    imu = replace(setup.imu, gyro_noise=setup.imu.gyro_noise * noise_scale,
                  gyro_bias=setup.imu.gyro_bias * noise_scale)
    observer = setup.observer if config is None else replace(config, dt=setup.observer.dt)
    return replace(on_the_measurement(setup), emulator=emulator, imu=imu, observer=observer,
                   observer_kind=kind, setpoint=setpoint or Setpoint(), initial_attitude="trim")


def on_the_measurement(setup: LoopSetup) -> LoopSetup:
    """``setup`` with a PID that feeds back the measurement only (the bridge's odometry and
    the gyro), never an estimate, so the observer changes nothing the plant sees."""
    return replace(setup, controller=replace(setup.controller, pid_vertical_rate="odometry"))


def protocol_observers(sweep: bool = True, actuator_model: bool = False
                       ) -> tuple[dict[str, tuple[str, ObserverConfig]], dict[str, str]]:
    """The observers of the protocol (+ LESOF δ sweep and SCFO ablations) and the ones refused
    by the stability check (name → reason). ``actuator_model`` switches the (reported, not
    asserted) actuator-aware variant on for all of them alike."""
    setup = protocol_setup("scfo", None, 1.0)
    model = ChannelModel(setup.model_params)
    base = replace(setup.observer, omega=OMEGA, fal_delta=FAL_DELTA, use_jacobians=True,
                   use_rate_state=True, actuator_model=actuator_model)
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
            make_observer(kind, model, config).check(config.dt)
        except ObserverStabilityError as error:
            refused[name] = str(error).split(";")[0]
            del observers[name]
    return observers, refused


def estimation_rmse(traces: BatchTraces, skip: float = SKIP) -> dict[str, Array]:
    """Per-row RMSE [SI] of d̂_q, d̂_w, q̂, ŵ, θ̂, ẑ against the truth after ``skip`` s."""
    keep = traces.time >= skip - 1e-12

    def rmse(estimate: Array, truth: Array) -> Array:
        return np.sqrt(np.mean((estimate[keep] - truth[keep]) ** 2, axis=0))

    x, truth = traces.estimate, traces.truth
    d, true_d = traces.estimated_disturbance, traces.true_disturbance
    scores = {f"d_{c}": rmse(d[..., DISTURBANCES.index(f"d_{c}")],
                             true_d[..., DISTURBANCES.index(f"d_{c}")]) for c in ("q", "w")}
    for name, channel in (("q", "q"), ("w", "w"), ("theta", "theta"), ("z", "Z")):
        i = STATES.index(channel)
        scores[name] = rmse(x[..., i], truth[..., i])
    return scores


def comparison_traces(seeds: Sequence[int], noise_scale: float, sweep: bool = True,
                      actuator_model: bool = False
                      ) -> tuple[dict[str, BatchTraces], dict[str, str]]:
    """Each protocol observer's batch run on ``seeds`` (name → traces), and the refused ones.
    Raises ``RuntimeError`` if a run stopped early or two configurations did not fly the same
    trajectory (then they were not scored on the same data)."""
    observers, refused = protocol_observers(sweep, actuator_model)
    runs: dict[str, BatchTraces] = {}
    for name, (kind, config) in observers.items():
        traces = run_batch(protocol_setup(kind, config, noise_scale), seeds)
        stopped = [r for r in traces.reason if r is not None]
        if stopped:
            raise RuntimeError(f"comparison run {name} stopped early: {stopped[0]}")
        first = next(iter(runs.values()), traces)
        for field in ("truth", "true_disturbance", "command"):
            if not np.array_equal(getattr(traces, field), getattr(first, field)):
                raise RuntimeError(f"observer {name} did not see the same data ({field})")
        runs[name] = traces
    return runs, refused


def run_comparison(seeds: Sequence[int], noise_scale: float, sweep: bool = True,
                   actuator_model: bool = False
                   ) -> tuple[dict[str, dict[str, Array]], dict[str, str]]:
    """Per observer, per score: RMSE per seed. Also the refused observers."""
    runs, refused = comparison_traces(seeds, noise_scale, sweep, actuator_model)
    return {name: estimation_rmse(traces) for name, traces in runs.items()}, refused


def format_table(scores: dict[str, dict[str, Array]], seeds: Sequence[int],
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
