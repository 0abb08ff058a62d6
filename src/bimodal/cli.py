"""Command-line interface: a thin shell over the API.

Errors in the input exit with status 2 and a one-line message, no traceback.
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Annotated

import typer

from .params import ConfigError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Simulate, analyse and show the bimodal mobility of a microgravity robot.")


@app.callback()
def _root() -> None:
    """Simulate, analyse and show the bimodal mobility of a microgravity robot."""


def fail(message: str, code: int = 2) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _clean(o):
    """Replace non-finite floats by None so the JSON is standard."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    return o


def config_from_options(preset: str | None, config: Path | None, set_: list[str] | None, *,
                        gravity: str | None = None, torque: float | None = None,
                        force: float | None = None, duration: float | None = None,
                        dt: float | None = None, motor: str | None = None):
    """The configuration the shared options describe: preset, then file, then ``--set``,
    then the short options (gravity in G or a body name, T_Md, F_Md the preset's way, ...)."""
    from .config_io import build_config
    from .gravity import parse_gravity

    cfg = build_config(preset, config, set_ or [])
    if gravity is not None:
        cfg = cfg.replace(**{"environment.gravity": parse_gravity(gravity)})
    if torque is not None:
        cfg = cfg.replace(**{"command.T_Md": torque})
    if force is not None:
        cfg = cfg.with_force(force)
    for key, value in (("sim.duration", duration), ("sim.dt", dt), ("motor.model", motor)):
        if value is not None:
            cfg = cfg.replace(**{key: value})
    return cfg


@app.command()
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
) -> None:
    """Run one simulation and print its metrics.

    Ctrl-C (or SIGTERM) stops a long run within a second: the part computed is saved to
    --out (marked interrupted) and the command exits with status 130.
    """
    from .outputs import OutputError, check_output
    from .resources import check_run_memory

    try:
        if out is not None:
            check_output(out, "--out", (".nc", ".csv"))
        if animate_to is not None:
            check_output(animate_to, "--animate", (".mp4", ".gif"))
            if out is not None and out.resolve() == animate_to.resolve():
                raise ConfigError("--out and --animate name the same file")
        cfg = config_from_options(preset, config, set_, gravity=gravity, torque=torque,
                                  force=force, duration=duration, dt=dt, motor=motor)
        check_run_memory(cfg)
        if animate_to is not None:
            from .animation import check_frames

            try:
                check_frames(0.0, cfg.sim.duration, 1.0)
            except ValueError as exc:
                raise ConfigError(f"--animate: {exc}".replace("--speed = 1", "speed 1"))\
                    from None
    except ConfigError as exc:
        fail(str(exc))

    from .simulation import SimulationDiverged, SimulationInterrupted
    from .simulation import simulate as run_sim

    bar = _SimProgress(cfg.sim.duration)
    stopped: SimulationInterrupted | SimulationDiverged | None = None
    try:
        result = run_sim(cfg, interruptible=True, progress=bar.update)
    except ConfigError as exc:
        bar.close()
        fail(str(exc))
    except (SimulationDiverged, SimulationInterrupted) as exc:
        stopped, result = exc, exc.result
    finally:
        bar.close()
    problems = []
    saved = False
    if out is not None and result.data.sizes["time"] > 0:
        try:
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


def _print_metrics(result, cfg, as_json: bool, out: Path | None, animation: Path | None) -> None:
    m = result.metrics()
    if as_json:
        payload = {"mode": m.mode, "velocity_x": m.velocity_x, "max_tip_height": m.max_tip_height,
                   "contact_fraction": m.contact_fraction, "stick_slip_hz": m.stick_slip_hz,
                   "stick_rate_hz": m.stick_rate_hz,
                   "hop": m.hop, "window": [m.window.start, m.window.end],
                   "config": cfg.to_dict()}
        if m.extra.get("notes"):
            payload["notes"] = m.extra["notes"]
        typer.echo(json.dumps(_clean(payload)))
        return
    typer.echo(f"mode            {m.mode}")
    typer.echo(f"velocity_x      {m.velocity_x * 1e3:.4g} mm/s  (window {m.window.start:.3g}"
               f"-{m.window.end:.3g} s)")
    typer.echo(f"max tip height  {m.max_tip_height * 1e3:.4g} mm")
    typer.echo("contact         " + ", ".join(f"{c:.3f}" for c in m.contact_fraction)
               + "  (fraction of time each tip touches)")
    typer.echo("stick-slip      " + ", ".join(f"{f:.3g}" for f in m.stick_slip_hz) + " Hz")
    if m.hop:
        h = m.hop
        typer.echo(f"hop             edge contact {h['contact_time']:.4g} s, lift-off {h['time']:.4g} s,"
                   f" {h['velocity'] * 1e3:.4g} mm/s at {h['angle_deg']:.4g} deg"
                   f" (vx {h['vx'] * 1e3:.4g}, vy {h['vy'] * 1e3:.4g} mm/s),"
                   f" contact angle {h['contact_angle_deg']:.4g} deg")
    for note in (m.extra or {}).get("notes", []):
        typer.echo(f"note            {note}")
    typer.echo(f"F_Md = {cfg.F_Md:.4g} N, T_Md = {cfg.command.T_Md:.4g} N m, "
               f"g = {cfg.environment.gravity:.4g} G, dt = {cfg.sim.dt:g} s")
    if out is not None:
        typer.echo(f"saved {out}")
    if animation is not None:
        typer.echo(f"saved {animation}")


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


