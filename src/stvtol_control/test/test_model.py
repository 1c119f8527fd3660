"""The control view of the nominal model: the channel kernels against the plant's nominal
kernel, scipy.differentiate, the nominal model's own differences, and batch row == one run
(docs/design.md §7, §8)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.differentiate import jacobian

from stvtol_control.model import ChannelModel, full_state
from stvtol_dynamics import layout as L
from stvtol_dynamics.kernels import nominal_accelerations, vehicle_constants
from stvtol_dynamics.nominal import NominalLongitudinalModel


def _operating_points(model: ChannelModel, rng: np.random.Generator, shape: tuple[int, ...]):
    """States around hover in gusty air and inputs that also leave the actuator box."""
    state = np.zeros(shape + (6,))
    state[..., L.LON_PITCH] = model.trim.pitch + rng.normal(0.0, 0.3, shape)
    state[..., L.LON_Z] = rng.normal(-1.0, 0.5, shape)
    state[..., L.LON_U] = rng.normal(0.0, 3.0, shape)
    state[..., L.LON_W] = rng.normal(0.0, 1.0, shape)
    state[..., L.LON_PITCH_RATE] = rng.normal(0.0, 1.0, shape)
    inputs = np.stack([rng.uniform(-0.8, 0.8, shape), rng.uniform(-0.2, 1.2, shape)], axis=-1)
    return state, inputs


def _reference_accelerations(params):
    """(q̇, ẇ) of the plant's nominal kernel, elementwise over arrays (the reference the
    channel kernels must reproduce)."""
    c = vehicle_constants(params)

    def one(u, w, theta, q, deflection, throttle):
        _, w_dot, q_dot = nominal_accelerations(c, float(u), float(w), float(theta), float(q),
                                                float(deflection), float(throttle))
        return q_dot, w_dot

    return np.vectorize(one)


@pytest.mark.parametrize("shape", [(), (2,), (3, 4)])
def test_accelerations_equal_the_nominal_kernel(model, params, shape):
    state, inputs = _operating_points(model, np.random.default_rng(11), shape)
    q_dot, w_dot = _reference_accelerations(params)(
        state[..., L.LON_U], state[..., L.LON_W], state[..., L.LON_PITCH],
        state[..., L.LON_PITCH_RATE], inputs[..., 0], inputs[..., 1])
    got = model.accelerations(state, inputs)
    assert got.shape == shape + (2,)
    np.testing.assert_array_equal(got, np.stack([q_dot, w_dot], -1))


def test_accelerations_broadcast_and_pass_nan_through(model):
    state, inputs = _operating_points(model, np.random.default_rng(12), (3,))
    got = model.accelerations(state[0], inputs)  # one state, three inputs
    for k in range(3):
        np.testing.assert_array_equal(got[k], model.accelerations(state[0], inputs[k]))
    inputs[1, 1] = np.nan
    assert np.isnan(model.accelerations(state, inputs)[1]).all()
    assert np.isfinite(model.accelerations(state, inputs)[[0, 2]]).all()


def test_batch_rows_equal_single_rows_bit_for_bit(model):
    state, inputs = _operating_points(model, np.random.default_rng(18), (7,))
    u_p = model.interior_input(inputs)
    batch = (model.f_and_jacobians(state), model.split(state, inputs),
             model.accelerations_and_input_matrix(state, u_p, u_p[::-1]))
    for k in range(7):
        single = (model.f_and_jacobians(state[k]), model.split(state[k], inputs[k]),
                  model.accelerations_and_input_matrix(state[k], u_p[k], u_p[::-1][k]))
        for got, expected in zip(single, batch, strict=True):
            for g, e in zip(got, expected, strict=True):
                assert np.array_equal(g, e[k])


def _scipy_jacobian(function, point):
    """∂function/∂point by scipy.differentiate.jacobian (8th-order Richardson, own steps)."""
    result = jacobian(function, np.asarray(point, dtype=float), initial_step=1e-2)
    assert np.all(result.success)
    return result.df


def test_b_and_j_match_scipy_differentiate_of_the_nominal_kernel(model, params):
    """B = ∂a/∂u and J₁, J₂ against scipy.differentiate.jacobian of the nominal kernel (no
    code shared with the central differences). Tolerance 1e-5 absolute + 1e-6 relative: the
    kernels' fixed steps 1e-6..1e-4 leave O(h²) truncation and ~1e-9 rounding."""
    reference = _reference_accelerations(params)
    rng = np.random.default_rng(19)
    state, inputs = _operating_points(model, rng, (6,))
    inputs = model.interior_input(np.clip(inputs, [-0.4, 0.2], [0.4, 0.9]))
    d0, s0 = model.reference_input
    for x, u in zip(state, inputs, strict=True):
        velocity_x, theta = x[L.LON_U], x[L.LON_PITCH]

        def of_inputs(v, x=x, velocity_x=velocity_x, theta=theta):
            return np.stack(reference(velocity_x, x[L.LON_W], theta, x[L.LON_PITCH_RATE],
                                      v[0], v[1]))

        def of_state(v, velocity_x=velocity_x):  # v = (θ, q, w) at u₀
            return np.stack(reference(velocity_x, v[2], v[0], v[1], d0, s0))

        expected_b = _scipy_jacobian(of_inputs, u)
        expected_j = _scipy_jacobian(of_state, [theta, x[L.LON_PITCH_RATE], x[L.LON_W]])
        _, b = model.accelerations_and_input_matrix(x, u)
        _, j1, j2 = model.f_and_jacobians(x)
        np.testing.assert_allclose(b, expected_b, rtol=1e-6, atol=1e-5)
        np.testing.assert_allclose(j1[:, 0], expected_j[:, 0], rtol=1e-6, atol=1e-5)
        np.testing.assert_allclose(j2, expected_j[:, 1:], rtol=1e-6, atol=1e-5)
        assert np.all(j1[:, 1] == 0.0)


