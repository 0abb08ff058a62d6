"""``bimodal design``: a multi-objective search over what a team can build (issue 25).

A design is an eccentric weight and two rods (and the motor speeds of the two commands);
it is scored at the target gravity by two runs, an ensemble of the vibration command and
one hop, and searched with optuna's NSGA-II. Modules: :mod:`.space` (variables, bounds,
the design TOML), :mod:`.objectives`, :mod:`.search`, :mod:`.outputs`; docs/design.md.

``bimodal.design(...)`` calls :func:`design` (this package is callable, like
``bimodal.sweep``).
"""

from __future__ import annotations

import sys
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .space import CATALOG, OBJECTIVES, DesignSpec, load_design, parse_design, resolve_gravity


@dataclass
class DesignResult:
    """A finished (or stopped) search: every completed design and the Pareto front."""

    spec: DesignSpec
    out: Path
    trials: list[dict[str, Any]]
    pareto: list[dict[str, Any]]
    interrupted: bool
    new_trials: int

    def to_pandas(self, which: str = "pareto"):
        """``pareto`` or ``trials`` as a DataFrame indexed by design."""
        import pandas as pd

        from .outputs import _columns

        if which not in ("pareto", "trials"):
            from bimodal.errors import ConfigError

            raise ConfigError(f"which = {which!r}: choose pareto or trials")
        rows = self.pareto if which == "pareto" else self.trials
        return pd.DataFrame(rows, columns=_columns(rows, self.spec)).set_index("design")


def prepare(body: str | None = None, gravity: float | str | None = None, *, budget: int = 12,
            seed: int = 0, out: str | Path = "design", resume: bool = False,
            design: str | Path | dict | None = None, objectives: Any = None
            ) -> tuple[DesignSpec, Path]:
    """Check every argument (and the output folder) before any work; ConfigError if bad."""
    from bimodal.errors import ConfigError
    from bimodal.util.outputs import check_output

    g, name = resolve_gravity(body, gravity)
    if isinstance(budget, bool) or not isinstance(budget, int) or not 1 <= budget <= 100_000:
        # each design runs simulations and its trial is kept: more is a typo (issue 22, class 7)
        raise ConfigError(f"--budget = {budget!r} is out of range: must be an integer from 1"
                          " to 100000")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"--seed = {seed!r} is out of range: must be an integer >= 0")
    if isinstance(design, dict):
        spec = parse_design(design, gravity=g, body=name, objectives=objectives)
    else:
        spec = load_design(design, gravity=g, body=name, objectives=objectives)
    p = Path(out)
    check_output(p, "--out", directory=True)
    if (p / "study.journal").exists() and not resume:
        raise ConfigError(f"--out {str(p)!r} holds a search already (study.journal): pass"
                          " --resume to continue it, or choose another folder")
    return spec, p


def design(body: str | None = None, gravity: float | str | None = None, *, budget: int = 12,
           seed: int = 0, out: str | Path = "design", resume: bool = False,
           design: str | Path | dict | None = None, objectives: Any = None,
           progress: bool = False) -> DesignResult:
    """Search designs for a target gravity with NSGA-II; write the outputs in ``out``.

    Parameters
    ----------
    body, gravity : str or float
        The target: a body's name (ryugu, itokawa, bennu, 67p) or a gravity in G.
    budget : int
        Completed designs to reach (a resumed search counts the ones it has).
    seed : int
        Seed of the search; the same seed, budget and design file give the same designs.
    out : path
        Output folder (created; its parent must exist): ``study.journal``, ``trials.csv``,
        ``pareto.csv``, ``pareto.nc``, ``designs/*.toml``, ``timing.csv``.
    resume : bool
        Continue the search in ``out``.
    design : path or dict, optional
        A design TOML (or its tables): variables and bounds, objectives, run overrides.
    objectives : list of str or comma-separated str, optional
        Overrides the design file's: vibration_speed, hop_distance, vibration_cot.
    progress : bool
        A progress bar on stderr.
    """
    from .outputs import write_outputs
    from .search import run_search, wall_times

    spec, p = prepare(body, gravity, budget=budget, seed=seed, out=out, resume=resume,
                      design=design, objectives=objectives)
    p.mkdir(exist_ok=True)

    def save(rows, study):
        write_outputs(p, rows, spec, seed, wall_times(study))

    state = run_search(spec, budget=budget, seed=seed, out=p, resume=resume,
                       progress=progress, on_trial=save)
    # once more: a resume with nothing left to run still writes them
    front = write_outputs(p, state.rows, spec, seed, state.times)
    return DesignResult(spec, p, state.rows, front, state.interrupted, state.new_trials)


class _CallableModule(types.ModuleType):
    """``bimodal.design(...)`` calls :func:`design` although ``bimodal.design`` is this
    package (like ``bimodal.sweep``)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return design(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

__all__ = ["CATALOG", "OBJECTIVES", "DesignResult", "DesignSpec", "design", "load_design",
           "parse_design", "prepare", "resolve_gravity"]
