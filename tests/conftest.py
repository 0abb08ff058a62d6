import pytest

from bimodal.model.params import vibration_preset


@pytest.fixture(scope="session")
def vib():
    """Vibration preset, F_Md = 0.219 N (Sec. 3.1.1)."""
    return vibration_preset(0.219)


CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update",
                  "--disable-sync"]
CHROMIUM_HINT = ("headless Chromium is needed: on Debian or Ubuntu 'apt-get install chromium'"
                 " (.ci/run does this), or put a chromium or chromium-browser on PATH")


@pytest.fixture(scope="session")
def chromium():
    """Path of a Chromium; skips the test without one, except under CI=1 (then it fails)."""
    import os
    import shutil

    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        if os.environ.get("CI"):
            pytest.fail(f"chromium is not installed; {CHROMIUM_HINT}")
        pytest.skip(f"chromium is not installed; {CHROMIUM_HINT}")
    return browser
