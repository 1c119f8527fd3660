"""The compiled kernels of the observers and control laws (:mod:`stvtol_common.compiled`).

One scalar row kernel per equation and a rows kernel looping over a batch; the classes of
:mod:`stvtol_control` call the rows kernels for a batch and for one run (a (1, n) view), so a
batch row equals the same run alone bit for bit.

- :mod:`.scalar`: NaN-propagating clip/minimum/sign (NumPy semantics);
- :mod:`.model`: a(x, u), the observers' split, J₁/J₂ and B by central differences on
  ``stvtol_dynamics.kernels.nominal_accelerations``;
- :mod:`.observers`: LESO, LESOF, SCFO updates; :mod:`.esmc`: the ESMC;
- :mod:`.pid`, :mod:`.position_loop`, :mod:`.lateral`, :mod:`.attitude`, :mod:`.allocation`,
  :mod:`.actuators`, :mod:`.prefilter`: the parts of the controller;
- :mod:`.controller`: one controller tick composed of them (two kernels, the Python layer
  checks B and the attitude in between).
"""

from __future__ import annotations


def warm() -> None:
    """Run every kernel once through the classes that call them (one run and a batch, every
    observer kind, both laws, the roll/yaw hold), so the cached specialisations are the ones
    the nodes and the batch loop use."""
    import numpy as np

    from stvtol_control.actuator_model import ActuatorModel
    from stvtol_control.allocation import allocate
    from stvtol_control.controller import ControllerConfig, ControllerInputs, FlightController
    from stvtol_control.esmc import ESMC
    from stvtol_control.lateral import LateralPID, roll_yaw_errors
    from stvtol_control.model import ChannelModel, full_state
    from stvtol_control.observers import ObserverConfig, make_observer
    from stvtol_control.pid import PIDCascade
    from stvtol_control.position_loop import HorizontalPositionLoop
    from stvtol_control.reference import SecondOrderPrefilter
    from stvtol_dynamics.parameters import load_vehicle_parameters

    model = ChannelModel(load_vehicle_parameters())
    state = full_state(model.hover_x1, np.zeros(2))
    model.accelerations(state, model.reference_input)
    model.split(state, model.reference_input)
    model.f_and_jacobians(state)
    model.accelerations_and_input_matrix(state, model.reference_input)
    model.input_matrix(state, model.reference_input)
    model.interior_input(model.reference_input)
    config = ControllerConfig()
    allocate(model.reference_input, None, config.limits)
    x_hat = np.r_[model.hover_x1, 0.0, 0.0]
    ESMC(model, config.esmc).control(x_hat, np.zeros(2), x_hat[:2], x_hat[2:], np.zeros(2),
                                     model.reference_input)
    pid = PIDCascade(config.pid_gains, model.reference_input)
    pid.control(model.hover_x1, np.zeros(2), model.hover_x1, np.zeros(2), np.ones(2), 0.005)
    pid.note_saturation(model.reference_input, model.reference_input)
    HorizontalPositionLoop(config.position, model.trim.pitch).step(0.0, 0.0, 0.0, 0.0, 0.005)
    LateralPID(config.lateral, (1.0, 1.0)).control(np.zeros(2), np.zeros(2), 0.005)
    SecondOrderPrefilter(np.full(2, 4.0), 0.005, np.zeros(2)).step(np.ones(2))
    ActuatorModel(0.02, 0.03, 5.0, 0.005, model.reference_input).step(model.reference_input)
    roll_yaw_errors([0.0, np.sin(0.76), 0.0, np.cos(0.76)])
    for batch in ((), (2,)):
        y = np.broadcast_to(model.hover_x1, batch + (2,))
        u = np.broadcast_to(model.reference_input, batch + (2,))
        for kind in ("leso", "lesof", "scfo"):
            for actuator_model in (False, True):
                observer = make_observer(kind, model, ObserverConfig(
                    actuator_model=actuator_model), batch)
                observer.update(y, u, 0.005)
        zeros = np.zeros(batch + (2,))
        for law in ("esmc", "pid"):
            controller = FlightController(model, ControllerConfig(law=law), batch)
            controller.step(ControllerInputs(
                setpoint=zeros, position=zeros, velocity=zeros,
                pitch=np.full(batch, model.trim.pitch), pitch_rate=np.zeros(batch),
                estimate=np.broadcast_to(np.r_[model.hover_x1, 0.0, 0.0], batch + (4,)),
                disturbance=zeros,
                quaternion=np.broadcast_to([0.0, np.sin(0.76), 0.0, np.cos(0.76)],
                                           batch + (4,)),
                body_rates=np.zeros(batch + (3,)), lateral_position=zeros))
