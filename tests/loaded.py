"""Time limits that allow for a loaded machine (issue 21): a test that bounds how long
something takes multiplies its bound by :func:`load_slack`, so a run beside other busy
jobs does not fail where an idle machine is fast."""

from __future__ import annotations

import os


def load_slack() -> float:
    """The 1-minute load average per core, at least 1: how many times longer CPU-bound work
    takes now than on an idle machine (about)."""
    return max(1.0, os.getloadavg()[0] / (os.cpu_count() or 1))
