"""The control view of the nominal model: the one-run model's float rows and the reduced
differences give what the vectorised nominal model gives (docs/design.md §7, §8)."""

from __future__ import annotations

import numpy as np
import pytest

from stvtol_control.model import ChannelModel, OneRunChannelModel, full_state
from stvtol_dynamics import layout as L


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


@pytest.fixture(scope="module")
def one_run(params):
    return OneRunChannelModel(params)


@pytest.mark.parametrize("shape", [(), (2,), (3, 4)])
def test_one_run_rows_on_floats_equal_the_vectorised_nominal_model(model, one_run, shape):
    state, inputs = _operating_points(model, np.random.default_rng(11), shape)
    expected = model.accelerations(state, inputs)
    got = one_run.accelerations(state, inputs)
    assert got.shape == shape + (2,)
    # The math and numpy transcendental functions may differ in the last bit.
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)


def test_one_run_rows_broadcast_and_pass_nan_through(model, one_run):
    state, inputs = _operating_points(model, np.random.default_rng(12), (3,))
    got = one_run.accelerations(state[0], inputs)  # one state, three inputs
    np.testing.assert_allclose(got, model.accelerations(state[0], inputs), rtol=1e-12,
                               atol=1e-12)
    inputs[1, 1] = np.nan
    assert np.isnan(one_run.accelerations(state, inputs)[1]).all()
    assert np.isfinite(one_run.accelerations(state, inputs)[[0, 2]]).all()


def test_the_nominal_model_has_no_altitude_term(model):
    """What lets f_and_jacobians skip the z differences (∂f/∂z ≡ 0)."""
    state, inputs = _operating_points(model, np.random.default_rng(13), (20,))
    moved = state.copy()
    moved[..., L.LON_Z] += np.random.default_rng(14).normal(0.0, 50.0, 20)
    np.testing.assert_array_equal(model.nominal.channel_accelerations(moved, inputs),
                                  model.nominal.channel_accelerations(state, inputs))


@pytest.mark.parametrize("one_run_model", [False, True])
@pytest.mark.parametrize("shape", [(), (6,)])
def test_f_and_jacobians_equal_central_differences_over_theta_z_q_w(model, one_run, shape,
                                                                    one_run_model):
    state, _ = _operating_points(model, np.random.default_rng(15), shape)
    f, j1, j2 = (one_run if one_run_model else model).f_and_jacobians(state)
    reference_j1, reference_j2 = model.nominal.state_jacobians(state, model.reference_input)
    np.testing.assert_allclose(f, model.nominal.channel_accelerations(state,
                                                                      model.reference_input),
                               rtol=1e-12, atol=1e-12)
    # Last-bit differences of the values divided by 2·step (≥ 2e-6): ≤ 1e-9.
    np.testing.assert_allclose(j1, reference_j1, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(j2, reference_j2, rtol=1e-9, atol=1e-9)
    assert np.all(j1[..., 1] == 0.0)


@pytest.mark.parametrize("one_run_model", [False, True])
@pytest.mark.parametrize("shape", [(), (5,)])
def test_acceleration_at_one_input_and_input_matrix_about_another(model, one_run, shape,
                                                                  one_run_model):
    state, u_p = _operating_points(model, np.random.default_rng(16), shape)
    u_p = model.interior_input(u_p)
    u_a = model.interior_input(u_p + np.random.default_rng(17).normal(0.0, 0.02, u_p.shape))
    under_test = one_run if one_run_model else model
    acceleration, b = under_test.accelerations_and_input_matrix(state, u_p, u_a)
    np.testing.assert_allclose(acceleration, model.nominal.channel_accelerations(state, u_p),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(b, model.nominal.input_matrix(state, u_a), rtol=1e-9, atol=1e-9)
    same_a, same_b = under_test.accelerations_and_input_matrix(state, u_p)
    np.testing.assert_allclose(same_b, model.nominal.input_matrix(state, u_p), rtol=1e-9,
                               atol=1e-9)
    np.testing.assert_array_equal(same_a, acceleration)


def test_full_state_places_the_channels(model):
    state = full_state([0.1, -2.0], [0.3, 0.4], [5.0, 6.0])
    assert state[L.LON_PITCH] == 0.1 and state[L.LON_Z] == -2.0
    assert state[L.LON_PITCH_RATE] == 0.3 and state[L.LON_W] == 0.4
    assert state[L.LON_X] == 5.0 and state[L.LON_U] == 6.0
