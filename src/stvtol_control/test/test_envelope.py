"""The envelope tool: state save/restore, the finite-difference loop model against the nonlinear
loop, the margins against a textbook loop, the trim classification (folds, second equilibria)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import scipy.optimize
import scipy.signal

from stvtol_control import envelope_state as state_io
from stvtol_control.envelope import classify_equilibria
from stvtol_control.envelope_blas import single_blas_thread
from stvtol_control.envelope_linear import Linearizer, broken_loop
from stvtol_control.envelope_loop import GraphLoop, LoopSettings
from stvtol_control.envelope_margins import discrete_poles, margins, s_plane, unstable
from stvtol_dynamics.parameters import load_vehicle_parameters
from stvtol_dynamics.trim import equilibria, hover_trim


@pytest.fixture(scope="module", autouse=True)
def one_blas_thread():
    """The loops' tiny matrices run ≈ 100× faster on one BLAS thread (envelope_blas); the
    previous thread count comes back after this module."""
    with single_blas_thread():
        yield


@pytest.fixture(scope="module")
def params():
    return load_vehicle_parameters()


# -- margins on a textbook loop ----------------------------------------------------------------

def _textbook_loop(k: float, a: float, dt: float, delay: int):
    """L(z) = z^(−delay)·ZOH{k/(s(s+a))} as (A, B, C, D) with C negated, i.e. G = −L (the
    envelope's margins take the cut's G = y/v and close v = y)."""
    system = (np.array([[0.0, 1.0], [0.0, -a]]), np.array([[0.0], [k]]), np.array([[1.0, 0.0]]),
              np.array([[0.0]]))
    plant = scipy.signal.cont2discrete(system, dt, method="zoh")
    ad, bd, cd = plant[0], plant[1], plant[2]
    n = 2 + delay
    a_full = np.zeros((n, n))
    b_full = np.zeros((n, 1))
    a_full[:2, :2] = ad
    if delay:
        a_full[:2, 2:3] = bd  # the plant is driven by the oldest delayed input
        for i in range(2, n - 1):
            a_full[i, i + 1] = 1.0
        b_full[n - 1, 0] = 1.0
    else:
        b_full[:2] = bd
    c_full = np.zeros((1, n))
    c_full[0, :2] = cd[0]
    return a_full, b_full, -c_full, np.zeros((1, 1))


def _analytic_response(k: float, a: float, dt: float, delay: int, omega: np.ndarray):
    """The textbook closed form of ZOH{k/(s(s+a))}: (k/a²)[(aT − 1 + e^{−aT}) z
    + (1 − e^{−aT} − aT e^{−aT})] / ((z − 1)(z − e^{−aT})), times z^(−delay)."""
    e = np.exp(-a * dt)
    z = np.exp(1j * omega * dt)
    num = (k / a**2) * ((a * dt - 1.0 + e) * z + (1.0 - e - a * dt * e))
    return num / ((z - 1.0) * (z - e)) * z ** (-delay)


@pytest.mark.parametrize("k, a, delay", [(40.0, 4.0, 1), (150.0, 10.0, 2), (5.0, 1.0, 0)])
def test_margins_match_the_closed_form_of_a_textbook_discrete_loop(k, a, delay):
    dt = 0.005
    result = margins(*_textbook_loop(k, a, dt, delay), dt)
    # Independent: the closed-form L on a dense grid, crossings refined with brentq.
    omega = np.linspace(1e-3, np.pi / dt * 0.99999, 400_001)
    response = _analytic_response(k, a, dt, delay, omega)
    imag, magnitude = response.imag, np.abs(response) - 1.0
    phase_cross = [i for i in np.flatnonzero(np.diff(np.sign(imag))) if response[i].real < 0]
    w180 = scipy.optimize.brentq(
        lambda w: _analytic_response(k, a, dt, delay, np.array([w]))[0].imag,
        omega[phase_cross[0]], omega[phase_cross[0] + 1], xtol=1e-12)
    gm_db = -20 * np.log10(abs(_analytic_response(k, a, dt, delay, np.array([w180]))[0]))
    gain_cross = np.flatnonzero(np.diff(np.sign(magnitude)))[0]
    wc = scipy.optimize.brentq(
        lambda w: abs(_analytic_response(k, a, dt, delay, np.array([w]))[0]) - 1.0,
        omega[gain_cross], omega[gain_cross + 1], xtol=1e-12)
    pm = 180.0 + np.degrees(np.angle(_analytic_response(k, a, dt, delay, np.array([wc]))[0]))
    assert result.upper_gm_db == pytest.approx(gm_db, abs=1e-3)
    assert result.upper_crossover == pytest.approx(w180, rel=1e-4)
    assert result.phase_margin_deg == pytest.approx(pm, abs=1e-3)
    assert result.gain_crossover == pytest.approx(wc, rel=1e-4)
    assert result.lower_gm_db == -np.inf  # an integrating loop: no lower gain margin
    assert result.open_loop_unstable == 0
    # The gain margin is where the closed loop reaches the unit circle.
    a_l, b_l, c_l, _ = _textbook_loop(k, a, dt, delay)
    for scale, expect in ((10 ** (gm_db / 20) * 0.999, True), (10 ** (gm_db / 20) * 1.001, False)):
        closed = a_l + scale * b_l @ c_l  # v = scale·y
        assert bool(np.max(np.abs(np.linalg.eigvals(closed))) < 1.0) is expect


def test_poles_in_the_s_plane():
    z = np.array([np.exp(-2.0 * 0.005), np.exp((0.5 + 3j) * 0.005), 0.0])
    s = s_plane(discrete_poles(np.diag(z)), 0.005)
    assert s[0] == pytest.approx(0.5 + 3j)
    assert s[1] == pytest.approx(-2.0)
    assert s[2].real == -np.inf
    assert unstable(z).size == 1


# -- trims: folds and second equilibria ------------------------------------------------------

def test_a_second_equilibrium_and_a_fold_are_flagged():
    """r = ((θ − 1.2)² + V − 1, δ − 0.1θ, σ − 0.5): two equilibria θ = 1.2 ± √(1 − V) below
    V = 1, a fold at V = 1 (det J = 2(θ − 1.2) → 0), none beyond."""
    speeds = [0.0, 0.3, 0.6, 0.9, 1.2]
    bounds = ([0.0, -1.0, 0.0], [np.pi, 1.0, 1.0])
    starts = [(t, 0.0, 0.5) for t in np.linspace(0.05, 3.0, 12)]
    found, dets = [], []
    for v in speeds:
        roots = equilibria(lambda x, v=v: np.array([(x[0] - 1.2) ** 2 + v - 1, x[1] - 0.1 * x[0],
                                                    x[2] - 0.5]), bounds, starts)
        found.append(roots)
        dets.append([2.0 * (x[0] - 1.2) for x in roots])
    assert [len(r) for r in found] == [2, 2, 2, 2, 0]
    for v, roots in zip(speeds, found, strict=True):
        if roots:
            np.testing.assert_allclose(sorted(x[0] for x in roots),
                                       [1.2 - np.sqrt(1 - v), 1.2 + np.sqrt(1 - v)],
                                       atol=1e-7)
    flags = classify_equilibria(speeds, found, dets)
    assert all(e.multiple for e in flags)
    assert {e.branch for e in flags} == {0, 1}
    assert all("count change" in e.fold for e in flags if e.speed == 0.9)
    assert not any(e.fold for e in flags if e.speed < 0.9)
    # Each branch keeps the sign of det J; the two branches have opposite signs.
    by_branch = {b: {np.sign(e.jacobian_det) for e in flags if e.branch == b} for b in (0, 1)}
    assert by_branch[0] != by_branch[1] and all(len(s) == 1 for s in by_branch.values())


def test_a_turning_trim_branch_is_flagged():
    """θ = (V − 0.5)²: dθ/dV changes sign at V = 0.5 (and only there); a sign change of det J
    along a branch is flagged too."""
    speeds = [0.0, 0.25, 0.5, 0.75, 1.0]
    found = [[np.array([(v - 0.5) ** 2 + 0.1, 0.0, 0.5])] for v in speeds]
    dets = [[1.0], [1.0], [1.0], [-1.0], [-1.0]]
    flags = classify_equilibria(speeds, found, dets)
    assert [e.fold for e in flags] == ["", "", "dθ/dV sign change", "det J sign change", ""]
    assert not any(e.multiple for e in flags)


# -- the loop and its linear model -------------------------------------------------------------

def _build(params, trims, settings):
    def loop(rows, priming):
        return GraphLoop(params, [t for t in trims for _ in range(rows)], settings,
                         **({} if priming is None else {"priming_ticks": priming}))
    return loop


@pytest.fixture(scope="module")
def esmc_at_5(params):
    """(linearizer, signal entries, model) of the ESMC at its 5 m/s trim."""
    trim = hover_trim(params, (-5.0, 0.0, 0.0))
    linearizer = Linearizer(_build(params, [trim], LoopSettings(law="esmc")), 1)
    signal = linearizer.signal_states(*linearizer.jacobians()[:4])
    return linearizer, signal, linearizer.solve(signal)[0]


def _linearised(params, law, speed, esmc_at_5):
    if (law, speed) == ("esmc", 5.0):
        return esmc_at_5
    trim = hover_trim(params, (-speed, 0.0, 0.0))
    linearizer = Linearizer(_build(params, [trim], LoopSettings(law=law)), 1)
    signal = linearizer.signal_states(*linearizer.jacobians()[:4])
    return linearizer, signal, linearizer.solve(signal)[0]


def test_state_slots_round_trip_and_closing_the_cuts_is_the_closed_tick(params):
    trim = hover_trim(params, (-4.0, 0.0, 0.0))
    loop = GraphLoop(params, [trim] * 5, LoopSettings(law="pid"), priming_ticks=10)
    slots = state_io.discover(loop, loop.batch)
    names = {s.name for s in slots}
    for expected in ("plant.state", "observer.z", "controller.pid.integral",
                     "controller.position_loop.integral", "bridge.state",
                     "emulator._pending[0].position"):
        assert expected in names
    # Flags (started, saturated) are int64, restored by the deep copy, not states.
    assert "observer._started" not in names and "controller.pid._last_saturated" not in names
    assert "controller.trim_input" not in names  # (2,) constant, not per row
    x = state_io.read(loop, slots)
    rng = np.random.default_rng(3)
    noisy = x + 1e-3 * rng.standard_normal(x.shape) * (np.abs(x) > 0)
    state_io.write(loop, slots, noisy)
    back = state_io.read(loop, slots)
    rotation = [i for i, n in enumerate(state_io.column_names(slots)) if n.startswith(
        "bridge.attitude[")]
    keep = np.setdiff1d(np.arange(x.shape[1]), rotation)  # quaternions come back normalised
    np.testing.assert_array_equal(back[:, keep], noisy[:, keep])
    state_io.write(loop, slots, x)
    closed, cut = copy.deepcopy(loop), copy.deepcopy(loop)
    closed.step()
    cut.closed = False
    cut.break_value[...] = closed.output  # the cut fed what the closed loop computed
    cut.step()
    np.testing.assert_allclose(state_io.read(cut, slots), state_io.read(closed, slots),
                               rtol=0, atol=1e-12)


@pytest.mark.parametrize("law, speed", [("esmc", 5.0), ("pid", 2.0)])
def test_linear_model_predicts_the_nonlinear_loop(params, law, speed, esmc_at_5):
    """δX_k = A_cl^k δX₀ against the nonlinear lockstep loop started δX₀ off its equilibrium
    (pitch +25 µrad, x +0.1 mm; small, so that the quadratic terms stay below 1 % even in the
    weakly excited altitude channel): every plant state within 1 % of its linear peak over
    0.6 s (120 ticks). A model without the mocap delay or the bridge's filter misses by far
    more."""
    linearizer, signal, model = _linearised(params, law, speed, esmc_at_5)
    assert model.residual < 1e-9
    assert unstable(discrete_poles(model.closed)).size == 0
    names = model.names
    delta = np.zeros(len(names))
    delta[names.index("plant.state[4]")] = 2.5e-5
    delta[names.index("plant.state[0]")] = 1e-4
    loop = copy.deepcopy(linearizer.loop)
    states = state_io.read(loop, linearizer.slots)
    start = states.copy()
    states[:, np.asarray(signal)] += delta
    state_io.write(loop, linearizer.slots, states)
    a_cl = model.closed
    linear = delta.copy()
    plant = [i for i, n in enumerate(names) if n.startswith("plant.state[")]
    errors, peak = [], np.zeros(len(plant))
    for _ in range(120):
        loop.step()
        linear = a_cl @ linear
        actual = (state_io.read(loop, linearizer.slots) - start)[0, np.asarray(signal)]
        errors.append(np.abs(actual[plant] - linear[plant]))
        peak = np.maximum(peak, np.abs(linear[plant]))
    worst = np.max(np.array(errors), axis=0)
    assert np.all(worst <= 0.01 * peak + 1e-12), (worst / np.maximum(peak, 1e-30))


def test_broken_loop_closed_again_is_the_closed_loop(esmc_at_5):
    """Each cut with its loop closed again is A_cl; only signal states are kept."""
    linearizer, signal, model = esmc_at_5
    assert len(signal) < len(linearizer.names)  # constants and covariances dropped
    assert not any(linearizer.names[i].startswith("bridge.position_cov") for i in signal)
    for index in range(3):
        a_i, b_i, c_i, d_i = broken_loop(model, index)
        closed = a_i + b_i @ c_i / (1.0 - d_i[0, 0])
        np.testing.assert_allclose(closed, model.closed, atol=1e-9)
    # The upper gain margin of each cut is where the closed loop reaches the unit circle.
    for index in range(3):
        cut = margins(*broken_loop(model, index), 0.005)
        a_i, b_i, c_i, d_i = broken_loop(model, index)
        for factor, stable in ((0.98, True), (1.02, False)):
            k = 10 ** (cut.upper_gm_db / 20) * factor
            closed = a_i + k * b_i @ c_i / (1.0 - k * d_i[0, 0])
            assert bool(np.max(np.abs(np.linalg.eigvals(closed))) < 1.0) is stable


@pytest.mark.slow
def test_gain_margin_holds_in_the_nonlinear_loop(params):
    """The ESMC's pitch cut in still air: the nonlinear lockstep loop with the servos' gain
    0.9× the upper gain margin settles after a 0.1 mrad pitch kick, at 1.1× it diverges."""
    trim = hover_trim(params)
    settings = LoopSettings(law="esmc")
    linearizer = Linearizer(_build(params, [trim], settings), 1)
    signal = linearizer.signal_states(*linearizer.jacobians()[:4])
    model = linearizer.solve(signal)[0]
    cut = margins(*broken_loop(model, 0), 0.005)
    assert 0.0 < cut.upper_gm_db < 40.0
    for factor, settles in ((0.9, True), (1.1, False)):
        loop = copy.deepcopy(linearizer.loop)
        states = state_io.read(loop, linearizer.slots)
        states[:, linearizer.names.index("plant.state[4]")] += 1e-4
        state_io.write(loop, linearizer.slots, states)
        gain = 10 ** (cut.upper_gm_db / 20) * factor
        step = loop.plant.step

        def scaled(command, wind, lumped, rate=None, step=step, gain=gain,
                   deflection=model.outputs[0]):
            command = command.copy()
            command[:, 0:2] = deflection + gain * (command[:, 0:2] - deflection)
            return step(command, wind, lumped)

        loop.plant.step = scaled
        errors = []
        for _ in range(600):
            loop.step()
            errors.append(abs(loop.plant.state[0, 4] - trim.pitch))
        assert bool(max(errors[-100:]) < 1e-5) is settles


def test_single_blas_thread_restores_the_thread_count():
    from stvtol_control.envelope_blas import _openblas_controls
    controls = _openblas_controls()
    before = [int(get()) for _, get in controls]
    with single_blas_thread() as count:
        assert count == len(controls)
        assert all(int(get()) == 1 for _, get in controls)
    assert [int(get()) for _, get in controls] == before


def test_report_marks_violations_and_writes_every_file(tmp_path):
    """A hand-made envelope (two branches at 1 m/s, one at 9 m/s beyond the standard's range):
    the table marks exactly the loops that miss 6 dB / 45° within 0–7 m/s."""
    from stvtol_control.envelope import (
        Envelope,
        EnvelopeSettings,
        Equilibrium,
        LoopResult,
        PointResult,
        TrimPoint,
    )
    from stvtol_control.envelope_margins import Margins
    from stvtol_control.envelope_report import markdown, violations, write
    from stvtol_dynamics.trim import HoverTrim

    settings = EnvelopeSettings(wind_max=9.0, step=1.0, laws=("esmc",))
    good = Margins(12.0, -20.0, 60.0, 30.0, 1.0, 10.0, 0.8, 0)
    low_gm = Margins(4.0, -20.0, 60.0, 30.0, 1.0, 10.0, 0.5, 1)
    low_pm = Margins(12.0, -3.0, 30.0, 30.0, 1.0, 10.0, 0.4, 0)
    results, points = [], []
    for speed, branch, loops in ((1.0, 0, (good, low_gm, good)), (1.0, 1, (good, good, low_pm)),
                                 (9.0, 0, (low_gm, low_pm, good))):
        trim = HoverTrim(1.0 - 0.1 * branch, 0.05, 0.5, (-speed, 0.0, 0.0), 0.0)
        point = TrimPoint(Equilibrium(speed, (trim.pitch, 0.05, 0.5), -1.0, branch, speed < 5,
                                      ""), trim, "", True)
        points.append(point)
        cuts = [LoopResult(name, m, m.gain_ok(6.0), m.phase_margin_deg >= 45.0)
                for name, m in zip(("delta", "throttle", "theta_d"), loops, strict=True)]
        z = np.array([0.99, 0.5 + 0.1j, 0.5 - 0.1j])
        results.append(PointResult("esmc", point, None, z, s_plane(z, 0.005),
                                   s_plane(unstable(z), 0.005), cuts, speed <= 7.0))
    envelope = Envelope(settings, points, results)
    missed = violations(envelope)
    assert len(missed) == 2
    assert "altitude (σ_T) at 1 m/s (branch 0): GM 4.0 dB" in missed[0]
    assert "horizontal (θ_d) at 1 m/s (branch 1): lower GM -3.0 dB, PM 30°" in missed[1]
    rows = [line for line in markdown(envelope).splitlines() if line.startswith("| ")]
    assert sum(line.count("✗") for line in rows) == 2
    write(envelope, tmp_path)
    for name in ("trims.csv", "margins.csv", "poles.csv", "envelope.md", "trims.png",
                 "margins.png", "poles.png"):
        assert (tmp_path / name).stat().st_size > 0


def test_embed_replaces_the_page_from_the_marker(tmp_path):
    from stvtol_control.envelope_report import embed
    page = tmp_path / "page.md"
    page.write_text("# Page\n\ntext\n\n### Hover envelope, old\n\nold table\n")
    embed(page, "## Hover envelope, new\n\n### ESMC\n\nnew table\n")
    assert page.read_text() == ("# Page\n\ntext\n\n### Hover envelope, new\n\n#### ESMC\n\n"
                                "new table\n")
    bare = tmp_path / "bare.md"
    bare.write_text("# Bare\n")
    embed(bare, "## Hover envelope\n")
    assert bare.read_text() == "# Bare\n\n### Hover envelope\n"
