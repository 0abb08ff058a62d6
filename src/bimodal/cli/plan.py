
"""CLI command ``bimodal plan`` (registered on import by cli.py): plan and execute a trip."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from bimodal.cli.app import _clean, app, config_from_options, fail, refuse_owned
from bimodal.model.params import ConfigError

PLAN_OWNED = ("command.*", "sim.duration", "sim.stop_after_hop", "sim.stop_after_landing")
"""Keys the planner sets for every segment (planning.surrogate.planning_config, the
segments' commands): a --set of one is refused."""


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
    terrain: Annotated[Path | None, typer.Option(metavar="FILE", help="TOML file with a [terrain] table: plan over that ground, crawling where crawling passes and hopping over what it cannot (docs/planning.md, Terrain)")] = None,
    policy: Annotated[str, typer.Option(help="with --terrain: planned, or a baseline: crawl-only, hop-only, scripted")] = "planned",
    stall_hops: Annotated[bool | None, typer.Option("--stall-hops/--no-stall-hops", help="hop out of a stall of the executed crawls (docs/planning.md, Stalls; on by default: within 5 % of 1 m on 2 mm RMS rough ground on 17 of 20 terrain seeds and 7 of 8 held out with band (the default), 11 and 4 with two-sd, none of 3 without; the same trips on flat ground); not with --terrain, whose planner always hops out of its stalls", show_default=False)] = None,
    hop_choice: Annotated[str | None, typer.Option(help="how a stall hop of the 1-D trip or of --terrain's course (and the course's re-probed obstacle hop) is chosen, band (weighed against the 5 % band), band-escape (band, and a hop out of a place stalled 3 times) or two-sd (mean + 2 sd short of the target); default: band (bimodal.planning.hop_choice.DEFAULT_HOP_CHOICE)")] = None,
    map_grid: Annotated[str | None, typer.Option(metavar="JSON", help='axes of the planning map, e.g. \'{"forces": [0.25, 1], "torques": [0.003], "brake_times": [0.5, 1, 2], "phases": 2}\' (default: the full map of docs/planning.md)')] = None,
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
        refuse_owned(set_, PLAN_OWNED, "bimodal plan",
                     "each segment's command and duration are the plan's")
        cfg = config_from_options(preset, config, set_, gravity=gravity)
        grid = _grid(map_grid)
        if hop_choice is not None:
            from bimodal.planning.hop_choice import check_hop_choice

            check_hop_choice(hop_choice)
        from bimodal.planning.course import COURSE_KINDS

        # a ground that may block the way is a course, however it was given (--terrain,
        # --config, --set): the 1-D planner would drive blind into its step
        course = terrain is not None or policy != "planned" or cfg.terrain.kind in COURSE_KINDS
        if stall_hops is not None and course:
            flag = "--stall-hops" if stall_hops else "--no-stall-hops"
            raise ConfigError(f"{flag} is not taken with --terrain, a --policy or a"
                              f" ground of kind {' or '.join(COURSE_KINDS)}: the terrain"
                              " planner hops at the obstacles it finds ahead and out of its"
                              " own stalls (docs/planning.md, Stalls)")
        if hop_choice is not None and stall_hops is False:
            raise ConfigError(f"--hop-choice {hop_choice} chooses the stall hops: it is not"
                              " taken with --no-stall-hops")
        stall_hops = stall_hops is not False   # on unless turned off
        if course:
            from bimodal.planning.terrain_plan import check_course_inputs, load_terrain

            check_course_inputs(distance, minimize, tolerance, policy)
            if terrain is not None:
                cfg = load_terrain(terrain, cfg)
    except ConfigError as exc:
        fail(str(exc))
    if course:
        _plan_course(cfg, grid, distance, minimize, tolerance, seed, policy, compare, out,
                     as_json, rebuild, workers, hop_choice)
        return

    from bimodal.planning import naive_crawl, naive_hop
    from bimodal.planning.executor import summary_row
    from bimodal.planning.planner import Policy
    from bimodal.planning.surrogate import cache_dir, class_map_inputs, map_key

    mcfg, mgrid = class_map_inputs(cfg, grid)   # rough ground: its terrain class's map
    cached = (cache_dir() / f"plan-map-{map_key(mcfg, mgrid)}.nc").exists() and not rebuild
    if not cached and not as_json:
        typer.echo("building the planning map (once per configuration, about 2 min on 2 cores)...",
                   err=True)
    s = _load_map(mcfg, mgrid, rebuild, workers, as_json)
    from bimodal.planning import run_closed_loop

    res = run_closed_loop(Policy(s, distance, minimize, tolerance), distance, seed=seed,
                          config=cfg, stall_hops=stall_hops, hop_choice=hop_choice)
    payload = res.to_dict()
    if compare:
        payload["naive"] = [summary_row(naive_crawl(s, distance, tolerance, seed=seed, config=cfg)),
                            summary_row(naive_hop(s, distance, tolerance, seed=seed, config=cfg))]
    if _save_and_print_json(res, payload, out, as_json):
        return
    typer.echo(f"target          {distance:g} m ({minimize}-minimal), tolerance {tolerance * 1e3:g} mm")
    typer.echo(f"reached         {res.reached_m:.4f} m (error {res.error_m * 1e3:+.2f} mm): {res.status}")
    typer.echo(f"time            {res.time_s:.1f} s")
    typer.echo(f"energy          {res.energy_J:.4g} J ({'mechanical, ideal motor' if cfg.motor.model == 'ideal' else 'electrical'})")
    fc = res.forecast
    if fc is not None:
        lo, hi = fc.interval()
        typer.echo(f"forecast        P(within the tolerance) {fc.p_reached:.2f}, overshoot {fc.p_overshot:.2f},"
                   f" tip-over {fc.p_tipped:.2f}; arrival error 90 % in [{lo * 1e3:+.2f}, {hi * 1e3:+.2f}] mm"
                   f" (the plan's segment models, before the trip)")
    _echo_trip(res, payload.get("naive", []), s.source, out, torque_width=5)
    hint = stall_hint(res, cfg.terrain.kind, stall_hops)
    if hint:
        typer.echo(hint, err=True)


def stall_hint(res, terrain_kind: str, stall_hops: bool) -> str | None:
    """A note for a 1-D trip that ran out of segments short of its 5 % band on textured
    ground without the stall hops (the crawls stall at the bumps), else None."""
    from bimodal.planning.hop_choice import resolve_band

    if (stall_hops or terrain_kind == "flat" or res.status != "max-segments"
            or res.error_m >= -resolve_band(None, res.distance_m, res.tolerance_m)):
        return None
    return (f"note: the trip ended {-res.error_m * 1e3:.0f} mm short on {terrain_kind} ground, its"
            " crawls stalled; without --no-stall-hops it hops out of the stalls (within 5 % of"
            " 1 m on 2 mm RMS rough ground: 24 of 28 grounds with the default --hop-choice"
            " band, 15 of 28 with two-sd; docs/planning.md, 'The rough trip with stall"
            " hops')")


def _load_map(cfg, grid, rebuild: bool, workers: int | None, as_json: bool):
    """The planning map (cached, or built); Ctrl-C during the build says what it kept."""
    from bimodal.planning import load_or_build
    from bimodal.sweep import SweepInterrupted

    try:
        return load_or_build(cfg, grid, rebuild=rebuild, max_workers=workers,
                             progress=not as_json)
    except SweepInterrupted as exc:
        typer.echo(f"\n{exc}", err=True)
        raise typer.Exit(130) from None


def _save_and_print_json(res, payload: dict, out: Path | None, as_json: bool) -> bool:
    """Write the plan's JSON and figure to ``out``; print the JSON with ``--json`` (True: the
    command's output is done)."""
    if out is not None:
        from bimodal.util.outputs import all_or_none, save_figure, write_text

        with all_or_none(out, out.with_suffix(".png")):  # the pair, or neither of them
            write_text(out, json.dumps(_clean(payload), indent=1) + "\n")
            save_figure(res.plot(), out.with_suffix(".png"), dpi=120)
    if as_json:
        typer.echo(json.dumps(_clean(payload)))
    return as_json


def _echo_trip(res, rows, source, out: Path | None, *, torque_width: int) -> None:
    """The executed segments, the comparison rows and where things went (both plans)."""
    for sg in res.segments:
        typer.echo(f"  {sg.index:2d} {sg.kind:5s} F_Md {sg.F_Md:5.2f} N  T_Md"
                   f" {sg.T_Md * 1e3:{torque_width}.2f} mN m  drive {sg.t_brake:6.2f} s  predicted"
                   f" {sg.predicted_m * 1e3:7.1f} +- {sg.predicted_sd_m * 1e3:5.1f} mm"
                   f"  moved {sg.advanced_m * 1e3:7.1f} mm")
    for row in rows:
        typer.echo(f"{row['policy']:15s} reached {row['reached_m']:.4f} m in {row['time_s']:.1f} s,"
                   f" {row['energy_J']:.4g} J: {row['status']}")
    typer.echo(f"planning map    {source}")
    if out is not None:
        typer.echo(f"saved {out} and {out.with_suffix('.png')}")


def _grid(text: str | None):
    """The planning map's axes from ``--map-grid`` (one-line errors naming the field)."""
    from bimodal.planning.surrogate import SurrogateGrid

    if text is None:
        return SurrogateGrid()
    try:
        d = json.loads(text)
    except RecursionError:   # the parser recurses: 50 000 brackets overflow the stack
        raise ConfigError(f"--map-grid = {text[:20]!r}... nests too deeply: give one JSON"
                          " object of lists") from None
    except ValueError as exc:
        raise ConfigError(f"--map-grid = {text!r} is not JSON: {exc}") from None
    fields = ("forces", "torques", "brake_times", "phases", "settle")
    if not isinstance(d, dict) or set(d) - set(fields):
        bad = sorted(set(d) - set(fields)) if isinstance(d, dict) else [type(d).__name__]
        raise ConfigError(f"--map-grid has {bad[0]!r}: allowed keys are {', '.join(fields)}")
    try:
        kw = {k: (tuple(float(x) for x in v) if k in fields[:3] else v) for k, v in d.items()}
    except (TypeError, ValueError):
        raise ConfigError(f"--map-grid = {text!r}: forces, torques and brake_times must be"
                          " lists of numbers") from None
    return SurrogateGrid(**kw)


def _plan_course(cfg, grid, distance: float, minimize: str, tolerance: float, seed: int, policy: str,
                 compare: bool, out: Path | None, as_json: bool, rebuild: bool,
                 workers: int | None, hop_choice: str | None = None) -> None:
    """``bimodal plan --terrain``: analyse the ground ahead, then drive over it."""
    from bimodal.planning.executor import summary_row
    from bimodal.planning.surrogate import cache_dir, map_key
    from bimodal.planning.terrain_plan import MODES, analyse_course, ground_class, run_course

    base = ground_class(cfg)
    cached = (cache_dir() / f"plan-map-{map_key(base, grid)}.nc").exists() and not rebuild
    if not cached and not as_json:
        typer.echo("building the planning map of the ground class (once per configuration,"
                   " about 2 min on 2 cores)...", err=True)
    s = _load_map(base, grid, rebuild, workers, as_json)
    course = analyse_course(cfg, distance, s, minimize)
    res = run_course(course, mode=policy, minimize=minimize, tolerance=tolerance, seed=seed,
                     hop_choice=hop_choice)
    payload = res.to_dict()
    payload["course"] = course.to_dict()
    if compare:
        payload["baselines"] = [summary_row(run_course(course, mode=m, minimize=minimize,
                                                       tolerance=tolerance, seed=seed))
                                for m in MODES if m != policy]
    if _save_and_print_json(res, payload, out, as_json):
        return
    typer.echo(f"target          {distance:g} m over {cfg.terrain.kind} ground ({minimize}-minimal,"
               f" policy {policy}), tolerance {tolerance * 1e3:g} mm")
    for o in course.obstacles:
        how = ("crawl across (forces " + ", ".join(f"{f:g}" for f in o.crawl_forces) + " N clear it)"
               if o.passable else
               f"hop {o.hop.F_Md:g} N, {o.hop.T_Md * 1e3:g} mN m from {o.hop.gap * 1e3:g} mm"
               f" (cleared upright in {o.hop.p_success:.0%} of the probes)" if o.hop else "no way")
        typer.echo(f"obstacle        {o.height * 1e3:+.1f} mm at x = {o.x:.3f} m: {how}")
    if not course.obstacles:
        typer.echo("obstacle        none ahead: crawl")
    typer.echo(f"reached         {res.reached_m:.4f} m (error {res.error_m * 1e3:+.2f} mm): {res.status}")
    typer.echo(f"time            {res.time_s:.1f} s")
    typer.echo(f"energy          {res.energy_J:.4g} J")
    fc = res.forecast
    if fc is not None:
        lo, hi = fc.interval()
        typer.echo(f"forecast        P(within {fc.band_m * 1e3:.0f} mm, 5 %) {fc.p_within_band:.2f},"
                   f" within the tolerance {fc.p_reached:.2f}, tip-over {fc.p_tipped:.2f};"
                   f" arrival error 90 % in [{lo * 1e3:+.1f}, {hi * 1e3:+.1f}] mm (the plan's"
                   " crawls and probed hops, before the trip)")
    _echo_trip(res, payload.get("baselines", []), s.source, out, torque_width=6)
