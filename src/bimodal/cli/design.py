"""CLI command ``bimodal design``: a thin shell over :func:`bimodal.design.design`.

Registered on :data:`bimodal.cli.app.app` once, by ``cli/__init__.py``. Every argument and
the design file are checked before any run (bad input: one ``error:`` line, status 2);
Ctrl-C keeps what finished (status 130): one at a time it stops after the current design, on
a pool at once (the rest of the generation is redone on --resume).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bimodal.errors import BimodalError

from .app import app, fail, fail_error
from .run import parse_perturb


@app.command(rich_help_panel="Beyond the paper")
def design(
    out: Annotated[Path, typer.Option(help="output folder (created): study.journal, trials.csv, pareto.csv, pareto.nc, designs/*.toml, report.html")],
    body: Annotated[str | None, typer.Option(help="target body: ryugu, itokawa, bennu, 67p")] = None,
    gravity: Annotated[str | None, typer.Option(help="target gravity in G (instead of --body)")] = None,
    budget: Annotated[int, typer.Option(help="designs to evaluate in all (a resumed search counts the ones it has)")] = 12,
    seed: Annotated[int, typer.Option(help="seed of the search: the same seed, budget and design file give the same designs")] = 0,
    resume: Annotated[bool, typer.Option(help="continue the search in --out")] = False,
    design_file: Annotated[Path | None, typer.Option("--design", help="design TOML: variables and bounds, objectives, run overrides (docs/design.md)")] = None,
    objectives: Annotated[str | None, typer.Option(help="comma-separated: vibration_speed, hop_distance, vibration_cot, hop_cot, controllability, robustness (default: the design file's, else the first two)")] = None,
    perturb: Annotated[list[str] | None, typer.Option(help="robustness draws KEY=SD, e.g. body.com_x=1e-3 (repeatable; overrides the design file's [robustness])")] = None,
    draws: Annotated[int | None, typer.Option(help="parameter draws of the robustness objective (default 4 with --perturb)")] = None,
    terrain: Annotated[Path | None, typer.Option(metavar="FILE", help="TOML file with a [terrain] table: the ground of both runs (docs/terrain.md)")] = None,
    executor: Annotated[str, typer.Option(help="process (default: a generation at a time on a pool), serial (one design at a time) or dask")] = "process",
    workers: Annotated[int | None, typer.Option(help="worker processes (default: usable cores)")] = None,
    scheduler: Annotated[str | None, typer.Option(help="use a running Dask cluster, tcp://HOST:PORT")] = None,
    maps: Annotated[int, typer.Option(help="build and draw in report.html the map of the first N designs of the front")] = 0,
    margin: Annotated[float | None, typer.Option(help="both-modes band 0-0.9: each mode must also hold at its command's F_Md (vibration) or T_Md (hop) times 1 -+ margin (overrides the design file's [constraints])")] = None,
    progress: Annotated[bool, typer.Option(help="progress bar on stderr")] = True,
) -> None:
    """Search designs (eccentric weight, rods, motor speed) for a target gravity: NSGA-II."""
    from bimodal.design import design as run_design
    from bimodal.design import prepare

    try:
        kwargs = {"budget": budget, "seed": seed, "out": out, "resume": resume,
                  "design": design_file, "objectives": objectives,
                  "perturb": parse_perturb(perturb) if perturb else None, "draws": draws,
                  "terrain": terrain, "executor": executor, "max_workers": workers,
                  "scheduler": scheduler, "maps": maps, "margin": margin}
        prepare(body, gravity, **kwargs)   # all of it, before any run
        result = run_design(body, gravity, progress=progress, **kwargs)
    except BimodalError as exc:
        fail_error(exc)
    except KeyboardInterrupt:   # a second Ctrl-C: the running design is redone on resume
        fail(f"interrupted; the finished designs are in {out} (--resume continues)", code=130)
    n, front = len(result.trials), result.pareto
    feasible = sum(r["feasible"] for r in result.trials)
    typer.echo(f"{n} designs ({result.new_trials} new), {feasible} feasible, {len(front)} on"
               f" the Pareto front; saved {out}")
    objs = result.spec.objectives
    if front:
        typer.echo("design  " + "  ".join(f"{o:>16}" for o in objs))
        for r in front:
            typer.echo(f"{r['design']:>6}  " + "  ".join(f"{r[o]:>16.6g}" for o in objs))
    if result.interrupted:
        fail(f"interrupted after {n} of {budget} designs; --resume continues", code=130)
