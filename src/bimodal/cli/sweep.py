"""CLI commands ``bimodal sweep`` and ``bimodal plot map`` (registered once by cli/__init__.py).

Heavy imports (xarray, Dask, matplotlib) happen inside the commands, so ``bimodal --help``
stays fast.
"""

from __future__ import annotations

import signal
import time
from pathlib import Path
from typing import Annotated

import typer

from bimodal.errors import BimodalError
from bimodal.model.params import ConfigError
from bimodal.util import stopping

from .app import app, config_from_options, fail, fail_error, refuse_owned


def _plot_group() -> typer.Typer:
    """The ``plot`` sub-app: reuse one another module registered already, else make it."""
    for info in app.registered_groups:
        if info.name == "plot" and info.typer_instance is not None:
            return info.typer_instance
    group = typer.Typer(add_completion=False, no_args_is_help=True,
                        help="Plot results: run (time series of one run), map (the mode map of a sweep).")
    app.add_typer(group, name="plot", rich_help_panel="Look at results")
    return group


plot_app = _plot_group()


@app.command(rich_help_panel="Run the model")
def sweep(
    grid: Annotated[list[str], typer.Option("--grid", help="axis NAME=start:stop:step (inclusive) or NAME=v1,v2,...; NAME is force, torque, gravity or a dotted config key (repeatable)")],
    out: Annotated[Path, typer.Option(help="result file: MAP.nc (netCDF) or MAP.zarr (needs zarr)")],
    preset: Annotated[str | None, typer.Option(help="hopping (Sec. 4.2.1, the Fig. 17 setup) or vibration (Sec. 3.1.1)")] = "hopping",
    config: Annotated[Path | None, typer.Option(help="TOML config file (applied over the preset)")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override, section.key=value (repeatable)")] = None,
    force: Annotated[float | None, typer.Option(help="F_Md in N for every cell (when force is not an axis)")] = None,
    torque: Annotated[float | None, typer.Option(help="T_Md in N m for every cell")] = None,
    gravity: Annotated[str | None, typer.Option(help="gravity in G (or a body name) for every cell")] = None,
    dt: Annotated[float | None, typer.Option(help="time step in s")] = None,
    motor: Annotated[str | None, typer.Option(help="motor model: ideal or pid")] = None,
    executor: Annotated[str, typer.Option(help="process (local pool, default), serial or dask (LocalCluster on 127.0.0.1)")] = "process",
    workers: Annotated[int | None, typer.Option(help="worker processes (default: usable cores)")] = None,
    scheduler: Annotated[str | None, typer.Option(help="use a running Dask cluster, tcp://HOST:PORT")] = None,
    resume: Annotated[bool, typer.Option(help="finish an interrupted sweep: run only the cells missing from its checkpoint")] = False,
    overwrite: Annotated[bool, typer.Option(help="discard an existing checkpoint and start again")] = False,
    keep_checkpoint: Annotated[bool, typer.Option(help="keep OUT.checkpoint.jsonl after the result is written")] = False,
    cap: Annotated[float, typer.Option(help="longest simulated time of a cell in s")] = 60.0,
    window_min: Annotated[float, typer.Option(help="shortest steady window in s")] = 1.0,
    window_periods: Annotated[float, typer.Option(help="steady window in motor periods")] = 10.0,
    duration: Annotated[float | None, typer.Option(help="simulate every cell this long (s) instead of adapting")] = None,
    progress: Annotated[bool, typer.Option(help="progress bar with ETA on stderr")] = True,
    phases: Annotated[int | None, typer.Option(help="run every cell from N initial eccentric phases evenly spaced over a turn (adds a member dimension and per-cell mean, sd and mode fractions)")] = None,
    steady_stop: Annotated[bool, typer.Option(help="end a cell once its steady state has converged (docs/sweeps.md, 'Ending converged cells early'); --no-steady-stop runs every cell that does not hop to its end")] = True,
) -> None:
    """Run a parameter sweep (one simulation per grid cell) and save the map.

    Example (Fig. 17): bimodal sweep --preset hopping --gravity 1.25e-3
    --grid force=0:10:0.5 --grid torque=0:0.03:0.0015 --out map.nc
    """

    from bimodal.util.outputs import OutputError, check_output

    try:
        # the config first: the files it reads are inputs no output may replace
        cfg = config_from_options(preset, config, set_, gravity=gravity, torque=torque,
                                  force=force, dt=dt, motor=motor)
        check_output(out, "--out", (".nc", ".zarr"))
        from bimodal.sweep import checkpoint_path
        from bimodal.util.outputs import check_name

        check_name(checkpoint_path(out), f"--out {str(out)!r} (its checkpoint"
                   f" {checkpoint_path(out).name!r})", extra=0)
        if out.suffix == ".zarr":
            from bimodal.sweep.dataset import require_zarr

            require_zarr()
        if resume and overwrite:
            raise ConfigError("--resume and --overwrite exclude each other")
        if scheduler is not None:
            _check_scheduler(scheduler)
        if workers is not None and workers < 1:
            raise ConfigError(f"--workers = {workers} is out of range: must be >= 1")
        from bimodal.sweep import DurationPolicy, Grid

        g_axes = Grid.from_options(grid)
        axis_keys = tuple(a.key for a in g_axes.axes)
        if phases is not None:
            refuse_owned(set_, ("motor.theta_M0",), f"--phases {phases}",
                         "each member's initial phase, 2 pi k / N")
        refuse_owned(set_, (*axis_keys, "sim.duration"), "bimodal sweep",
                     "the --grid axes, and each cell's duration: --duration fixes it,"
                     " --cap bounds it")
        for opt, value, key in (("--torque", torque, "command.T_Md"),
                                ("--force", force, "command.F_Md"),
                                ("--gravity", gravity, "environment.gravity"),
                                ("--dt", dt, "sim.dt"), ("--motor", motor, "motor.model")):
            if value is not None and key in axis_keys:
                raise ConfigError(f"{opt} {value} and a --grid axis both set {key}: give one"
                                  " of them")
        g = g_axes
        if phases is not None:
            from bimodal.sweep import with_phase_axis

            g = Grid.from_mapping(with_phase_axis(g_axes, phases))   # as the sweep runs it
        policy = DurationPolicy(cap=cap, window_min=window_min, window_periods=window_periods,
                                fixed=duration, steady_stop=steady_stop)
        _check_memory(cfg, g, policy, workers, executor, scheduler)
    except BimodalError as exc:
        fail_error(exc)

    from bimodal.sweep import (
        CheckpointError,
        SweepFailed,
        SweepInterrupted,
        checkpoint_path,
        load_map,
        save_map,
        sweep_fingerprint,
    )
    from bimodal.sweep import sweep as run_sweep

    ck = checkpoint_path(out)
    fp = sweep_fingerprint(cfg, g, policy)
    if out.exists() and not ck.exists():
        # the checkpoint is removed once the map is written: this may be done already,
        # or the file may belong to another sweep, which a new one must not overwrite
        from bimodal.util.outputs import forget_input

        try:
            old_fp = load_map(out).attrs.get("fingerprint")
        except BimodalError:
            old_fp = None
        forget_input(out)  # read to decide whether it may be replaced, not an input
        if old_fp == fp and resume:
            typer.echo(f"{out} is already complete for this sweep: nothing to resume")
            return
        if old_fp != fp and not overwrite:
            what = ("a map of a different sweep" if old_fp is not None else
                    "a file that is not a bimodal map")
            fail(f"--out {str(out)!r} already holds {what}: pass --overwrite to replace it, or"
                 " choose another --out")
    typer.echo(f"sweep: {g.n_cells} cells ({' x '.join(f'{a.size} {a.name}' for a in g.axes)}),"
               f" executor {('dask ' + scheduler) if scheduler else executor}, checkpoint {ck}",
               err=True)
    old = signal.signal(signal.SIGTERM, stopping.handler)
    t0 = time.perf_counter()
    try:
        ds = run_sweep(cfg, g_axes, executor, max_workers=workers, scheduler=scheduler,
                       checkpoint=ck, resume=resume, overwrite=overwrite, progress=progress,
                       cap=cap, window_min=window_min, window_periods=window_periods,
                       duration=duration, phases=phases, steady_stop=steady_stop)
    except SweepInterrupted as exc:
        typer.echo(f"\n{exc}", err=True)
        raise typer.Exit(130) from None
    except (CheckpointError, ConfigError) as exc:
        fail(str(exc))
    except SweepFailed as exc:  # a broken pool or a lost cluster: keep what is done
        fail(str(exc), code=1)
    finally:
        signal.signal(signal.SIGTERM, old)
    wall = time.perf_counter() - t0
    try:
        with stopping.deferred():  # a signal now waits for the map to be whole
            save_map(ds, out)
    except (OutputError, ConfigError) as exc:
        fail(f"{exc} (the finished cells are kept in {ck}; run the same command with --resume"
             " once the cause is fixed to write them)", code=1)
    if not keep_checkpoint:
        ck.unlink(missing_ok=True)
    _summary(ds, wall, out)
    if ds.attrs["n_ok"] == 0:
        fail(f"every one of the {g.n_cells} cells failed (see the messages above); the map"
             f" {out} records why", code=1)


def _check_scheduler(address: str) -> None:
    """Refuse a scheduler address that is not PROTOCOL://HOST:PORT before any work."""
    import re

    m = re.fullmatch(r"(tcp|tls|ws|wss|inproc|ucx)://([^\s:/]+|\[[0-9a-fA-F:]+\]):(\d{1,5})",
                     address.strip())
    if m is None or not 0 < int(m.group(3)) < 65536:
        raise ConfigError(f"--scheduler {address!r} must look like tcp://HOST:PORT (port 1 to"
                          " 65535)")


def _check_memory(cfg, g, policy, workers: int | None, executor: str,
                  scheduler: str | None) -> None:
    """Refuse a grid or a cell duration that cannot fit in memory, before any cell."""
    from bimodal.simulation.resources import check_grid_memory, check_run_memory
    from bimodal.sweep.executors import default_workers

    check_grid_memory(g.n_cells)
    longest = policy.fixed if policy.fixed is not None else policy.cap
    n = 1 if executor == "serial" else (workers or default_workers())
    if scheduler is None:  # on a remote cluster the memory is not this machine's
        check_run_memory(cfg.replace(**{"sim.duration": longest}), workers=min(n, g.n_cells),
                         what="the longest cell")


def _summary(ds, wall: float, out: Path) -> None:
    from bimodal.sweep import decode

    modes = decode(ds["mode"]).values.ravel()
    names, counts = (list(x) for x in zip(*sorted(
        {m: int((modes == m).sum()) for m in set(modes)}.items()), strict=True))
    typer.echo(f"cells           {ds.attrs['n_ok']} ok, {ds.attrs['n_diverged']} diverged,"
               f" {ds.attrs['n_error']} error  ({wall:.1f} s)")
    typer.echo("modes           " + ", ".join(f"{n} {c}" for n, c in zip(names, counts,
                                                                          strict=True)))
    status = ds["status"].values.ravel()
    msgs = ds["message"].values.ravel()
    shown = 0
    for s, m in zip(status, msgs, strict=True):
        if s != 0 and shown < 3:
            typer.echo(f"  {m}")
            shown += 1
    typer.echo(f"saved {out}")


@plot_app.command("map")
def plot_map_cmd(
    path: Annotated[Path, typer.Argument(metavar="MAP", help="sweep result (MAP.nc or MAP.zarr)")],
    out: Annotated[Path, typer.Option(help="image file, e.g. fig17.png (or .pdf, .svg)")],
    x: Annotated[str | None, typer.Option("--x", help="axis across (default: force)")] = None,
    y: Annotated[str | None, typer.Option("--y", help="axis up (default: torque)")] = None,
    var: Annotated[str, typer.Option(help="variable coloured")] = "velocity",
    title: Annotated[str | None, typer.Option(help="figure title")] = None,
    dpi: Annotated[int, typer.Option(help="resolution of raster images")] = 150,
    probability: Annotated[str | None, typer.Option(help="ensemble map (--phases): colour the probability of this mode, e.g. rotational-hopping")] = None,
) -> None:
    """Fig. 17(b)-style map of a sweep result.

    Velocity colours over F_Md and T_Md, the vibration-propulsion region outlined, mode
    markers. One axis: a line plot; three or more: facets (see --x, --y). A sweep run with
    --phases shows the majority mode (markers) and the mean velocity, or with --probability
    MODE the fraction of initial phases that end in MODE.
    """
    from bimodal.sweep import load_map
    from bimodal.util.outputs import FIGURE_SUFFIXES, OutputError, check_output
    from bimodal.views.plotting_map import plot_map

    try:
        check_output(out, "--out", FIGURE_SUFFIXES)
        from bimodal.cli.plot import MAX_DPI, MIN_DPI

        if not MIN_DPI <= dpi <= MAX_DPI:
            raise ConfigError(f"--dpi = {dpi} is out of range: must be between {MIN_DPI} and"
                              f" {MAX_DPI}")
        ds = load_map(path)
    except BimodalError as exc:
        fail_error(exc)
    try:
        from bimodal.sweep import majority_view

        if probability is not None:
            if "mode_fraction" not in ds:
                raise ConfigError(f"--probability {probability!r}: {path} is not an ensemble"
                                  " map (run the sweep with --phases N)")
            classes = [str(c) for c in ds["mode_class"].values]
            if probability not in classes:
                raise ConfigError(f"--probability {probability!r} is not a mode of this map:"
                                  f" choose one of {', '.join(classes)}")
            var = f"probability of {probability}"
            frac = ds["mode_fraction"].sel(mode_class=probability, drop=True)
            ds = majority_view(ds).assign({var: frac.assign_attrs(
                units="1", long_name=f"fraction of initial phases ending in {probability}")})
        else:
            ds = majority_view(ds)
        plot_map(ds, out, x=x, y=y, var=var, title=title, dpi=dpi)
    except BimodalError as exc:
        fail_error(exc)
    except OutputError as exc:
        fail(str(exc), code=1)
    except ValueError as exc:  # matplotlib: unknown image format and the like
        fail(str(exc))
    typer.echo(f"saved {out}")
