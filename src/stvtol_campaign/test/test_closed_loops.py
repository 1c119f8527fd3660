"""Closed loops on the engine (``stvtol_campaign.loop.run_batch``, the graph's lockstep tick):
the controllers' tracking, sliding surface and saturation; the observers' convergence on known
disturbances and their start; the 6-DOF lateral path. Each run is a scenario's engine setup
with one part changed (``dataclasses.replace``), fixed seeds, and bounds stated with their
reason; nothing depends on the aerodynamic numbers beyond what a bound says.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from stvtol_campaign.comparison import LUMPED, on_the_measurement
from stvtol_campaign.loop import DISTURBANCES, STATES, BatchTraces, run_batch
from stvtol_campaign.nodeconfig import LoopSetup, WindSource
from stvtol_campaign.planning import setup_for
from stvtol_control.lateral import roll_yaw_errors
from stvtol_control.model import ChannelModel
from stvtol_control.observers import Observer
from stvtol_control.setpoints import Setpoint
from stvtol_dynamics.simulator import PlantSimulator

X, U, THETA, Q, Z, W = (STATES.index(c) for c in STATES)
D_Q, D_W = DISTURBANCES.index("d_q"), DISTURBANCES.index("d_w")
SEEDS = (21, 22)


def quiet(setup: LoopSetup) -> LoopSetup:
    """``setup`` without sensing noise (mocap emulator and IMU σ = 0)."""
    return replace(setup, emulator=replace(setup.emulator, position_noise_m=0.0,
                                           attitude_noise_rad=0.0),
                   imu=replace(setup.imu, gyro_noise=0.0, gyro_bias=0.0))


def longitudinal(law: str, setpoint: Setpoint, duration: float, lumped: bool = True,
                 upright: bool = False) -> LoopSetup:
    """paper_observers' graph (3-DOF, mocap → bridge → SCFO, lumped Dryden of the observer
    protocol or none) with the vehicle 10 % heavier than the model, from the still-air trim
    (or upright, the paper's start), flying ``setpoint``."""
    setup = setup_for("paper_observers", law, "scfo", dict(LUMPED, mass_mismatch_pct=10.0),
                      duration)
    return replace(setup, setpoint=setpoint, initial_attitude="upright" if upright else "trim",
                   winds=setup.winds if lumped else ())


def after(traces: BatchTraces, t: float) -> np.ndarray:
    """Ticks at or after ``t`` [s]."""
    return traces.time >= t - 1e-12


def rmse(a: np.ndarray) -> np.ndarray:
    """Per-row RMSE over the ticks (axis 0)."""
    return np.sqrt(np.mean(a ** 2, axis=0))


def completed(traces: BatchTraces) -> None:
    assert all(r is None for r in traces.reason), traces.reason


# -- controllers -------------------------------------------------------------------------------
SINE_Z = Setpoint(kind="sine", sine_axis="z", sine_amplitude=0.5, sine_period=4.0)


def settled(setup: LoopSetup) -> float:
    """[s] five time constants of the ESMC's slowest designed pole, the altitude channel's
    disturbance low-pass r_d·λ_z (docs/design.md §8): the 10 % mass mismatch is compensated by
    then."""
    esmc = setup.controller.esmc
    return 5.0 / (esmc.disturbance_ratio * esmc.lam[1])


@pytest.fixture(scope="module")
def esmc_sine():
    setup = longitudinal("ssmc", SINE_Z, 12.0)
    return setup, run_batch(setup, SEEDS)


def test_ssmc_tracks_the_sine_under_turbulence(esmc_sine):
    setup, r = esmc_sine
    completed(r)
    late = after(r, settled(setup))
    # Against the controller's reference (what it tracks): z RMSE < 2 cm, θ RMSE < 0.01 rad.
    z_err = r.truth[late, :, Z] - r.reference[late, :, Z]
    th_err = r.truth[late, :, THETA] - r.reference[late, :, THETA]
    print(f"sine: z RMSE {rmse(z_err)}, θ RMSE {rmse(th_err)}")
    assert np.all(rmse(z_err) < 0.02)
    assert np.all(rmse(th_err) < 0.01)
    # Against the raw sine: bounded by the prefilter's lag |1 − H(jω)|·A/√2 plus 2 cm.
    w, wr = 2 * np.pi / 4.0, setup.controller.position_prefilter_omega
    lag = abs(1 - wr**2 / (1j * w + wr) ** 2) * 0.5 / np.sqrt(2)
    sp_err = r.truth[late, :, Z] - r.target[late, :, 2]
    assert np.all(rmse(sp_err) < lag + 0.02)


def test_sliding_surface_is_reached_and_held(esmc_sine):
    setup, r = esmc_sine
    late = after(r, settled(setup))
    inside = np.abs(r.sliding[late]) <= np.asarray(setup.controller.esmc.boundary)
    print(f"sliding: inside the boundary layer {inside.mean(axis=0)}")
    # Once settled the state stays in the boundary layer |s| ≤ ε ≥ 95 % of the time (θ, z).
    assert np.all(inside.mean(axis=0) >= 0.95)


def test_commands_respect_the_actuator_limits(esmc_sine):
    setup, r = esmc_sine
    c = r.command[after(r, 0.0)]
    limits = setup.controller.limits
    assert np.all(np.abs(c[..., :2]) <= limits.max_deflection + 1e-12)
    assert np.all((c[..., 2:] >= limits.min_throttle) & (c[..., 2:] <= limits.max_throttle))


def test_saturation_is_active_and_respected_on_a_large_step():
    setup = longitudinal("ssmc", Setpoint(kind="step", step_to=(0.0, 0.0, -4.0),
                                          step_time=0.2), 2.0, lumped=False)
    r = run_batch(setup, SEEDS)
    completed(r)
    limits = setup.controller.limits
    c = r.command
    assert np.any(c[..., 2:] == limits.max_throttle)  # the climb is held at full throttle …
    assert np.all((c[..., 2:] <= limits.max_throttle) & (c[..., 2:] >= limits.min_throttle))
    assert np.all(np.abs(c[..., :2]) <= limits.max_deflection + 1e-12)  # … and never beyond
    assert np.all(r.truth[-1, :, Z] < -1.0)  # and it climbs


@pytest.mark.parametrize("law", ["pid", "ssmc"])
def test_hover_from_upright_start_is_stable(law):
    # The paper's start: θ = 90° (not the still-air trim), turbulence on, 4 s.
    r = run_batch(longitudinal(law, Setpoint(), 4.0, upright=True), SEEDS)
    completed(r)
    last = after(r, 3.0)
    position_error = np.hypot(r.truth[last, :, X], r.truth[last, :, Z])
    assert np.all(position_error < 0.1)  # within 10 cm of the hover point after 3 s
    assert np.all(np.abs(r.truth[last, :, Q]) < 0.5)  # pitch rate bounded


def test_pid_tracks_the_sine():
    r = run_batch(longitudinal("pid", SINE_Z, 5.0), SEEDS)
    completed(r)
    late = after(r, 2.0)
    z_err = r.truth[late, :, Z] - r.reference[late, :, Z]
    assert np.all(rmse(z_err) < 0.08)  # no ẇ_r feed-forward in a PID


# -- observers ---------------------------------------------------------------------------------
#: The observers' bandwidth the convergence bounds below are stated for [rad/s].
OMEGA_O = 20.0


def injected(t: np.ndarray) -> np.ndarray:
    """(d_q [rad/s²], d_w [m/s²]) per tick and row: row 0 a step (2, 0.5) at 0.5 s, row 1 a
    ramp (1 rad/s³, 0.5 m/s³), row 2 a 0.5 Hz sine (amplitudes 2, 0.5)."""
    out = np.zeros((t.size, 3, 2))
    out[:, 0] = np.where(t[:, None] >= 0.5, [2.0, 0.5], 0.0)
    out[:, 1] = np.outer(t, [1.0, 0.5])
    out[:, 2] = np.outer(np.sin(np.pi * t), [2.0, 0.5])
    return out


@pytest.fixture(scope="module")
def known_plant_runs():
    """Noise-free hover flown by the PID on the measurement, no turbulence, the known
    disturbances of :func:`injected`; each observer (ω_o = 20 rad/s, the bounds' bandwidth;
    and the SCFO with its actuator model) on the same seeds, so on the same data."""
    base = on_the_measurement(quiet(longitudinal("pid", Setpoint(), 3.0, lumped=False)))
    base = replace(base, plant_params=base.model_params)
    runs = {}
    for name, kind, actuator_model in (("scfo", "scfo", False), ("leso", "leso", False),
                                       ("lesof", "lesof", False), ("scfo+a", "scfo", True)):
        setup = replace(base, observer_kind=kind,
                        observer=replace(base.observer, omega=OMEGA_O,
                                         actuator_model=actuator_model))
        runs[name] = run_batch(setup, (0, 1, 2), disturbance=injected)
        completed(runs[name])
    assert np.array_equal(runs["scfo"].truth, runs["leso"].truth)  # the same data
    return runs


def worst_error(traces: BatchTraces) -> np.ndarray:
    """max |d̂ − d| over the last second, shape (row, channel (d_q, d_w))."""
    last = after(traces, 2.0)
    d_hat = traces.estimated_disturbance[last][..., [D_Q, D_W]]
    d = traces.true_disturbance[last][..., [D_Q, D_W]]
    return np.abs(d_hat - d).max(axis=0)


@pytest.mark.parametrize("name", ["scfo", "leso", "lesof", "scfo+a"])
def test_every_observer_converges_on_step_ramp_and_sine(known_plant_runs, name):
    error = worst_error(known_plant_runs[name])
    print(f"{name}: worst |d̂ − d| {error.round(4).tolist()}")
    # Stated bounds (ω_o = 20 rad/s, last second of 3 s): step within 0.05 rad/s² / 0.01 m/s²;
    # ramp within 0.3 / 0.15 (a LESO keeps a steady lag ∝ ḋ/ω_o); sine within 75 % of the
    # amplitude (0.5 Hz is a tenth of ω_o: magnitude and phase errors of the estimate).
    assert error[0, 0] < 0.05 and error[0, 1] < 0.01
    assert error[1, 0] < 0.3 and error[1, 1] < 0.15
    assert error[2, 0] < 0.75 * 2.0 and error[2, 1] < 0.75 * 0.5


def test_scfo_rate_state_removes_the_ramp_lag(known_plant_runs):
    scfo, leso = worst_error(known_plant_runs["scfo"]), worst_error(known_plant_runs["leso"])
    # x̂₄ makes the SCFO exact for ramps (type 2 in the disturbance): bound 0.02 vs LESO's lag.
    assert np.all(scfo[1] < 0.02)
    assert np.all(scfo[1] < 0.2 * leso[1])


@pytest.mark.parametrize("name", ["scfo", "leso", "lesof"])
def test_estimated_states_converge_without_noise(known_plant_runs, name):
    r = known_plant_runs[name]
    last = after(r, 2.0)
    # q̂ within 0.06 rad/s and ŵ within 0.02 m/s of the truth on all three disturbances.
    assert np.abs(r.estimate[last][..., Q] - r.truth[last][..., Q]).max() < 0.06
    assert np.abs(r.estimate[last][..., W] - r.truth[last][..., W]).max() < 0.02


#: The requirement: no start transient beyond 2 cm of altitude over the first seconds.
START_TRANSIENT_LIMIT_M = 0.02


def _start_transient(seeds=(1, 2, 3)) -> np.ndarray:
    """Max |z − z_hover| [m] per seed over the first 3 s: SSMC (SCFO-fed ESMC), still air
    (paper_fawg_hover without its fans), mocap noise on, hovering 1 m up."""
    setup = setup_for("paper_fawg_hover", "ssmc", "scfo", {}, 3.0)
    r = run_batch(replace(setup, winds=()), seeds)
    completed(r)
    return np.abs(r.truth[..., Z] - r.target[..., 2]).max(axis=0)


def test_ssmc_has_no_start_transient_in_still_air_with_noise():
    deviation = _start_transient()
    assert np.all(deviation < START_TRANSIENT_LIMIT_M), deviation


def test_a_start_from_a_fixed_guess_has_a_transient(monkeypatch):
    """The same run with the observer started at the still-air hover point at the origin and
    counted as started: the first innovation is the whole 1 m of altitude and the SSMC drops
    beyond the limit — what the test above would catch."""

    def origin_start(self: Observer) -> None:
        self.reset(np.broadcast_to(self.model.hover_x1, self.batch_shape + (2,)))

    monkeypatch.setattr(Observer, "wait_for_measurement", origin_start)
    assert np.all(_start_transient(seeds=(1,)) > START_TRANSIENT_LIMIT_M)


# -- 6-DOF lateral path ------------------------------------------------------------------------
def wind_from(speed: float, from_deg: float) -> np.ndarray:
    """NED wind [m/s] of ``speed`` blowing FROM azimuth ``from_deg`` (0 = head-on)."""
    angle = np.radians(from_deg)
    return np.array([-speed * np.cos(angle), -speed * np.sin(angle), 0.0])


def crosswind(law: str, speed: float, from_deg: float, duration: float,
              turbulence: float = 0.0) -> LoopSetup:
    """crosswind_dryden's graph (6-DOF, mocap → bridge, roll/yaw hold and y loop) in a mean
    wind of ``speed`` from ``from_deg`` with Dryden turbulence of W₂₀ = ``turbulence``."""
    setup = setup_for("crosswind_dryden", law, "scfo", {}, duration)
    (source,) = setup.winds
    values = dict(source.values, mean_wind_speed=float(speed), wind_speed_20ft=float(turbulence),
                  mean_wind_from_direction=float(np.radians(from_deg)))
    return replace(setup, winds=(WindSource(source.kind, values, source.seed_offset),))


def without_y_loop(setup: LoopSetup) -> LoopSetup:
    """The hold alone: ψ_r = 0 (docs/design.md §8 literally)."""
    gains = replace(setup.controller.lateral_position, enabled=False)
    return replace(setup, controller=replace(setup.controller, lateral_position=gains))


def side_acceleration(setup: LoopSetup, wind: np.ndarray) -> float:
    """|v̇| [m/s²] of ``wind`` on the vehicle held at the still-air trim (from the plant)."""
    trim = ChannelModel(setup.plant_params).trim
    plant = PlantSimulator(setup.plant_params, "6dof")
    plant.reset(trim.longitudinal_state(), trim.actuator_state(setup.plant_params))
    return abs(float(plant.derivative(trim.command(), wind, np.zeros(3))[4]))


@pytest.mark.parametrize("law", ["pid", "ssmc"])
def test_symmetric_inputs_keep_the_lateral_states_at_zero(law):
    # A head-on (β = 0) wind and no sensing noise: the 6-DOF model reduces exactly to the
    # 3-DOF one for symmetric inputs (docs/design.md §5), so the controller must never produce
    # an asymmetric command and φ, ψ, y must stay 0 up to round-off. Bound 1e-9 (rad, m):
    # round-off of the quaternion integration and the mocap frame maps is ~1e-15 per step; any
    # lateral command — even from a sign slip on a zero error — would show at ≥ 1e-6 in 1 s.
    r = run_batch(quiet(crosswind(law, 3.0, 0.0, 1.0)), (1,))
    completed(r)
    assert np.max(np.abs(r.position[..., 0] - r.position[0, :, 0])) > 1e-3  # pushed in x
    assert np.max(np.abs(roll_yaw_errors(r.attitude))) < 1e-9
    assert np.max(np.abs(r.position[..., 1])) < 1e-9
    assert np.max(np.abs(r.command[..., 0] - r.command[..., 1])) < 1e-12  # δ_L = δ_R
    assert np.max(np.abs(r.command[..., 2] - r.command[..., 3])) < 1e-12  # σ_L = σ_R


def test_lateral_position_loop_holds_y_in_a_crosswind():
    # A steady 4 m/s wind from 45°, PID, 4 s. Its side acceleration a on the trimmed vehicle is
    # taken from the plant. Without the y loop nothing opposes it: y(4 s) ≈ ½·a·4² = 8·a,
    # asserted ≥ 0.5 of that (drag of the drift slows it). With the y loop the proportional
    # offset is a/k_y (k_y = 1 /s²); the loop (ω ≈ 1 rad/s, ζ ≈ 0.8) plus the inner hold's lag
    # overshoots it on a wind step: bound 2·a/k_y. The heading leans against the push (the
    # wind blows toward −y, so ψ > 0).
    setup = crosswind("pid", 4.0, 45.0, 4.0)
    side = side_acceleration(setup, wind_from(4.0, 45.0))
    held = run_batch(setup, (1,))
    drift = run_batch(without_y_loop(setup), (1,))
    completed(held)
    completed(drift)
    y_held = np.max(np.abs(held.position[:, 0, 1]))
    y_drift = np.max(np.abs(drift.position[:, 0, 1]))
    k_y = setup.controller.lateral_position.k_y
    print(f"45° 4 m/s: side accel {side:.3f} m/s²; max |y| with the y loop {y_held:.3f} m, "
          f"without {y_drift:.3f} m")
    assert y_held < 2.0 * side / k_y
    assert y_drift > 0.5 * 8.0 * side
    assert y_drift > 2.0 * y_held
    assert roll_yaw_errors(held.attitude[-1, 0])[1] > 0.0


def test_roll_and_yaw_are_held_in_turbulence():
    # 6-DOF SSMC in Dryden turbulence (W₂₀ = 3 m/s) on a 3 m/s mean wind from 30°, mocap
    # noise on, the y loop off (ψ_r = 0, so φ and ψ are the hold's errors). Turbulence and
    # the side wind push roll and yaw; the hold (ω = 8 rad/s) keeps both within 0.01 rad
    # after the first 0.5 s. The same run with a hold 20× slower (ω = 0.4 rad/s, k_i = 0)
    # leaves them at least 3× larger or does not finish: the disturbance is real.
    setup = without_y_loop(crosswind("ssmc", 3.0, 30.0, 3.0, turbulence=3.0))
    held = run_batch(setup, (1, 2))
    completed(held)
    late = after(held, 0.5)
    angles = np.abs(roll_yaw_errors(held.attitude[late])).max(axis=0)
    slow = replace(setup.controller.lateral, omega=0.4, ki=0.0)
    loose = run_batch(replace(setup, controller=replace(setup.controller, lateral=slow)), (1, 2))
    stopped = [r is not None for r in loose.reason]
    loose_angles = np.nanmax(np.abs(roll_yaw_errors(
        np.where(np.isnan(loose.attitude), [0.0, 0.0, 0.0, 1.0], loose.attitude)[late])),
        axis=0)
    print(f"roll/yaw max after 0.5 s: held {angles.round(4).tolist()}, "
          f"slow hold {loose_angles.round(4).tolist()}, stopped {stopped}")
    assert np.all(angles < 0.01)
    for row in range(2):
        assert stopped[row] or np.max(loose_angles[row]) > 3.0 * np.max(angles[row])
