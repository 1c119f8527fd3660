"""The batch setup refuses a graph whose controller reads an observer that is not there
(docs/faults.md), naming what is missing; with the bridge's w the PID needs none."""

from __future__ import annotations

import pytest

from stvtol_bringup.scenario import SEED_OFFSETS
from stvtol_campaign.nodeconfig import BatchSetupError, loop_setup
from stvtol_campaign.planning import make_plan
from stvtol_dynamics.parameters import load_vehicle_parameters


def _without_observer(controller: str, **controller_values: object) -> dict:
    plan = make_plan("paper_fawg_hover", controller, "scfo", 0, {}, duration_s=1.0)
    parameters = {name: dict(values) for name, values in plan.parameters.items()}
    parameters.pop("observer")
    parameters["controller"].update(controller_values)
    return parameters


@pytest.mark.parametrize("controller, message", [
    ("ssmc", "law esmc needs an observer node"),
    ("pid", "pid_vertical_rate observer needs an observer node"),
])
def test_a_law_reading_the_observer_is_refused_without_one(controller, message):
    vehicle = load_vehicle_parameters()
    with pytest.raises(BatchSetupError, match=message):
        loop_setup(_without_observer(controller), vehicle, vehicle, SEED_OFFSETS)


def test_the_pid_on_the_bridges_w_needs_no_observer():
    vehicle = load_vehicle_parameters()
    setup = loop_setup(_without_observer("pid", pid_vertical_rate="odometry"), vehicle, vehicle,
                       SEED_OFFSETS)
    assert setup.observer is None and setup.controller.pid_vertical_rate == "odometry"
