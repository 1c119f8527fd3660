"""The compiled plant against references that share no code with it (docs/design.md §5).

- a NumPy transcription of the equations written here from the φ-theory matrices (Lustosa
  2019: Φ^(fv), Φ^(mv) = B⁻¹[Δr e_x]ₓΦ^(fv), Φ^(fω) = Φ^(mv)ᵀ, Φ^(mω); wash −½(S_wet/S_p)Φ^(fv)Tᵢ
  at rᵢ = (Δr, ∓y_p, 0)), rigid-body Newton–Euler with ``scipy.spatial.transform.Rotation``,
  ``numpy.cross`` and ``numpy.linalg.solve``, and the raw parameters (derived quantities
  recomputed here);
- closed forms: free fall in vacuum with an initial velocity;
- the hover trim's residual of the full state derivative;
- the linearisation against ``scipy.differentiate.jacobian`` of the transcription.
"""

import math

import numpy as np
import pytest
from scipy.differentiate import jacobian
from scipy.spatial.transform import Rotation

from stvtol_dynamics import layout as L
from stvtol_dynamics.linearization import linearize
from stvtol_dynamics.longitudinal import LongitudinalModel
from stvtol_dynamics.simulator import PlantSimulator
from stvtol_dynamics.six_dof import SixDofModel
from stvtol_dynamics.trim import hover_trim


def _rigid_body_reference(p, rotation, velocity, rates, actuators, command, wind, lumped):
    """(v̇ NED, ω̇ body, actuator rates) of the 6-DOF equations, vectors in NumPy."""
    thrust, deflection = actuators[:2], actuators[2:]
    eta_weight = p.rotational_speed_weight
    half_rho_s = 0.5 * p.air_density * p.wing_area
    offset = -p.static_margin * p.mean_chord
    disk = math.pi * p.propeller_diameter**2 / 4.0
    washed = min(p.propeller_diameter * p.mean_chord, 0.5 * p.wing_area)
    wash_factor = 0.0 if p.air_density == 0.0 else 0.5 * washed / disk
    b_matrix = np.diag([p.wing_span, p.mean_chord, p.wing_span])
    phi_fv = np.diag([p.drag_coefficient_zero, p.side_force_coefficient,
                      p.broadside_drag_coefficient])
    offset_cross = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -offset], [0.0, offset, 0.0]])
    phi_mv = np.linalg.inv(b_matrix) @ offset_cross @ phi_fv
    phi_fw = phi_mv.T
    phi_mw = np.diag([p.roll_damping_coefficient, p.pitch_damping_coefficient,
                      p.yaw_damping_coefficient])

    air = rotation.T @ (velocity - wind)
    b_omega = b_matrix @ rates
    eta = math.sqrt(air @ air + eta_weight * (b_omega @ b_omega))
    force = -half_rho_s * eta * (phi_fv @ air + phi_fw @ b_omega)
    moment = -half_rho_s * eta * b_matrix @ (phi_mv @ air + phi_mw @ b_omega)
    torque_per_thrust = p.torque_coefficient * p.propeller_diameter / p.thrust_coefficient
    for i, side in enumerate((-1.0, 1.0)):  # left at −y, right at +y
        axis = np.array([math.cos(deflection[i]), 0.0, -math.sin(deflection[i])])
        thrust_force = thrust[i] * axis
        wash = -wash_factor * phi_fv @ thrust_force
        force = force + thrust_force + wash
        moment = moment + np.cross([p.thrust_arm, side * p.propeller_lateral_arm, 0.0],
                                   thrust_force)
        moment = moment + np.cross([offset, side * p.propeller_lateral_arm, 0.0], wash)
        moment = moment + side * torque_per_thrust * thrust[i] * axis  # left −Q, right +Q
    acceleration = rotation @ force / p.mass + np.array(
        [lumped[L.D_U], 0.0, p.gravity + lumped[L.D_W]])
    inertia = np.diag([p.inertia_xx, p.inertia_yy, p.inertia_zz])
    angular = np.linalg.solve(inertia, moment - np.cross(rates, inertia @ rates))
    angular[1] += lumped[L.D_Q]
    target_thrust = np.clip(command[2:], 0.0, 1.0) * p.max_thrust_per_unit
    limit = p.servo_max_deflection
    servo = np.clip((np.clip(command[:2], -limit, limit) - deflection) / p.servo_time_constant,
                    -p.servo_max_rate, p.servo_max_rate)
    actuator_rates = np.concatenate([(target_thrust - thrust) / p.motor_time_constant, servo])
    return acceleration, angular, actuator_rates


def reference_six_dof(p, state, command, wind, lumped):
    """ẋ of the 6-DOF state by the transcription."""
    quaternion = state[6:10]
    rates = state[10:13]
    # The model's R(q) writes the identity as 1 (not |q|²): off the unit sphere (which the
    # linearisation's differences visit) it is I + |q|²(R(q/|q|) − I).
    rotation = np.eye(3) + (quaternion @ quaternion) * (
        Rotation.from_quat(quaternion).as_matrix() - np.eye(3))
    acceleration, angular, actuator_rates = _rigid_body_reference(
        p, rotation, state[3:6], rates, state[13:], command, wind, lumped)
    vector, scalar = quaternion[:3], quaternion[3]
    quaternion_rate = 0.5 * np.concatenate([scalar * rates + np.cross(vector, rates),
                                            [-vector @ rates]])
    return np.concatenate([state[3:6], acceleration, quaternion_rate, angular, actuator_rates])