@app.command()
def animate(
    run: Annotated[Path, typer.Argument(help="a saved run: RUN.nc or RUN.csv")],
    out: Annotated[Path, typer.Option(help="FILE.mp4 or FILE.gif")],
    speed: Annotated[float, typer.Option(help="simulated seconds per video second")] = 1.0,
) -> None:
    """Animate a saved run: body, deformed rods, eccentric phase, contacts, time stamp."""
    from .animation import check_frames
    from .outputs import OutputError, check_output
    from .result import load_result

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
        try:
            check_frames(float(t[0]), float(t[-1]), speed)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
    except ConfigError as exc:
        fail(str(exc))
    try:
        _animate_with_progress(result, out, speed)
    except OutputError as exc:
        fail(str(exc), code=1)
    typer.echo(f"saved {out}")


@app.command()
def reproduce(
    out: Annotated[Path, typer.Option(help="output folder")] = Path("reproduce-out"),
    quick: Annotated[bool, typer.Option(help="coarser map, shorter runs (under 2 minutes)")] = False,
    only: Annotated[str | None, typer.Option(help="comma-separated steps, e.g. fig8,fig15")] = None,
    executor: Annotated[str, typer.Option(help="executor of the map sweep: process, serial or dask")] = "process",
) -> None:
    """Every simulated figure of the paper (PNG + SVG) and OUT/report.html."""
    from .outputs import OutputError
    from .reproduce import reproduce as run_reproduce

    steps = [s.strip() for s in only.split(",") if s.strip()] if only else None
    try:
        summary = run_reproduce(out, quick=quick, only=steps, executor=executor, progress=True)
    except ConfigError as exc:
        fail(str(exc))
    except OutputError as exc:
        fail(str(exc), code=1)
    claims = summary["claims"]
    n_pass = sum(c["passed"] for c in claims)
    for c in claims:
        mark = "pass" if c["passed"] else "FAIL"
        typer.echo(f"[{mark}] {c['figure']}: {c['statement']}: paper {c['paper']}, ours {c['ours']}")
    typer.echo(f"{n_pass} of {len(claims)} checks pass; {len(summary['figures'])} figures;"
               f" report {summary['report']} ({summary['elapsed']:.0f} s)")


def main() -> None:
    """Entry point of the ``bimodal`` console script.

    Commands report bad input themselves (status 2). What still escapes them ends
    here as one line, never a traceback: bad input (2), a failed write (1), Ctrl-C
    (130), or an internal error (1; ``BIMODAL_DEBUG=1`` shows the traceback).
    """
    import click

    from .outputs import OutputError

    try:
        try:
            app()
        except SystemExit as exc:
            # click turns Ctrl-C outside our handlers into "Aborted!" and status 1; the
            # shell convention (and the rest of this CLI) is 130
            if exc.code == 1 and isinstance(exc.__context__, click.Abort):
                sys.exit(130)
            raise
    except ConfigError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(2)
    except OutputError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except Exception as exc:
        if os.environ.get("BIMODAL_DEBUG"):
            raise
        text = (str(exc).strip().splitlines() or [""])[0][:300]
        typer.echo(f"error: internal error: {type(exc).__name__}: {text} (please report it;"
                   " BIMODAL_DEBUG=1 shows the traceback)", err=True)
        sys.exit(1)

# Commands kept in their own modules register themselves on `app` when imported:
# cli_sweep (sweep, plot), cli_experiment (testbed, compare, track, identify).
from . import cli_experiment, cli_sweep  # noqa: E402,F401