def test_the_nominal_model_has_no_altitude_term(model):
    """What lets f_and_jacobians skip the z differences (∂f/∂z ≡ 0)."""
    state, inputs = _operating_points(model, np.random.default_rng(13), (20,))
    moved = state.copy()
    moved[..., L.LON_Z] += np.random.default_rng(14).normal(0.0, 50.0, 20)
    np.testing.assert_array_equal(model.accelerations(moved, inputs),
                                  model.accelerations(state, inputs))


@pytest.mark.parametrize("shape", [(), (6,)])
def test_f_and_jacobians_equal_central_differences_over_theta_z_q_w(model, params, shape):
    nominal = NominalLongitudinalModel(params)
    state, _ = _operating_points(model, np.random.default_rng(15), shape)
    f, j1, j2 = model.f_and_jacobians(state)
    reference_j1, reference_j2 = nominal.state_jacobians(state, model.reference_input)
    np.testing.assert_allclose(f, nominal.channel_accelerations(state, model.reference_input),
                               rtol=1e-12, atol=1e-12)
    # Last-bit differences of the values divided by 2·step (≥ 2e-6): ≤ 1e-9.
    np.testing.assert_allclose(j1, reference_j1, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(j2, reference_j2, rtol=1e-9, atol=1e-9)
    assert np.all(j1[..., 1] == 0.0)


@pytest.mark.parametrize("shape", [(), (5,)])
def test_acceleration_at_one_input_and_input_matrix_about_another(model, params, shape):
    nominal = NominalLongitudinalModel(params)
    state, u_p = _operating_points(model, np.random.default_rng(16), shape)
    u_p = model.interior_input(u_p)
    u_a = model.interior_input(u_p + np.random.default_rng(17).normal(0.0, 0.02, u_p.shape))
    under_test = model
    acceleration, b = under_test.accelerations_and_input_matrix(state, u_p, u_a)
    np.testing.assert_allclose(acceleration, nominal.channel_accelerations(state, u_p),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b, nominal.input_matrix(state, u_a), rtol=1e-9, atol=1e-9)
    same_a, same_b = under_test.accelerations_and_input_matrix(state, u_p)
    np.testing.assert_allclose(same_b, nominal.input_matrix(state, u_p), rtol=1e-9,
                               atol=1e-9)
    np.testing.assert_array_equal(same_a, acceleration)


def test_full_state_places_the_channels(model):
    state = full_state([0.1, -2.0], [0.3, 0.4], [5.0, 6.0])
    assert state[L.LON_PITCH] == 0.1 and state[L.LON_Z] == -2.0
    assert state[L.LON_PITCH_RATE] == 0.3 and state[L.LON_W] == 0.4
    assert state[L.LON_X] == 5.0 and state[L.LON_U] == 6.0
