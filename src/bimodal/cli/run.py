"""CLI commands ``bimodal simulate``, ``bimodal animate`` and ``bimodal reproduce``: one run
(or an ensemble) and its metrics, an animation of a saved run, every figure of the paper."""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path
from typing import Annotated

import typer

from bimodal.errors import BimodalError
from bimodal.model.params import ConfigError
from bimodal.model.vocabulary import ROD_QUANTITIES, RUN_QUANTITIES

from .app import _clean, app, config_from_options, fail, fail_error, refuse_owned


@app.command(rich_help_panel="Run the model")
def simulate(
    preset: Annotated[str | None, typer.Option(help="vibration (Sec. 3.1.1) or hopping (Sec. 4.2.1)")] = "vibration",
    config: Annotated[Path | None, typer.Option(help="TOML config file (applied over the preset)")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override, section.key=value (repeatable)")] = None,
    force: Annotated[float | None, typer.Option(help="F_Md in N, set as the preset's section does")] = None,
    torque: Annotated[float | None, typer.Option(help="T_Md in N m")] = None,
    gravity: Annotated[str | None, typer.Option(help="gravity in G (or a body name, see 'bimodal testbed')")] = None,
    duration: Annotated[float | None, typer.Option(help="simulated time in s")] = None,
    dt: Annotated[float | None, typer.Option(help="time step in s")] = None,
    motor: Annotated[str | None, typer.Option(help="motor model: ideal or pid")] = None,
    out: Annotated[Path | None, typer.Option(help="save the run: FILE.nc or FILE.csv")] = None,
    animate_to: Annotated[Path | None, typer.Option("--animate", help="also write an animation: FILE.mp4 or FILE.gif")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="print one JSON object")] = False,
    phases: Annotated[int | None, typer.Option(help="run an ensemble of N initial eccentric phases evenly spaced over a turn")] = None,
    perturb: Annotated[list[str] | None, typer.Option(help="Monte Carlo tolerance KEY=SD, e.g. body.com_x=1e-3 (repeatable; needs --seed)")] = None,
    members: Annotated[int, typer.Option(help="number of parameter draws with --perturb")] = 1,
    seed: Annotated[int | None, typer.Option(help="seed of the --perturb draws")] = None,
    from_map: Annotated[Path | None, typer.Option("--from-map", help="rerun one cell of this map exactly as the sweep ran it (with --cell)")] = None,
    cell: Annotated[str | None, typer.Option(help="with --from-map: the cell's index along each axis, e.g. 12,8 (an ensemble map's phase axis last)")] = None,
) -> None:
    """Run one simulation (or an ensemble with --phases / --perturb) and print its metrics.

    With --from-map MAP --cell I,J the run is that cell of the map, with the map's
    configuration, duration, hop tail and early stop: its metrics are the cell's record.

    Ctrl-C (or SIGTERM) stops a long run within a second: the part computed is saved to
    --out (marked interrupted) and the command exits with status 130.
    """
    from bimodal.simulation.resources import check_run_memory
    from bimodal.util.outputs import OutputError, check_output

    if from_map is not None or cell is not None:
        given = [n for n, v in (("--config", config), ("--set", set_), ("--force", force),
                                ("--torque", torque), ("--gravity", gravity),
                                ("--duration", duration), ("--dt", dt), ("--motor", motor),
                                ("--phases", phases), ("--perturb", perturb),
                                ("--animate", animate_to)) if v]
        if from_map is None or cell is None:
            fail("--from-map and --cell go together: the map and the cell's index")
        if given:
            fail(f"--from-map reruns the cell as the map ran it: drop {', '.join(given)}")
        _rerun_cell(from_map, cell, out, as_json)
        return
    try:
        if phases is not None:
            refuse_owned(set_, ("motor.theta_M0",), f"--phases {phases}",
                         "each member's initial phase, 2 pi k / N")
        # the config first: the files it reads are inputs no output may replace
        cfg = config_from_options(preset, config, set_, gravity=gravity, torque=torque,
                                  force=force, duration=duration, dt=dt, motor=motor)
        if out is not None:
            check_output(out, "--out", (".nc", ".csv"))
        if animate_to is not None:
            check_output(animate_to, "--animate", (".mp4", ".gif"))
            if out is not None and out.resolve() == animate_to.resolve():
                raise ConfigError("--out and --animate name the same file")
        check_run_memory(cfg)
        if animate_to is not None:
            from bimodal.views.animation import check_frames

            try:
                check_frames(0.0, cfg.sim.duration, 1.0)
            except ValueError as exc:
                raise ConfigError(f"--animate: {exc}".replace("--speed = 1", "speed 1"))\
                    from None
    except BimodalError as exc:
        fail_error(exc)

    import warnings

    from bimodal.simulation.engine import (
        AccuracyWarning,
        SimulationDiverged,
        SimulationInterrupted,
        accuracy_warnings,
    )
    from bimodal.simulation.engine import simulate as run_sim

    notes = accuracy_warnings(cfg)
    for note in notes:
        typer.echo(f"warning: {note}", err=True)
    if phases is not None or perturb:
        _simulate_ensemble(cfg, 1 if phases is None else phases, perturb or [], members, seed, out, animate_to,
                           as_json, notes)
        return
    bar = _SimProgress(cfg.sim.duration)
    stopped: SimulationInterrupted | SimulationDiverged | None = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AccuracyWarning)   # printed above
            # nothing to save: the analysis reads the core's arrays (no xarray Dataset)
            result = run_sim(cfg, interruptible=True, progress=bar.update,
                             arrays=out is None and animate_to is None)
    except BimodalError as exc:
        bar.close()
        fail_error(exc)
    except (SimulationDiverged, SimulationInterrupted) as exc:
        stopped, result = exc, exc.result
    finally:
        bar.close()
    problems = []
    saved = False
    if out is not None and result.data.sizes["time"] > 0:
        from bimodal.util import stopping

        try:
            with stopping.deferred():  # a signal now waits for the file to be whole
                result.save(out)
                saved = True
        except OutputError as exc:
            problems.append(str(exc))
    if isinstance(stopped, SimulationDiverged):
        if saved:
            typer.echo(f"saved the partial run to {out}", err=True)
        for p in problems:
            typer.echo(f"error: {p}", err=True)
        fail(str(stopped), code=1)
    if isinstance(stopped, SimulationInterrupted):
        typer.echo(f"{stopped}", err=True)
        typer.echo(f"saved the partial run (marked interrupted) to {out}" if saved else
                   "nothing saved (no --out given)" if out is None else
                   "the partial run was not saved", err=True)
        for p in problems:
            typer.echo(f"error: {p}", err=True)
        raise typer.Exit(130)
    if animate_to is not None:
        try:
            _animate_with_progress(result, animate_to, 1.0)
        except (OutputError, ValueError, RuntimeError) as exc:
            problems.append(f"--animate {str(animate_to)!r}: {exc}")
    _print_metrics(result, cfg, as_json, out if saved else None,
                   animate_to if animate_to is not None and not problems else None)
    if problems:
        for p in problems:
            typer.echo(f"error: {p}", err=True)
        raise typer.Exit(1)


