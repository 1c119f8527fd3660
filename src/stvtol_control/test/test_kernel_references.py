"""The compiled observer and control-law kernels against references that share no code with
them: the observers' discrete error dynamics against a test-local matrix and the designed
continuous poles, the ESMC's sliding variable and reaching law against a transcription of
docs/design.md §8, and batch row == the same run alone, bit for bit, over many ticks."""

from __future__ import annotations

import numpy as np
import pytest

from stvtol_control.controller import ControllerConfig, ControllerInputs, FlightController
from stvtol_control.esmc import ESMC, EsmcGains
from stvtol_control.observers import ObserverConfig, make_observer
from stvtol_dynamics import layout as L
from stvtol_dynamics.kernels import nominal_accelerations, vehicle_constants

CASES = [("leso", ObserverConfig()), ("lesof", ObserverConfig()),
         ("scfo", ObserverConfig(use_jacobians=False))]


def _kernel_transition(observer, dt: float, scale: float = 1e-4) -> np.ndarray:
    """Φ from the kernel's one-step response: with u = u₀ (b ≡ 0) and y = 0 the update maps
    z ↦ Φ z, so column k is the response to z = scale·e_k divided by scale."""
    n = observer.order * 2
    phi = np.empty((n, n))
    for k in range(n):
        z = np.zeros(n)
        z[k] = scale
        observer.load_state(z.reshape(observer.order, 2), horizontal=np.zeros(2))
        observer.update(np.zeros(2), observer.model.reference_input, dt)
        phi[:, k] = observer.z.reshape(n) / scale
    return phi


def _local_transition(gains: np.ndarray, dt: float) -> np.ndarray:
    """(I − Δt L C)(I + Δt A) per channel, A the integrator chain, laid out as z[2i + c]."""
    order = gains.shape[1]
    n = 2 * order
    a = np.zeros((n, n))
    lc = np.zeros((n, n))
    for c in range(2):
        for i in range(order - 1):
            a[2 * i + c, 2 * (i + 1) + c] = 1.0
        for i in range(order):
            lc[2 * i + c, c] = gains[c, i]
    return (np.eye(n) - dt * lc) @ (np.eye(n) + dt * a)


@pytest.mark.parametrize(("kind", "config"), CASES)
def test_observer_error_transition_matches_a_local_matrix_and_the_designed_poles(
        model, kind, config):
    observer = make_observer(kind, model, config)
    dt = config.dt
    phi = _kernel_transition(observer, dt)
    gains = observer.linearised_gains()  # LESOF: the fal slopes for |e| ≤ δ_f
    if gains.shape[1] < observer.order:
        gains = np.pad(gains, ((0, 0), (0, observer.order - gains.shape[1])))
    local = _local_transition(gains, dt)
    np.testing.assert_allclose(phi, local, rtol=1e-9, atol=1e-9)
    # Same eigenvalues: same characteristic polynomial (robust to their order).
    np.testing.assert_allclose(np.poly(np.linalg.eigvals(phi)).real,
                               np.poly(np.linalg.eigvals(local)).real, rtol=1e-9, atol=1e-9)
    assert np.max(np.abs(np.linalg.eigvals(phi))) < 1.0


@pytest.mark.parametrize(("kind", "config"), [c for c in CASES if c[0] != "lesof"])
def test_observer_error_poles_tend_to_the_designed_ones_as_dt_shrinks(model, kind, config):
    """(Φ − I)/Δt = A − LC − Δt·LCA, whose characteristic polynomial tends to (s + ω_o)^n per
    channel; at ω_o·Δt = 2e-3 (Δt = 1e-4 s, near the stability check's margin) its
    coefficients are within 2 % of the designed ones."""
    observer = make_observer(kind, model, config)
    dt = 1e-4
    phi = _kernel_transition(observer, dt)
    for c in range(2):
        rows = [2 * i + c for i in range(observer.order)]
        block = (phi[np.ix_(rows, rows)] - np.eye(observer.order)) / dt
        expected = np.poly(np.full(observer.order, -config.omega))
        np.testing.assert_allclose(np.poly(block), expected, rtol=2e-2)


def _reference_a(params):
    c = vehicle_constants(params)

    def a(x, u):
        _, w_dot, q_dot = nominal_accelerations(c, x[L.LON_U], x[L.LON_W], x[L.LON_PITCH],
                                                x[L.LON_PITCH_RATE], u[0], u[1])
        return np.array([q_dot, w_dot])

    return a


