import pytest

from pneumatic_gym import ActuatorParams


@pytest.fixture
def params() -> ActuatorParams:
    """A fixed, physically plausible parameter set (not the calibrated preset, which may
    be regenerated): tests that need the paper preset ask for it explicitly."""
    return ActuatorParams()
