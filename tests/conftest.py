import pytest

from verifier.vehicle import load_vehicle


@pytest.fixture(scope="session")
def vehicle():
    return load_vehicle()


@pytest.fixture(scope="session")
def v(vehicle):
    """The nominal vehicle, under the short name of the FMU tests' equations."""
    return vehicle
