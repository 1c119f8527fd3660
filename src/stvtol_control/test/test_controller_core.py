"""FlightController.step's prepared kernel calls (argument tuples, input buffers, compiled entry
points kept between ticks): the same bits as preparing every tick afresh, through resets, law
switches, copies, replaced state arrays and changing optional inputs."""

import copy

import numpy as np
import pytest

from stvtol_control.controller import (
    _PREPARED,
    ControllerConfig,
    ControllerInputs,
    ControllerOutput,
    FlightController,
)

FIELDS = ("command", "reference", "sliding", "saturated", "longitudinal_unsaturated",
          "lateral_reference", "lateral_limited", "pitch_command")


def _inputs(model, rng, batch, tick):
    kwargs = {}
    if (tick // 5) % 2:  # the roll/yaw hold on some ticks, with and without y_d
        angle = 0.76 + rng.normal(0.0, 0.05, batch)
        q = np.stack([rng.normal(0.0, 0.02, batch), np.sin(angle), rng.normal(0.0, 0.02, batch),
                      np.cos(angle)], axis=-1)
        kwargs = dict(quaternion=q / np.linalg.norm(q, axis=-1, keepdims=True),
                      body_rates=rng.normal(0.0, 0.1, batch + (3,)),
                      lateral_position=rng.normal(0.0, 0.3, batch + (2,)) if tick % 3 else None,
                      lateral_setpoint=rng.normal(0.0, 0.5, batch) if tick % 2 else None)
    return ControllerInputs(
        setpoint=np.array([1.0, -1.0]) + rng.normal(0.0, 0.1, batch + (2,)),
        position=rng.normal(0.0, 0.3, batch + (2,)), velocity=rng.normal(0.0, 0.3, batch + (2,)),
        pitch=model.trim.pitch + rng.normal(0.0, 0.05, batch),
        pitch_rate=rng.normal(0.0, 0.2, batch),
        estimate=np.r_[model.hover_x1, 0.0, 0.0] + rng.normal(0.0, 0.05, batch + (4,)),
        disturbance=rng.normal(0.0, 0.5, batch + (2,)), **kwargs)


def _run(model, batch, afresh):
    rng = np.random.default_rng(7)
    core = FlightController(model, ControllerConfig(pid_vertical_rate="odometry"), batch)
    core.reset(np.zeros(2), model.trim.pitch)
    outputs = []
    for tick in range(40):
        inputs = _inputs(model, rng, batch, tick)
        if tick == 12:
            core.reset(np.ones(2), model.trim.pitch, command=[0.01, 0.02, 0.5, 0.52], tilt=0.01)
        if tick in (18, 30):
            core.set_law("pid" if core.law == "esmc" else "esmc", inputs)
        if 18 <= tick < 30 and tick % 2:
            inputs = ControllerInputs(**{**vars(inputs), "estimate": None, "disturbance": None})
        if tick == 22:
            core = copy.deepcopy(core)
        if tick == 25:
            core.pid.integral = np.asfortranarray(np.full(batch + (2,), 0.1))
        if tick == 27:
            core.shaping[...] = 0.05  # in place, as the envelope writes its states
        if afresh:
            _PREPARED.pop(core, None)
        pitch_command = rng.normal(0.7, 0.05, batch) if tick % 7 == 3 else None
        output = core.step(inputs, integrate=tick % 9 != 5, pitch_command=pitch_command)
        outputs.append((output, core.previous_input.copy(), core.actuators.state.copy()))
    return outputs


@pytest.mark.parametrize("batch", [(), (3,), (2, 2)])
def test_prepared_calls_give_the_bits_of_calls_prepared_every_tick(model, batch):
    kept, afresh = _run(model, batch, False), _run(model, batch, True)
    for (a, a_prev, a_act), (b, b_prev, b_act) in zip(kept, afresh, strict=True):
        assert isinstance(a, ControllerOutput)
        for name in FIELDS:
            x, y = getattr(a, name), getattr(b, name)
            assert (x is None) == (y is None), name
            if x is not None:
                assert x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes()
        assert a_prev.tobytes() == b_prev.tobytes() and a_act.tobytes() == b_act.tobytes()


def test_step_writes_the_saturated_input_into_previous_input_in_place(model):
    core = FlightController(model, ControllerConfig())
    core.reset(np.zeros(2), model.trim.pitch)
    previous = core.previous_input
    rng = np.random.default_rng(3)
    for _ in range(3):
        output = core.step(_inputs(model, rng, (), 0))
        assert core.previous_input is previous
        command = output.command
        np.testing.assert_array_equal(previous, [0.5 * (command[0] + command[1]),
                                                 0.5 * (command[2] + command[3])])
