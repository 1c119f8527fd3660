"""The compiled kernels of the observers and control laws (:mod:`stvtol_common.compiled`).

One scalar row kernel per equation and a rows kernel looping over a batch; the classes of
:mod:`stvtol_control` call the rows kernels for a batch and for one run (a (1, n) view), so a
batch row equals the same run alone bit for bit.

- :mod:`.scalar`: NaN-propagating clip/minimum/sign (NumPy semantics);
- :mod:`.model`: a(x, u), the observers' split, J₁/J₂ and B by central differences on
  ``stvtol_dynamics.kernels.nominal_accelerations``;
- :mod:`.observers`: LESO, LESOF, SCFO updates; :mod:`.esmc`: the ESMC;
- :mod:`.pid`, :mod:`.position_loop`, :mod:`.lateral`, :mod:`.allocation`,
  :mod:`.actuators`, :mod:`.prefilter`: the rest of the controller.
"""

from __future__ import annotations


def warm() -> None:
    """Run every kernel once through the classes that call them (one run and a batch, every
    observer kind, both laws, the roll/yaw hold), so the cached specialisations are the ones
    the nodes and the batch loop use."""
    import numpy as np

    from stvtol_control.allocation import allocate
    from stvtol_control.controller import ControllerConfig, ControllerInputs, FlightController
    from stvtol_control.model import ChannelModel, full_state
    from stvtol_control.observers import ObserverConfig, make_observer
    from stvtol_dynamics.parameters import load_vehicle_parameters

    model = ChannelModel(load_vehicle_parameters())
    state = full_state(model.hover_x1, np.zeros(2))
    model.accelerations(state, model.reference_input)
    model.split(state, model.reference_input)
    model.f_and_jacobians(state)
    model.accelerations_and_input_matrix(state, model.reference_input)
    model.input_matrix(state, model.reference_input)
    model.interior_input(model.reference_input)
    allocate(model.reference_input, None, ControllerConfig().limits)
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
