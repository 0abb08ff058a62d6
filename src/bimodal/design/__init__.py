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

    def plot(self, kind: str = "front", out: str | Path | None = None, dpi: int = 130) -> Any:
        """The report's figure: ``front`` (every pair of objectives, the Pareto front marked)
        or ``variables`` (each objective against each variable); saved to ``out`` if given.
        Returns the matplotlib Figure."""
        from .report import plot_design

        if out is not None:
            from bimodal.util.outputs import FIGURE_SUFFIXES, check_output

            check_output(out, "out", FIGURE_SUFFIXES)
        fig = plot_design(self.trials, self.pareto, self.spec, kind)
        if out is not None:
            from bimodal.util.outputs import save_figure

            save_figure(fig, out, dpi=dpi)
        return fig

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
            design: str | Path | dict | None = None, objectives: Any = None,
            perturb: dict[str, float] | None = None, draws: int | None = None,
            terrain: str | Path | None = None, executor: Any = "process",
            max_workers: int | None = None, scheduler: str | None = None, maps: int = 0,
            margin: float | None = None) -> tuple[DesignSpec, Path]:
    """Check every argument (and the output folder) before any work; ConfigError if bad."""
    from bimodal.errors import ConfigError
    from bimodal.sweep.executors import check_executor
    from bimodal.util.outputs import check_output

    if isinstance(executor, str):
        check_executor(executor, max_workers, scheduler)

    g, name = resolve_gravity(body, gravity)
    if isinstance(budget, bool) or not isinstance(budget, int) or not 1 <= budget <= 100_000:
        # each design runs simulations and its trial is kept: more is a typo (issue 22, class 7)
        raise ConfigError(f"--budget = {budget!r} is out of range: must be an integer from 1"
                          " to 100000")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"--seed = {seed!r} is out of range: must be an integer >= 0")
    if isinstance(maps, bool) or not isinstance(maps, int) or not 0 <= maps <= 100:
        raise ConfigError(f"--maps = {maps!r} is out of range: must be an integer from 0 to"
                          " 100")
    robustness = None
    if perturb is not None or draws is not None:
        robustness = {"perturb": dict(perturb or {})}
        if draws is not None:
            robustness["draws"] = draws
    ground = terrain_table(terrain) if terrain is not None else None
    if isinstance(design, dict):
        spec = parse_design(design, gravity=g, body=name, objectives=objectives,
                            robustness=robustness, terrain=ground, margin=margin)
    else:
        spec = load_design(design, gravity=g, body=name, objectives=objectives,
                           robustness=robustness, terrain=ground, margin=margin)
    p = Path(out)
    check_output(p, "--out", directory=True)
    if (p / "study.journal").exists() and not resume:
        raise ConfigError(f"--out {str(p)!r} holds a search already (study.journal): pass"
                          " --resume to continue it, or choose another folder")
    return spec, p


def terrain_table(path: str | Path) -> dict[str, Any]:
    """The ``[terrain]`` table of a terrain TOML (``--terrain``), checked as ``bimodal plan
    --terrain`` checks it; a relative profile ``file`` is taken from the TOML's folder."""
    import tomllib

    from bimodal.model.params import Config
    from bimodal.planning.terrain_plan import load_terrain

    load_terrain(path, Config())   # one-line errors naming the file and the field
    table = dict(tomllib.loads(Path(path).read_text(encoding="utf-8"))["terrain"])
    f = table.get("file")
    if isinstance(f, str) and f and not Path(f).is_absolute():
        table["file"] = str((Path(path).parent / f).resolve())
    return table


