"""The loop shaping both laws apply (docs/design.md §8): actuator lead, thrust-vector
feed-forward, the ESMC's disturbance low-pass and its gyro q, the PID's ŵ.

Each rule is checked against a controller with the rule off, from the same state and inputs,
and against the formula it implements; the plant's own equations give the feed-forward gain.
"""

from __future__ import annotations

import numpy as np
import pytest

from stvtol_control.controller import (
    ControllerConfig,
    ControllerInputs,
    FlightController,
    actuator_lead,
)
from stvtol_control.esmc import EsmcGains
from stvtol_control.model import ChannelModel
from stvtol_dynamics.longitudinal import longitudinal_accelerations

DT = 0.005
#: A tilted operating point: 30° of tilt from the still-air trim, off its references.
PITCH = np.radians(60.0)


def _controller(model: ChannelModel, **config: object) -> FlightController:
    controller = FlightController(model, ControllerConfig(dt=DT, **config))
    controller.reset([0.0, -1.0], PITCH, command=model.trim.command(),
                     tilt=model.trim.pitch - PITCH)
    return controller


def _inputs(model: ChannelModel, **changes: object) -> ControllerInputs:
    values: dict[str, object] = dict(
        setpoint=[0.0, -1.0], position=[0.02, -0.99], velocity=[0.05, -0.03], pitch=PITCH,
        pitch_rate=0.1, estimate=[PITCH + 0.01, -0.99, 0.12, -0.03],
        disturbance=[0.5, -0.3])
    values.update(changes)
    return ControllerInputs(**values)


def test_actuator_lead_makes_the_modelled_actuator_a_tau_f_lag(model, params):
    lead = _controller(model, actuator_lead_time=0.01)
    plain = _controller(model, actuator_lead_time=0.0)
    start = lead.actuators.state.copy()
    law = plain.step(_inputs(model)).longitudinal_unsaturated
    led = lead.step(_inputs(model)).longitudinal_unsaturated
    gains = np.array([actuator_lead(params.servo_time_constant, 0.01, DT),
                      actuator_lead(params.motor_time_constant, 0.01, DT)])
    np.testing.assert_allclose(gains, [(1 - np.exp(-0.5)) / (1 - np.exp(-DT / tau)) for tau in
                                       (params.servo_time_constant,
                                        params.motor_time_constant)])
    np.testing.assert_allclose(led, start + gains * (law - start), rtol=1e-12, atol=1e-12)
    # The modelled motor (no rate limit) then moved as a 10 ms lag would toward the law's output.
    moved = lead.actuators.state - start
    np.testing.assert_allclose(moved[1], (1 - np.exp(-DT / 0.01)) * (law[1] - start[1]),
                               rtol=1e-9)
    assert actuator_lead(0.02, 0.0, DT) == 1.0 and actuator_lead(0.0, 0.01, DT) == 1.0


def test_thrust_feedforward_tilts_against_the_throttles_horizontal_push(model, params):
    on = _controller(model, thrust_feedforward=True)
    off = _controller(model, thrust_feedforward=False)
    sigma_a = on.actuators.state[1]
    on.shaping[2] = off.shaping[2] = sigma_a - 0.05  # the throttle rose by 0.05 recently
    omega_x = ControllerConfig().position.k_i ** (1.0 / 3.0)
    washed = sigma_a + (on.shaping[2] - sigma_a) * np.exp(-omega_x * DT)
    theta_on = on.step(_inputs(model, velocity=[0.0, 0.0])).pitch_command
    theta_off = off.step(_inputs(model, velocity=[0.0, 0.0])).pitch_command
    # k = (∂u̇/∂σ_T)/g of the plant's equations in still air at (θ, u_p), two motors.
    d, s = model.trim.deflection, model.trim.throttle
    h = 1e-4
    thrust = [(s + e) * params.max_thrust_per_unit for e in (h, -h)]
    up, down = (longitudinal_accelerations(0.0, 0.0, PITCH, 0.0, t, t, d, d, 0.0, 0.0, params)[0]
                for t in thrust)
    k = (up - down) / (2 * h) / params.gravity
    assert k > 0.5  # tilted toward +x, more thrust pushes toward +x: tilt back (θ_d up)
    np.testing.assert_allclose(theta_on - theta_off, k * (sigma_a - washed), rtol=1e-5)
    assert on.shaping[2] == pytest.approx(washed, rel=1e-12)