def reference_three_dof(p, state, command, wind, lumped):
    """ẋ of the 3-DOF state: the 6-DOF transcription in the x–z plane (pitch about body y)."""
    x, z, u, w, pitch, q = state[:6]
    acceleration, angular, actuator_rates = _rigid_body_reference(
        p, Rotation.from_euler("y", pitch).as_matrix(), np.array([u, 0.0, w]),
        np.array([0.0, q, 0.0]), state[6:], command, wind, lumped)
    return np.concatenate([[u, w, acceleration[0], acceleration[2], q, angular[1]],
                           actuator_rates])


def _random_state(rng, model):
    lon = np.array([rng.uniform(-2, 2), rng.uniform(-2, 0), rng.uniform(-4, 4),
                    rng.uniform(-4, 4), rng.uniform(0.3, 2.8), rng.uniform(-3, 3)])
    actuators = np.concatenate([rng.uniform(0.0, 3.0, 2), rng.uniform(-0.5, 0.5, 2)])
    state = model.make_state(lon, actuators)
    if isinstance(model, SixDofModel):  # lateral motion and a general attitude
        state[[1, 4]] = rng.uniform(-2, 2, 2)
        state[6:10] = Rotation.random(random_state=rng).as_quat()
        state[10:13] = rng.uniform(-3, 3, 3)
    command = np.concatenate([rng.uniform(-0.7, 0.7, 2), rng.uniform(-0.1, 1.1, 2)])
    wind = np.array([rng.uniform(-8, 8), rng.uniform(-2, 2), rng.uniform(-2, 2)])
    lumped = rng.normal(0.0, 1.0, 3)
    return state, command, wind, lumped


REFERENCES = {LongitudinalModel: reference_three_dof, SixDofModel: reference_six_dof}


@pytest.mark.parametrize("model_class", [LongitudinalModel, SixDofModel])
def test_derivative_equals_the_reference_transcription(params, model_class):
    model, reference = model_class(params), REFERENCES[model_class]
    rng = np.random.default_rng(41)
    for _ in range(100):
        state, command, wind, lumped = _random_state(rng, model)
        if model_class is LongitudinalModel:
            wind[1] = 0.0  # the 3-DOF model ignores lateral wind
        np.testing.assert_allclose(model.derivative(state, command, wind, lumped),
                                   reference(params, state, command, wind, lumped),
                                   rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("model", ["3dof", "6dof"])
def test_free_fall_in_vacuum_with_initial_velocity_is_the_parabola(params, model, zeros3):
    """No air, no thrust, q = 0: x = x₀ + u₀t, z = z₀ + w₀t + ½gt² (RK4 exact on a quadratic)."""
    vacuum = params.scaled(air_density=0.0)
    sim = PlantSimulator(vacuum, model, control_period=0.01, physics_substeps=3)
    x0, z0, u0, w0 = 0.5, -2.0, 1.5, -3.0
    sim.reset([x0, z0, u0, w0, 0.7, 0.0], [0.0, 0.0, 0.1, -0.1])
    for _ in range(80):
        sim.step(np.array([0.1, -0.1, 0.0, 0.0]), zeros3, zeros3)
    t = 0.8
    truth = sim.ground_truth()
    g = vacuum.gravity
    np.testing.assert_allclose(truth.position, [x0 + u0 * t, 0.0, z0 + w0 * t + 0.5 * g * t * t],
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(truth.velocity_ned, [u0, 0.0, w0 + g * t], rtol=1e-12,
                               atol=1e-12)
    assert truth.longitudinal[L.LON_PITCH] == pytest.approx(0.7, abs=1e-12)


@pytest.mark.parametrize("model_class", [LongitudinalModel, SixDofModel])
@pytest.mark.parametrize("wind_speed", [0.0, 4.0])
def test_full_state_derivative_vanishes_at_the_hover_trim(params, model_class, wind_speed):
    """At ``hover_trim`` every entry of ẋ (rigid body and actuators) is ≈ 0, by the model and
    by the transcription."""
    wind = np.array([-wind_speed, 0.0, 0.0])
    trim = hover_trim(params, tuple(wind))
    model = model_class(params)
    state = model.make_state(trim.longitudinal_state(), trim.actuator_state(params))
    zeros = np.zeros(3)
    np.testing.assert_allclose(model.derivative(state, trim.command(), wind, zeros), 0.0,
                               atol=1e-9)
    np.testing.assert_allclose(REFERENCES[model_class](params, state, trim.command(), wind,
                                                       zeros), 0.0, atol=1e-9)


@pytest.mark.parametrize("model_class", [LongitudinalModel, SixDofModel])
def test_linearization_equals_scipy_jacobian_of_the_transcription(params, model_class):
    trim = hover_trim(params, (-3.0, 0.0, 0.0))
    model, reference = model_class(params), REFERENCES[model_class]
    lon = trim.longitudinal_state() + np.array([0.1, -0.2, 0.8, -0.3, 0.05, 0.4])
    state = model.make_state(lon, trim.actuator_state(params) * np.array([0.9, 1.1, 1, 1]))
    command = trim.command() + np.array([0.02, -0.01, 0.05, 0.03])
    wind, lumped = np.array([-3.0, 0.0, 0.0]), np.zeros(3)

    def columns(f):
        def vectorised(values):
            flat = values.reshape(values.shape[0], -1)
            return np.stack([f(flat[:, k]) for k in range(flat.shape[1])], axis=-1).reshape(
                (-1,) + values.shape[1:])
        return vectorised

    a_ref = jacobian(columns(lambda x: reference(params, x, command, wind, lumped)), state,
                     initial_step=1e-3).df
    b_ref = jacobian(columns(lambda u: reference(params, state, u, wind, lumped)), command,
                     initial_step=1e-3).df
    a, b = linearize(model, state, command, wind, lumped)
    np.testing.assert_allclose(a, a_ref, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(b, b_ref, rtol=1e-7, atol=1e-7)
