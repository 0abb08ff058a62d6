
"""CLI command ``bimodal plan`` (registered on import by cli.py): plan and execute a trip."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from bimodal.cli.app import _clean, app, config_from_options, fail
from bimodal.model.params import ConfigError


@app.command(rich_help_panel="Beyond the paper")
def plan(
    distance: Annotated[float, typer.Option(help="target distance along +X in m")],
    preset: Annotated[str | None, typer.Option(help="robot preset (default: hopping, the Fig. 17 robot)")] = "hopping",
    config: Annotated[Path | None, typer.Option(help="TOML config file (applied over the preset)")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override, section.key=value (repeatable)")] = None,
    gravity: Annotated[str | None, typer.Option(help="gravity in G (or a body name)")] = None,
    minimize: Annotated[str, typer.Option(help="objective: time or energy")] = "time",
    tolerance: Annotated[float, typer.Option(help="arrived within this many m of the target")] = 2e-3,
    seed: Annotated[int, typer.Option(help="seed of the executed run's random initial eccentric phase (as everywhere, --seed seeds the command's random draws)")] = 0,
    compare: Annotated[bool, typer.Option("--compare", help="also run the naive policies (always crawl at the largest force, always hop at the largest torque)")] = False,
    out: Annotated[Path | None, typer.Option(help="write the plan as FILE.json and its figure as FILE.png beside it")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    rebuild: Annotated[bool, typer.Option("--rebuild", help="rebuild the cached planning map")] = False,
    workers: Annotated[int | None, typer.Option(help="processes for building the planning map (default: usable cores)")] = None,
) -> None:
    """Plan a trip of --distance metres and execute it in closed loop on the simulator.

    The planner picks segments (crawl at F_Md, T_Md for a while; hop with T_Md; wait to
    settle) from a surrogate map of what each segment does, built once per config from
    an ensemble sweep (about 2 min on 2 cores) and cached; after each segment it
    measures where the robot is and plans again. docs/planning.md explains it.
    """
    from bimodal.planning.planner import check_inputs
    from bimodal.util.outputs import check_output

    try:
        check_inputs(distance, minimize, tolerance)
        if workers is not None and not 1 <= workers <= 1024:
            raise ConfigError(f"--workers = {workers} is out of range: must be between 1 and 1024")
        if out is not None:
            check_output(out, "--out", (".json",))
            check_output(out.with_suffix(".png"), "--out (figure)", (".png",))
        cfg = config_from_options(preset, config, set_, gravity=gravity)
    except ConfigError as exc:
        fail(str(exc))

    from bimodal.planning import load_or_build, naive_crawl, naive_hop
    from bimodal.planning.executor import summary_row
    from bimodal.planning.planner import Policy
    from bimodal.planning.surrogate import SurrogateGrid, cache_dir, map_key

    grid = SurrogateGrid()
    cached = (cache_dir() / f"plan-map-{map_key(cfg, grid)}.nc").exists() and not rebuild
    if not cached and not as_json:
        typer.echo("building the planning map (once per configuration, about 2 min on 2 cores)...",
                   err=True)
    s = load_or_build(cfg, grid, rebuild=rebuild, max_workers=workers, progress=not as_json)
    from bimodal.planning import run_closed_loop

    res = run_closed_loop(Policy(s, distance, minimize, tolerance), distance, seed=seed)
    payload = res.to_dict()
    if compare:
        payload["naive"] = [summary_row(naive_crawl(s, distance, tolerance, seed=seed)),
                            summary_row(naive_hop(s, distance, tolerance, seed=seed))]
    if out is not None:
        from bimodal.util.outputs import save_figure, write_text

        write_text(out, json.dumps(_clean(payload), indent=1) + "\n")
        save_figure(res.plot(), out.with_suffix(".png"), dpi=120)
    if as_json:
        typer.echo(json.dumps(_clean(payload)))
        return
    typer.echo(f"target          {distance:g} m ({minimize}-minimal), tolerance {tolerance * 1e3:g} mm")
    typer.echo(f"reached         {res.reached_m:.4f} m (error {res.error_m * 1e3:+.2f} mm): {res.status}")
    typer.echo(f"time            {res.time_s:.1f} s")
    typer.echo(f"energy          {res.energy_J:.4g} J ({'mechanical, ideal motor' if cfg.motor.model == 'ideal' else 'electrical'})")
    for sg in res.segments:
        typer.echo(f"  {sg.index:2d} {sg.kind:5s} F_Md {sg.F_Md:5.2f} N  T_Md {sg.T_Md * 1e3:5.2f} mN m"
                   f"  drive {sg.t_brake:6.2f} s  predicted {sg.predicted_m * 1e3:7.1f} +- {sg.predicted_sd_m * 1e3:5.1f} mm"
                   f"  moved {sg.advanced_m * 1e3:7.1f} mm")
    for row in payload.get("naive", []):
        typer.echo(f"{row['policy']:15s} reached {row['reached_m']:.4f} m in {row['time_s']:.1f} s,"
                   f" {row['energy_J']:.4g} J: {row['status']}")
    typer.echo(f"planning map    {s.source}")
    if out is not None:
        typer.echo(f"saved {out} and {out.with_suffix('.png')}")