def test_esmc_compensates_the_external_disturbance_through_its_low_pass(model):
    ratio = EsmcGains().disturbance_ratio
    filtered = _controller(model)
    raw = _controller(model, esmc=EsmcGains(disturbance_ratio=0.0))
    lam = np.asarray(EsmcGains().lam)
    decay = np.exp(-ratio * lam * DT)
    # u_a = u_p (the actuators at rest): the published d̂ is all external.
    d_hat = np.array([0.5, -0.3])
    out = filtered.step(_inputs(model, disturbance=d_hat)).longitudinal_unsaturated
    expected_state = d_hat * (1 - decay)  # from 0 toward d̂, one tick
    np.testing.assert_allclose(filtered.shaping[:2], expected_state, rtol=1e-9, atol=1e-12)
    same = raw.step(_inputs(model, disturbance=expected_state)).longitudinal_unsaturated
    np.testing.assert_allclose(out, same, rtol=1e-12, atol=1e-12)
    # Held, the compensation converges to d̂ (integral action), less the modelled lag part Δa
    # of the commands that still move the actuators (≈ 0.2 % here).
    for _ in range(int(10.0 / (ratio * lam[1] * DT))):
        filtered.step(_inputs(model, disturbance=d_hat))
    np.testing.assert_allclose(filtered.shaping[:2], d_hat, rtol=1e-2)


def test_esmc_takes_the_gyro_q_or_the_estimate(model):
    measured = _controller(model, esmc=EsmcGains(pitch_rate="measured"))
    estimated = _controller(model, esmc=EsmcGains(pitch_rate="estimate"))
    a = measured.step(_inputs(model, pitch_rate=0.3)).longitudinal_unsaturated
    b = estimated.step(_inputs(model, estimate=[PITCH + 0.01, -0.99, 0.3, -0.03])
                       ).longitudinal_unsaturated
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    c = _controller(model, esmc=EsmcGains(pitch_rate="measured")).step(
        _inputs(model, pitch_rate=0.0)).longitudinal_unsaturated
    assert abs(c[0] - a[0]) > 1e-4  # q moved the deflection


def test_pid_altitude_derivative_from_the_observer(model):
    pid = dict(law="pid", thrust_feedforward=False, actuator_lead_time=0.0)
    first = _controller(model, **pid)
    second = _controller(model, **pid)
    dw = 0.02
    gain = first._pid_input_gain(_inputs(model))[1]  # b₁₁ at (x, u_p) before the step
    a = first.step(_inputs(model)).longitudinal_unsaturated
    b = second.step(_inputs(model, estimate=[PITCH + 0.01, -0.99, 0.12, -0.03 + dw])
                    ).longitudinal_unsaturated
    # σ_T = σ₀ + (… + k_d (ẇ_r − ŵ))/b₁₁: only the derivative term moved.
    kd = first.config.pid_gains.kd[1]
    assert b[1] - a[1] == pytest.approx(-kd * dw / gain, rel=1e-9)
    assert b[0] == a[0]
    with pytest.raises(ValueError, match="observer estimate"):
        _controller(model, **pid).step(_inputs(model, estimate=None))
    # the bridge's w instead: no estimate needed
    _controller(model, pid_vertical_rate="odometry", **pid).step(_inputs(model, estimate=None))


@pytest.mark.parametrize("changes, message", [
    (dict(actuator_lead_time=-0.01), "lead time"),
    (dict(actuator_lead_time=0.01, actuator_model=False), "actuator model"),
    (dict(pid_vertical_rate="gps"), "vertical rate"),
])
def test_bad_controller_settings_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        ControllerConfig(**changes)


@pytest.mark.parametrize("changes, message", [
    (dict(pitch_rate="optical"), "pitch rate"),
    (dict(disturbance_ratio=-1.0), "disturbance ratio"),
    (dict(integral_ratio=0.0), "integral ratio"),
])
def test_bad_esmc_settings_are_refused(changes, message):
    with pytest.raises(ValueError, match=message):
        EsmcGains(**changes)