def design(body: str | None = None, gravity: float | str | None = None, *, budget: int = 12,
           seed: int = 0, out: str | Path = "design", resume: bool = False,
           design: str | Path | dict | None = None, objectives: Any = None,
           perturb: dict[str, float] | None = None, draws: int | None = None,
           terrain: str | Path | None = None, executor: Any = "process",
           max_workers: int | None = None, scheduler: str | None = None, maps: int = 0,
           margin: float | None = None, progress: bool = False) -> DesignResult:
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
        ``pareto.csv``, ``pareto.nc``, ``designs/*.toml``, ``report.html``, ``timing.csv``.
    resume : bool
        Continue the search in ``out``.
    design : path or dict, optional
        A design TOML (or its tables): variables and bounds, objectives, run overrides.
    objectives : list of str or comma-separated str, optional
        Overrides the design file's: vibration_speed, hop_distance, vibration_cot, hop_cot,
        controllability, robustness.
    perturb : mapping of str to float, optional
        The robustness draws' standard deviations (``{"body.com_x": 1e-3}``); overrides the
        design file's ``[robustness]`` (with ``draws``, default 4; seed 0).
    draws : int, optional
        Parameter draws for the robustness objective (needs ``perturb``).
    terrain : path, optional
        A TOML file with a ``[terrain]`` table (as ``bimodal plan --terrain``): the ground of
        both runs; speeds and hop distances are then measured along it.
    executor : {"process", "serial", "dask"} or Executor or distributed.Client
        Where the designs run: ``process`` (default) and ``dask`` evaluate a generation of
        NSGA-II at a time in parallel, ``serial`` one design at a time in this process. The
        designs are the same whichever runs them.
    max_workers : int, optional
        Worker processes (default: usable cores).
    scheduler : str, optional
        Address of a running Dask scheduler (implies ``dask``).
    maps : int
        Build the map of the first ``maps`` designs of the front (their hop run over F_Md
        and T_Md from 0 to twice its command, at the target gravity; ``designs/*_map.nc``)
        and draw them in ``report.html``.
    margin : float, optional
        The both-modes band (overrides the design file's ``[constraints] margin``; 0 to
        0.9): the vibration mode must also hold at the vibration command's F_Md times
        1 - margin and 1 + margin, and the hop at the hop command's T_Md times the same
        (constraint ``mode_margin``: the fraction of those four that fail). Default 0: the
        two commands only.
    progress : bool
        A progress bar on stderr.
    """
    from .outputs import write_outputs
    from .report import design_maps, write_report
    from .search import run_search, wall_times

    spec, p = prepare(body, gravity, budget=budget, seed=seed, out=out, resume=resume,
                      design=design, objectives=objectives, perturb=perturb, draws=draws,
                      terrain=terrain, executor=executor, max_workers=max_workers,
                      scheduler=scheduler, maps=maps, margin=margin)
    p.mkdir(exist_ok=True)

    def save(rows, study):
        write_outputs(p, rows, spec, seed, wall_times(study))

    state = run_search(spec, budget=budget, seed=seed, out=p, resume=resume,
                       progress=progress, on_trial=save, executor=executor,
                       max_workers=max_workers, scheduler=scheduler)
    # once more: a resume with nothing left to run still writes them
    front = write_outputs(p, state.rows, spec, seed, state.times)
    drawn = (design_maps(p, front, spec, maps, executor=executor, max_workers=max_workers,
                         scheduler=scheduler) if maps and not state.interrupted else None)
    write_report(p, state.rows, front, spec, seed,
                 rerun_command(spec, budget, seed, p, design, objectives, perturb, draws,
                               terrain, maps, margin), drawn)
    return DesignResult(spec, p, state.rows, front, state.interrupted, state.new_trials)


def rerun_command(spec: DesignSpec, budget: int, seed: int, out: Path,
                  design: str | Path | dict | None, objectives: Any,
                  perturb: dict[str, float] | None = None, draws: int | None = None,
                  terrain: str | Path | None = None, maps: int = 0,
                  margin: float | None = None) -> str:
    """The ``bimodal design`` line that runs this search again (the report prints it)."""
    import shlex

    target = f"--body {spec.body}" if spec.body else f"--gravity {spec.gravity!r}"
    parts = [f"bimodal design {target} --budget {budget} --seed {seed}",
             f"--out {shlex.quote(str(out))}"]
    from_file = isinstance(design, str | Path)
    if from_file:
        parts.append(f"--design {shlex.quote(str(design))}")
    elif isinstance(design, dict):
        parts.append("--design FILE (the tables given to bimodal.design)")
    if objectives is not None:
        parts.append(f"--objectives {','.join(spec.objectives)}")
    if perturb:   # as given; a design file's [robustness] travels with the file
        parts += [f"--perturb {k}={float(v)!r}" for k, v in sorted(perturb.items())]
    if draws is not None:
        parts.append(f"--draws {draws}")
    if terrain is not None:
        parts.append(f"--terrain {shlex.quote(str(terrain))}")
    if maps:
        parts.append(f"--maps {maps}")
    if margin is not None:   # as given; a design file's [constraints] travels with the file
        parts.append(f"--margin {float(margin)!r}")
    return " ".join(parts)


class _CallableModule(types.ModuleType):
    """``bimodal.design(...)`` calls :func:`design` although ``bimodal.design`` is this
    package (like ``bimodal.sweep``)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return design(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule

__all__ = ["CATALOG", "OBJECTIVES", "DesignResult", "DesignSpec", "design", "load_design",
           "parse_design", "prepare", "resolve_gravity"]
