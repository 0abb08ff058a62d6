"""The paper's stated numbers, each held against ours with a stated tolerance."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .paper import CLAIMS


@dataclass(frozen=True)
class Claim:
    """One number or statement of the paper, our value, and whether it holds."""

    figure: str
    statement: str
    paper: str
    ours: str
    tolerance: str
    passed: bool
    basis: str = ""
    """``simulation`` or ``experiment``: whose result the paper states (empty: not said)."""

    def to_dict(self) -> dict[str, object]:
        return {"figure": self.figure, "statement": self.statement, "paper": self.paper,
                "ours": self.ours, "tolerance": self.tolerance, "passed": self.passed,
                "basis": self.basis}


def r_squared(x, y) -> float:
    """Coefficient of determination of a straight-line fit."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if len(x) < 3 or not np.all(np.isfinite(y)):
        return float("nan")
    fit = np.polyfit(x, y, 1)
    ss_res = float(((y - np.polyval(fit, x)) ** 2).sum())
    ss_tot = float(((y - y.mean()) ** 2).sum())
    return 1.0 - ss_res / ss_tot if ss_tot > 0 else float("nan")


def check(key: str, value: float, ours: str) -> Claim:
    """The paper's claim ``key`` (:data:`~bimodal.analysis.paper.CLAIMS`) against ``value``."""
    c = CLAIMS[key]
    return Claim(c.source, c.statement, c.paper, ours, c.band, c.holds(value), c.basis)
