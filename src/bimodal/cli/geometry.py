"""CLI command ``bimodal identify geometry`` (registered by cli/experiment.py); the logic is in
:mod:`bimodal.lab.identify_geometry`."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bimodal.errors import BimodalError
from bimodal.lab.geometry_claims import PROXY_GRID
from bimodal.model.params import ConfigError

from .app import fail, fail_error


def geometry_cmd(
    out: Annotated[Path, typer.Option(help="identified geometry, FILE.toml (goes over either preset with --config)")],
    seed: Annotated[int, typer.Option(help="seed of the differential evolution (required: same seed, same result)")],
    budget: Annotated[int, typer.Option(help="most candidates evaluated (whole generations)")] = 200,
    phases: Annotated[int, typer.Option(help="initial eccentric phases per condition (ensemble size)")] = 8,
    popsize: Annotated[int, typer.Option(help="scipy popsize: population = popsize x 7 (the searched numbers)")] = 3,
    report: Annotated[Path | None, typer.Option(help="report FILE.md or FILE.json (default: OUT with .md)")] = None,
    config: Annotated[Path | None, typer.Option(help="TOML applied over both presets; a geometry it names is checked and starts the search")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override over both presets, section.key=value (repeatable)")] = None,
    executor: Annotated[str, typer.Option(help="process (default), serial or dask")] = "process",
    workers: Annotated[int | None, typer.Option(help="worker processes (default: usable cores)")] = None,
    scheduler: Annotated[str | None, typer.Option(help="use a running Dask cluster, tcp://HOST:PORT")] = None,
    resume: Annotated[bool, typer.Option(help="go on from OUT.checkpoint.jsonl (cached scores)")] = False,
    overwrite: Annotated[bool, typer.Option(help="discard an existing checkpoint")] = False,
    vib_duration: Annotated[float, typer.Option(help="simulated time of a vibration run in s")] = 20.0,
    hop_duration: Annotated[float, typer.Option(help="simulated time of a hopping run in s")] = 1.5,
    map_grid: Annotated[str, typer.Option(help="the map proxy's grid, FORCES;TORQUES as sweep --grid writes them (N; N m)")] = ";".join(PROXY_GRID),
    map_phases: Annotated[int, typer.Option(help="initial phases per cell of the map proxy and of the experiment's 25 conditions")] = 4,
    map_claims: Annotated[str, typer.Option(help="score the map claims on the proxy (default) or on the full 21 x 21 map and the 25 conditions at --phases, as bimodal reproduce (full: about 3 times the CPU of a candidate)")] = "proxy",
    progress: Annotated[bool, typer.Option(help="progress bar on stderr")] = True,
) -> None:
    """Identify the unpublished numbers (rod roots, CoM, motor axis, the corner's k_x/k_y and
    d_x) against the paper's claims.

    Differential evolution over seven numbers, each candidate scored on ensemble means; see
    docs/identification.md.
    """
    import signal
    import time as _time

    from bimodal.lab import identify_geometry as ig
    from bimodal.model.config_io import build_config
    from bimodal.util import stopping

    try:
        from bimodal.util.outputs import check_output

        # writable folders before the search: its checkpoint is written from the first record
        check_output(out, "--out", (".toml",))
        report = report if report is not None else out.with_suffix(".md")
        check_output(report, "--report", (".md", ".json"))
        parts = tuple(p.strip() for p in map_grid.split(";"))
        if len(parts) != 2 or not all(parts):
            raise ConfigError(f"--map-grid {map_grid!r}: must be FORCES;TORQUES, e.g."
                              " '0:10:2;0,0.0015,0.03'")
        settings = ig.Settings(phases=phases, vib_duration=vib_duration,
                               hop_duration=hop_duration, map_grid=parts,  # type: ignore[arg-type]
                               map_phases=map_phases, map_claims=map_claims)
        vib = build_config("vibration", config, set_ or [])
        hop = build_config("hopping", config, set_ or [])
        settings.validate(vib)
        named = _geometry_named(config, set_)
        x0 = ig.geometry_of(vib) if named else None
        from bimodal.util.outputs import check_name

        check_name(ig.checkpoint_path(out), f"--out {str(out)!r} (its checkpoint"
                   f" {ig.checkpoint_path(out).name!r})", extra=0)
    except (ConfigError, ValueError, TypeError) as exc:
        fail(str(exc))
    ck = ig.checkpoint_path(out)
    typer.echo(f"identify geometry: population {ig.population_size(popsize)}, budget {budget},"
               f" {phases} phases, map claims on the {map_claims} map, executor"
               f" {('dask ' + scheduler) if scheduler else executor}, checkpoint {ck}", err=True)
    old = signal.signal(signal.SIGTERM, stopping.handler)
    t0 = _time.perf_counter()
    try:
        ident = ig.identify(vib, hop, seed=seed, budget=budget, popsize=popsize,
                            settings=settings, x0=x0, checkpoint=ck, resume=resume,
                            overwrite=overwrite, executor=executor, max_workers=workers,
                            scheduler=scheduler, progress=progress)
    except ig.Interrupted as exc:
        typer.echo(f"\n{exc}", err=True)
        raise typer.Exit(130) from None
    except BimodalError as exc:
        fail_error(exc)
    finally:
        signal.signal(signal.SIGTERM, old)
    ig.write_outputs(ident, out, report, vib)
    rows = ig.claims_rows(ident.best)
    w = [max(len(r[i]) for r in rows) for i in range(6)]
    head = ("claim", "source", "paper", "ours mean +- sd", "band", "pass")
    typer.echo("  ".join(h.ljust(n) for h, n in zip(head, w, strict=True)))
    for r in rows:
        typer.echo("  ".join(c.ljust(n) for c, n in zip(r[:6], w, strict=True)))
    b = ident.best
    typer.echo(f"best #{b['flat']}: {len(ig.SCORED) - ig.n_failed(b)} of {len(ig.SCORED)} claims"
               f" hold, score {b['score']:.6g}; " + ig.describe(b["x"]))
    typer.echo(f"{len(ident.records)} candidates ({ident.evaluated_now} run now) in"
               f" {_time.perf_counter() - t0:.1f} s; saved {out} and {report}")


def _geometry_named(config: Path | None, sets: list[str] | None) -> bool:
    """Whether the user's --config or --set names a key the identification searches."""
    from bimodal.lab.geometry_space import KEYS
    from bimodal.model.config_io import loads_toml

    keys = set(KEYS.values())
    named = {s.partition("=")[0].strip() for s in sets or []}
    if config is not None:
        from bimodal.model.config_io import MAX_CONFIG_BYTES
        from bimodal.util.outputs import check_input

        check_input(config, "--config", where=f"config file {str(config)!r}",
                    max_bytes=MAX_CONFIG_BYTES, error=ConfigError, hint="give a TOML file")
        data = loads_toml(config.read_text(), f"config file {str(config)!r}")
        named |= {f"{sec}.{k}" for sec, tab in data.items() if isinstance(tab, dict)
                  for k in tab}
    return bool(named & keys)
