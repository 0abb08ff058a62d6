import pytest

from bimodal.params import vibration_preset


@pytest.fixture(scope="session")
def vib():
    """Vibration preset, F_Md = 0.219 N (Sec. 3.1.1)."""
    return vibration_preset(0.219)