class _SimProgress:
    """A progress bar in simulated seconds on stderr, shown once a run takes over 1 s."""

    def __init__(self, total: float):
        self.total = total
        self.bar = None
        self.t0 = time.monotonic()

    def update(self, t: float) -> None:
        if self.bar is None:
            if time.monotonic() - self.t0 < 1.0:
                return
            from tqdm import tqdm

            self.bar = tqdm(total=self.total, unit="s", desc="simulate", leave=False,
                            file=sys.stderr, bar_format="{desc}: {percentage:3.0f}%|{bar}|"
                            " {n:.4g}/{total:.4g} s simulated [{elapsed}<{remaining}]")
        self.bar.update(t - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


_DISPLAY_UNITS = {"m": ("mm", 1e3), "m/s": ("mm/s", 1e3)}
"""Units shown on the terminal (SI inside, millimetres for a robot this size)."""


def _rerun_cell(path: Path, cell: str, out: Path | None, as_json: bool) -> None:
    """``simulate --from-map MAP --cell I,J``: the cell run as the sweep ran it."""
    from bimodal.sweep import load_map
    from bimodal.sweep.rerun import cell_config, cell_task, parse_cell
    from bimodal.util.outputs import OutputError, check_output

    try:
        ds = load_map(path)
        task = cell_task(ds, parse_cell(cell))
        cfg = cell_config(task)
        if out is not None:
            check_output(out, "--out", (".nc", ".csv"))
    except BimodalError as exc:
        fail_error(exc)
    from bimodal.simulation.engine import SimulationDiverged
    from bimodal.simulation.engine import simulate as run_sim

    try:
        result = run_sim(cfg, steady=task.policy.steady(cfg))
    except SimulationDiverged as exc:
        fail(f"the cell diverged as it did in the sweep: {exc}", code=1)
    except BimodalError as exc:
        fail_error(exc)
    saved = None
    if out is not None:
        try:
            result.save(out)
            saved = out
        except OutputError as exc:
            fail(str(exc), code=1)
    _print_metrics(result, cfg, as_json, saved, None)


def _print_metrics(result, cfg, as_json: bool, out: Path | None, animation: Path | None) -> None:
    from bimodal.simulation.engine import accuracy_warnings

    m = result.metrics()
    if as_json:
        payload = {k: v for k, v in m.to_dict().items() if k != "extra"}
        payload.update({"warnings": accuracy_warnings(cfg), "config": cfg.to_dict()})
        if m.extra.get("notes"):
            payload["notes"] = m.extra["notes"]
        typer.echo(json.dumps(_clean(payload)))
        return
    names = [q.name for q in RUN_QUANTITIES + ROD_QUANTITIES]
    w = max(len(n) for n in names) + 2    # one column for every name, the longest included
    typer.echo(f"{'mode':<{w}}{m.mode}")
    for q in RUN_QUANTITIES + ROD_QUANTITIES:
        value = getattr(m, q.name)
        unit, scale = _DISPLAY_UNITS.get(q.unit, (q.unit, 1.0))
        values = value if isinstance(value, list) else [value]
        if q.name == "hop_distance" and not math.isfinite(value):
            # NaN says nothing: say why there is no distance
            text = ("not landed within the run" if m.hop else "no hop")
            typer.echo(f"{q.name:<{w}}{text}")
            continue
        text = ", ".join(f"{v * scale:.4g}" for v in values)
        typer.echo(f"{q.name:<{w}}{text}" + ("" if unit == "-" else f" {unit}"))
    typer.echo(f"{'window':<{w}}{m.window.start:.3g}-{m.window.end:.3g} s")
    if m.hop:
        h = m.hop
        launch = (f"edge contact {h['contact_time']:.4g} s" if h.get("from_corner", 1.0)
                  else "launched from a rod (no corner strike)")
        typer.echo(f"{'hop':<{w}}{launch}, lift-off {h['time']:.4g} s,"
                   f" {h['velocity'] * 1e3:.4g} mm/s at {h['angle_deg']:.4g} deg"
                   f" (vx {h['vx'] * 1e3:.4g}, vy {h['vy'] * 1e3:.4g} mm/s)"
                   + (f", contact angle {h['contact_angle_deg']:.4g} deg"
                      if math.isfinite(h.get("contact_angle_deg", math.nan)) else ""))
        if h.get("landing_time") is not None:
            typer.echo(f"{'landing':<{w}}at {h['landing_time']:.4g} s, {m.hop_distance * 1e3:.4g} mm"
                       f" along the ground, attitude {h['landing_theta']:+.3g} rad; at the end"
                       f" {h['end_theta']:+.3g} rad: {'tipped over' if h['tipped'] else 'upright'}")
        else:
            typer.echo(f"{'landing':<{w}}none: the run ended in flight at {result.time[-1]:.4g} s"
                       " (raise sim.duration or set sim.stop_after_landing)")
    if math.isfinite(m.energy_J):
        kind = "mechanical work (ideal motor)" if cfg.motor.model == "ideal" else "electrical"
        typer.echo(f"{'':<{w}}(energy_J: {kind})")
    for note in (m.extra or {}).get("notes", []):
        typer.echo(f"{'note':<{w}}{note}")
    typer.echo(f"F_Md = {cfg.F_Md:.4g} N, T_Md = {cfg.command.T_Md:.4g} N m, "
               f"g = {cfg.environment.gravity:.4g} G, dt = {cfg.sim.dt:g} s")
    if out is not None:
        typer.echo(f"saved {out}")
    if animation is not None:
        typer.echo(f"saved {animation}")


def parse_perturb(items: list[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            sd = float(value)
        except ValueError:
            sd = None
        if not sep or not key.strip() or sd is None:
            raise ConfigError(f"--perturb {item!r}: expected KEY=SD with a number, e.g."
                              " body.com_x=1e-3")
        out[key.strip()] = sd
    return out


def _simulate_ensemble(cfg, phases: int, perturb: list[str], members: int, seed: int | None,
                       out: Path | None, animate_to: Path | None, as_json: bool,
                       notes: list[str]) -> None:
    import warnings

    from bimodal.simulation.engine import AccuracyWarning, SimulationDiverged
    from bimodal.simulation.ensemble import simulate_ensemble

    try:
        if out is not None or animate_to is not None:
            raise ConfigError("--out and --animate save one run: drop them with --phases or"
                              " --perturb (or save members with the Python API)")
        spec = parse_perturb(perturb)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AccuracyWarning)   # printed above
            ens = simulate_ensemble(cfg, phases=phases, perturb=spec, members=members,
                                    seed=seed)
    except BimodalError as exc:
        fail_error(exc)
    except SimulationDiverged as exc:
        fail(str(exc), code=1)
    summary = ens.summary()
    if as_json:
        summary["warnings"] = notes
        summary["config"] = cfg.to_dict()
        typer.echo(json.dumps(_clean(summary)))
        return
    e = summary["ensemble"]
    ms = e["metrics"]
    typer.echo(f"ensemble        {e['n']} members ({phases} phases"
               + (f" x {members} draws, seed {seed}" if spec else "") + ")")
    typer.echo("mode            " + ", ".join(f"{k} {v:.0%}" for k, v in e["mode_fraction"].items()))
    v = ms["velocity_x"]
    typer.echo(f"velocity_x      {v['mean'] * 1e3:.4g} +- {v['sd'] * 1e3:.2g} mm/s"
               f"  (min {v['min'] * 1e3:.4g}, max {v['max'] * 1e3:.4g})")
    if cfg.terrain.kind != "flat":
        v = ms["velocity_ground"]
        typer.echo(f"along ground    {v['mean'] * 1e3:.4g} +- {v['sd'] * 1e3:.2g} mm/s"
                   f"  (terrain.kind = {cfg.terrain.kind}; docs/terrain.md)")
    h = ms["max_tip_height"]
    typer.echo(f"max tip height  {h['mean'] * 1e3:.4g} +- {h['sd'] * 1e3:.2g} mm")
    if e["hop"]:
        hp = e["hop"]
        typer.echo(f"hop             {hp['n_hopped']} of {e['n']} hopped:"
                   f" {hp['velocity']['mean'] * 1e3:.4g} +- {hp['velocity']['sd'] * 1e3:.2g} mm/s"
                   f" at {hp['angle_deg']['mean']:.4g} +- {hp['angle_deg']['sd']:.2g} deg,"
                   f" contact angle {hp['contact_angle_deg']['mean']:.4g}"
                   f" +- {hp['contact_angle_deg']['sd']:.2g} deg")


def _animate_with_progress(result, out: Path, speed: float) -> None:
    from tqdm import tqdm

    bar = tqdm(total=None, unit="frame", desc="animate", leave=False, file=sys.stderr)

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    try:
        result.animate(out, speed=speed, progress=progress)
    finally:
        bar.close()


@app.command(rich_help_panel="Look at results")
def animate(
    run: Annotated[Path, typer.Argument(metavar="RUN", help="a saved run: RUN.nc or RUN.csv")],
    out: Annotated[Path, typer.Option(help="FILE.mp4 or FILE.gif")],
    speed: Annotated[float, typer.Option(help="simulated seconds per video second")] = 1.0,
) -> None:
    """Animate a saved run: body, deformed rods, eccentric phase, contacts, time stamp."""
    from bimodal.simulation.result import load_result
    from bimodal.util.outputs import OutputError, check_output
    from bimodal.views.animation import check_frames

    try:
        check_output(out, "--out", (".mp4", ".gif"))
        if not (speed > 0 and math.isfinite(speed)):
            raise ConfigError(f"--speed = {speed!r} is out of range: must be a finite number > 0")
        try:
            result = load_result(run)
        except FileNotFoundError as exc:
            raise ConfigError(str(exc)) from None
        t = result.time
        if len(t) == 0:
            raise ConfigError(f"run {str(run)!r} has no samples")
        from bimodal.views.animation import check_drawable

        check_drawable(result.data, f"run {str(run)!r}")
        try:
            check_frames(float(t[0]), float(t[-1]), speed)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
    except BimodalError as exc:
        fail_error(exc)
    try:
        _animate_with_progress(result, out, speed)
    except OutputError as exc:
        fail(str(exc), code=1)
    typer.echo(f"saved {out}")


@app.command(rich_help_panel="Run the model")
def reproduce(
    out: Annotated[Path, typer.Option(help="output folder")] = Path("reproduce-out"),
    quick: Annotated[bool, typer.Option(help="coarser map, shorter runs (under 2 minutes)")] = False,
    only: Annotated[str | None, typer.Option(help="comma-separated steps, e.g. fig8,fig15")] = None,
    executor: Annotated[str, typer.Option(help="executor of the map sweep: process, serial or dask")] = "process",
    phases: Annotated[int, typer.Option(help="initial eccentric phases behind every claim (ensemble means and sd)")] = 8,
    config: Annotated[Path | None, typer.Option(help="TOML applied over every preset the figures use (e.g. a geometry from identify geometry)")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override over every preset, section.key=value (repeatable)")] = None,
) -> None:
    """Every simulated figure of the paper (PNG + SVG) and OUT/report.html."""
    from bimodal.apps.reproduce import reproduce as run_reproduce
    from bimodal.util.outputs import OutputError

    steps = [s.strip() for s in only.split(",") if s.strip()] if only else None
    try:
        summary = run_reproduce(out, quick=quick, only=steps, executor=executor, progress=True,
                                phases=phases, config=config, overrides=set_ or [])
    except BimodalError as exc:
        fail_error(exc)
    except OutputError as exc:
        fail(str(exc), code=1)
    claims = summary["claims"]
    n_pass = sum(c["passed"] for c in claims)
    for c in claims:
        mark = "pass" if c["passed"] else "FAIL"
        typer.echo(f"[{mark}] {c['figure']}: {c['statement']}: paper {c['paper']}, ours {c['ours']}")
    typer.echo(f"{n_pass} of {len(claims)} checks pass; {len(summary['figures'])} figures;"
               f" report {summary['report']} ({summary['elapsed']:.0f} s)")
