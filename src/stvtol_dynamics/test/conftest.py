import numpy as np
import pytest

from stvtol_dynamics.parameters import load_vehicle_parameters
from stvtol_dynamics.trim import hover_trim


@pytest.fixture(scope="session")
def params():
    return load_vehicle_parameters()


@pytest.fixture(scope="session")
def still_air_trim(params):
    return hover_trim(params)


@pytest.fixture
def zeros3():
    return np.zeros(3)
