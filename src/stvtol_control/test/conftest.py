import pytest

from stvtol_control.model import ChannelModel
from stvtol_dynamics.parameters import load_vehicle_parameters


@pytest.fixture(scope="session")
def params():
    return load_vehicle_parameters()


@pytest.fixture(scope="session")
def model(params):
    return ChannelModel(params)
