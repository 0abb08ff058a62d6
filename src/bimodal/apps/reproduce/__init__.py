"""``bimodal reproduce``: every simulated figure of the paper, and a report that puts the
paper's stated numbers beside ours.

>>> from bimodal.apps.reproduce import reproduce
>>> summary = reproduce("out", quick=True)      # doctest: +SKIP
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .steps import STEPS, Context

if TYPE_CHECKING:
    from bimodal.model.params import Config

__all__ = ["STEPS", "reproduce"]


FIGURE_KEYS = ("command.*", "environment.gravity", "sim.duration", "motor.theta_M0",
               "motor.model")
"""What the figures set for themselves, their conditions (the commands, gravities and
durations of each figure, the ensembles' initial phases, Fig. 15's motor models): a
``--config`` or ``--set`` that changed one would be overwritten in some figures and change
others under their printed conditions, so it is refused. The robot, its rods, the ground,
the terrain and the step are the user's to change."""


def check_figure_keys(vib: Config, hop: Config, where: str, named: str | None = None) -> None:
    """Raise :class:`ConfigError` when ``vib`` or ``hop`` (the presets with the user's
    config over them) differ from the presets in a key of :data:`FIGURE_KEYS`, or at once
    when ``named`` (a key the user gave) is one."""
    from dataclasses import fields

    from bimodal.model.params import ConfigError, hopping_preset, vibration_preset

    if named is not None:
        raise ConfigError(f"{where}: {named} is a condition the figures set for themselves"
                          f" ({', '.join(FIGURE_KEYS)}): reproduce changes the robot and the"
                          " ground only; run other conditions with bimodal simulate or sweep")

    keys = [f"command.{f.name}" for f in fields(vib.command)] + list(FIGURE_KEYS[1:])
    for got, ref in ((vib, vibration_preset()), (hop, hopping_preset())):
        for key in keys:
            section, name = key.split(".")
            a, b = getattr(getattr(got, section), name), getattr(getattr(ref, section), name)
            if a != b and not (a != a and b != b):   # NaN is NaN
                raise ConfigError(
                    f"{where} sets {key} = {a!r} (the preset's is {b!r}), a condition the"
                    f" figures set for themselves ({', '.join(FIGURE_KEYS)}): reproduce"
                    " changes the robot and the ground only; run other conditions with"
                    " bimodal simulate or sweep")


def reproduce(out: str | Path = "reproduce-out", quick: bool = False,
              only: Iterable[str] | None = None, executor: str = "process",
              progress: bool = False, phases: int = 8, config: str | Path | None = None,
              overrides: Iterable[str] = ()) -> dict[str, Any]:
    """Run the paper's simulations, write figures (PNG + SVG) and ``report.html`` to ``out``.

    Parameters
    ----------
    out : path
        Output folder (created).
    quick : bool
        Coarser map and shorter vibration runs (under 2 minutes on 2 cores).
    only : iterable of str, optional
        Subset of steps, names as in :data:`STEPS` (``fig8``, ``fig15``, ...).
    executor : str
        Executor of the Fig. 17 sweep (``process``, ``serial`` or ``dask``).
    progress : bool
        Talk on stderr: say when the compiled core is being built, a progress bar over the
        steps and one over the cells of the Fig. 17 map.
    phases : int
        Initial eccentric phases, evenly spaced over a turn, behind every claim: each is
        checked on the ensemble mean (and reported with its sd).
    config, overrides : optional
        A TOML file and ``section.key=value`` items applied over every preset the figures
        use (e.g. another geometry, or the paper's Table 2 corner: ``ground.k_x=5000``,
        ``ground.d_x=0.5``); checked before anything runs.

    Returns
    -------
    dict
        ``report`` (path), ``figures`` (paths), ``claims`` (list of dicts), ``elapsed`` (s).
    """
    from tqdm.auto import tqdm

    from bimodal import __version__
    from bimodal.model.config_io import to_toml
    from bimodal.model.params import ConfigError
    from bimodal.util.outputs import check_output, made_folder, write_text

    from .report import write_report

    names = list(STEPS) if only is None else list(only)
    unknown = [n for n in names if n not in STEPS]
    if unknown:
        raise ConfigError(f"--only {','.join(unknown)!r} is not known: choose from"
                          f" {', '.join(STEPS)}")
    out = Path(out)
    check_output(out, "--out", directory=True)
    if isinstance(phases, bool) or not isinstance(phases, int) or not 1 <= phases <= 256:
        raise ConfigError(f"--phases = {phases!r} is out of range: must be an integer from 1 to"
                          " 256")
    ctx = Context(out=out, quick=quick, executor=executor, progress=progress, phases=phases,
                  config_file=None if config is None else Path(config),
                  overrides=tuple(overrides))
    vib, hop = ctx.vibration(), ctx.hopping()   # a bad file or value fails here, before work
    for item in overrides:   # the key as the user wrote it (F_Md is stored as omega_Md)
        key = item.partition("=")[0].strip()
        if key.startswith("command.") or key in FIGURE_KEYS[1:]:
            check_figure_keys(vib, hop, f"--set {item}", key)
    check_figure_keys(vib, hop, "--config" if config is not None else "--set")
    with made_folder(out):
        t0 = time.perf_counter()
        if progress:
            compile_core(announce=True)
        bar = tqdm(names, disable=not progress, unit="step", desc="reproduce")
        for name in bar:
            bar.set_postfix_str(name)
            STEPS[name](ctx)
        elapsed = time.perf_counter() - t0
        report = write_report(out / "report.html", ctx.figures, ctx.claims, __version__,
                              {"vibration": to_toml(vib), "hopping": to_toml(hop)}, elapsed,
                              quick)
        claims = [c.to_dict() for c in ctx.claims]
        write_text(out / "claims.json", json.dumps(claims, indent=1))
    return {"report": report, "figures": [p for _, _, p in ctx.figures], "claims": claims,
            "elapsed": elapsed}


def core_cache_dir() -> Path:
    """The folder the compiled core is cached in: ``NUMBA_CACHE_DIR`` when set (the core's
    cache locator then steps aside, :mod:`bimodal.core`), else the core's own folder.
    (numba's ``config.CACHE_DIR`` is empty unless that variable is set: it is not where
    the core's cache is.)"""
    import os

    from bimodal import core

    env = os.environ.get("NUMBA_CACHE_DIR")
    return Path(env) if env else core._cache_dir()


def compile_core(announce: bool = False) -> float:
    """Compile the numba core now if its on-disk cache is empty (a few seconds, once per
    version of the core), saying so on stderr when ``announce``: a silent pause of several
    seconds before the first step reads as a hang. Returns the seconds it took (0 if cached).
    """
    import sys

    cache = core_cache_dir()
    if cache.is_dir() and any(cache.rglob("integrator.run-*.nbi")):
        return 0.0
    from bimodal.model.params import vibration_preset
    from bimodal.simulation.engine import simulate

    if announce:
        print(f"compiling the simulator core with numba (once; cached in {cache}) ...",
              file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    simulate(vibration_preset().replace(**{"sim.duration": 0.01}))
    took = time.perf_counter() - t0
    if announce:
        print(f"compiled in {took:.1f} s", file=sys.stderr, flush=True)
    return took