@pytest.mark.parametrize("decoupling", ["full", "diagonal"])
def test_esmc_sliding_variable_and_reaching_law(model, params, decoupling):
    """Transcription of docs/design.md §8: s = λ∘e₁ + e₂ and the Newton step
    a(x̂, u_p) + B(u − u_a) + d̂ = ẋ₂ᵣ − λ∘e₂ − K∘tanh(s/ε), B by test-local differences."""
    gains = EsmcGains(decoupling=decoupling)
    esmc = ESMC(model, gains)
    a = _reference_a(params)
    rng = np.random.default_rng(5)
    lam, k, eps = (np.asarray(v) for v in (gains.lam, gains.switching, gains.boundary))
    for _ in range(20):
        x_hat = np.array([model.trim.pitch, -1.0, 0.0, 0.0]) + rng.normal(0, 0.1, 4)
        d_hat, x1r, x2r, x2r_rate = (rng.normal(0, 0.3, 2) for _ in range(4))
        u_p = model.reference_input + rng.normal(0, 0.02, 2)
        u_a = u_p + rng.normal(0, 0.01, 2)
        horizontal = np.array([0.0, rng.normal(0, 1.0)])
        u, s = esmc.control(x_hat, d_hat, x1r, x2r, x2r_rate, u_p, horizontal, u_a)
        state = np.array([horizontal[0], x_hat[1], horizontal[1], x_hat[3], x_hat[0], x_hat[2]])
        e1, e2 = x_hat[:2] - x1r, x_hat[2:] - x2r
        np.testing.assert_allclose(s, lam * e1 + e2, rtol=1e-14, atol=1e-14)
        h = 1e-5
        b = np.column_stack([(a(state, u_a + h * e) - a(state, u_a - h * e)) / (2 * h)
                             for e in np.eye(2)])
        if decoupling == "diagonal":
            b = np.diag(np.diag(b))
        achieved = a(state, u_p) + b @ (u - u_a) + d_hat
        wanted = x2r_rate - lam * e2 - k * np.tanh(s / eps)
        np.testing.assert_allclose(achieved, wanted, rtol=1e-5, atol=1e-5)


def _inputs(model, rng, shape):
    position = rng.normal(0, 0.3, shape + (2,))
    return ControllerInputs(
        setpoint=np.broadcast_to([0.5, -1.0], shape + (2,)), position=position,
        velocity=rng.normal(0, 0.3, shape + (2,)),
        pitch=model.trim.pitch + rng.normal(0, 0.05, shape),
        pitch_rate=rng.normal(0, 0.2, shape),
        estimate=np.concatenate([np.stack([model.trim.pitch + rng.normal(0, 0.05, shape),
                                           position[..., 1]], -1),
                                 rng.normal(0, 0.2, shape + (2,))], -1),
        disturbance=rng.normal(0, 0.5, shape + (2,)),
        quaternion=np.broadcast_to([0.01, np.sin(0.76), 0.02, np.cos(0.76)], shape + (4,)),
        body_rates=rng.normal(0, 0.1, shape + (3,)),
        lateral_position=rng.normal(0, 0.2, shape + (2,)))


def _row(inputs: ControllerInputs, b: int) -> ControllerInputs:
    return ControllerInputs(**{name: np.asarray(value)[b] for name, value in
                               vars(inputs).items() if value is not None})


@pytest.mark.parametrize("law", ["esmc", "pid"])
def test_controller_batch_rows_equal_single_runs_bit_for_bit(model, law):
    rows = 3
    batch = FlightController(model, ControllerConfig(law=law), (rows,))
    singles = [FlightController(model, ControllerConfig(law=law)) for _ in range(rows)]
    rng = np.random.default_rng(9)
    for _ in range(150):
        inputs = _inputs(model, rng, (rows,))
        out = batch.step(inputs)
        for b, single in enumerate(singles):
            one = single.step(_row(inputs, b))
            assert np.array_equal(one.command, out.command[b])
            assert np.array_equal(one.reference, out.reference[b])
            assert np.array_equal(one.sliding, out.sliding[b])


@pytest.mark.parametrize("kind", ["scfo", "leso", "lesof"])
def test_observer_batch_rows_equal_single_runs_bit_for_bit(model, kind):
    config = ObserverConfig(actuator_model=kind == "scfo")
    batch = make_observer(kind, model, config, (3,))
    singles = [make_observer(kind, model, config) for _ in range(3)]
    rng = np.random.default_rng(10)
    for k in range(300):
        y = model.hover_x1 + rng.normal(0, 0.01, (3, 2))
        if k % 4 == 1:
            y[1] = np.nan  # a row without a measurement only predicts
        u = model.reference_input + rng.normal(0, 0.02, (3, 2))
        horizontal = rng.normal(0, 0.5, (3, 2))
        x_b, d_b = batch.update(y, u, config.dt, horizontal)
        for b, single in enumerate(singles):
            x_s, d_s = single.update(y[b], u[b], config.dt, horizontal[b])
            assert np.array_equal(x_s, x_b[b]) and np.array_equal(d_s, d_b[b])
