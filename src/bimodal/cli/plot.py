"""CLI command ``bimodal plot run`` (registered once by cli/__init__.py): time series of one run."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bimodal.errors import BimodalError

from .app import fail, fail_error
from .sweep import plot_app

DEFAULT_VARS = "x,y,theta,tip_y,N,omega_M"

MAX_DPI = 2400
"""Highest --dpi of a figure (as ``plot map``)."""
MIN_DPI = 20
"""Lowest --dpi: below about 6 the fonts get no pixel at all (FreeType: invalid ppem)."""

MAX_PIXELS = 2.5e8
"""Most pixels of a raster figure (1 GB of RGBA): a larger one exhausts memory."""


def check_pixels(fig, dpi: int) -> None:
    """ConfigError naming --dpi when the figure at ``dpi`` would be too large to draw."""
    from bimodal.model.params import ConfigError

    w, h = fig.get_size_inches()
    px = w * dpi * h * dpi
    if px > MAX_PIXELS or max(w, h) * dpi >= 2**16:
        best = int((MAX_PIXELS / (w * h)) ** 0.5)
        best = min(best, int((2**16 - 1) / max(w, h)))
        raise ConfigError(f"--dpi = {dpi} is out of range: the {w:g} x {h:g} in figure would"
                          f" be {w * dpi:.0f} x {h * dpi:.0f} pixels; use --dpi {best} or"
                          " less")


@plot_app.command("run")
def plot_run_cmd(
    path: Annotated[Path, typer.Argument(metavar="RUN", help="a saved run: RUN.nc or RUN.csv")],
    out: Annotated[Path | None, typer.Option(help="image file (.png, .pdf, .svg); default RUN.png")] = None,
    vars_: Annotated[str, typer.Option("--vars", help="comma-separated variables, one panel each (see 'bimodal plot run --help')")] = DEFAULT_VARS,
    rod: Annotated[int | None, typer.Option(help="only this rod for per-rod variables (default: all, one colour each)")] = None,
    window: Annotated[bool, typer.Option(help="shade the steady analysis window")] = True,
    dpi: Annotated[int, typer.Option(help="resolution of raster images")] = 130,
) -> None:
    """Time series of one run, one panel per variable, the steady window shaded.

    Variables: x y theta vx vy omega theta_M omega_M F_Mx F_My T_react energy F_gx F_gy
    corner_contacts drive_work electrical_energy copper_loss rod_damping_loss
    corner_damping_loss corner_slide_loss tip_friction_loss tip_friction_negative
    energy_drawn s height edge_contacts, and per rod root_x root_y tip_x tip_y dphi1 dphi2
    N F_f contact slip_count air_time friction_work U. Lengths in mm, angles in deg, motor
    speed in Hz.
    """
    from bimodal.model.params import ConfigError
    from bimodal.simulation.result import load_result
    from bimodal.util.outputs import FIGURE_SUFFIXES, OutputError, check_output, save_figure

    dest = out if out is not None else path.with_suffix(".png")
    names = [v.strip() for v in vars_.split(",") if v.strip()]
    try:
        if not MIN_DPI <= dpi <= MAX_DPI:
            raise ConfigError(f"--dpi = {dpi} is out of range: must be between {MIN_DPI} and"
                              f" {MAX_DPI}")
        check_output(dest, "--out", FIGURE_SUFFIXES)
    except BimodalError as exc:
        fail_error(exc)
    try:
        result = load_result(path)
    except BimodalError as exc:
        fail_error(exc)
    except (FileNotFoundError, ValueError, OSError, KeyError) as exc:
        fail(f"cannot read run {str(path)!r}: {exc}")
    try:
        fig = result.plot(names, rod=rod, shade_window=window)
        check_pixels(fig, dpi)
        save_figure(fig, dest, dpi=dpi)
    except OutputError as exc:
        fail(str(exc), code=1)
    except BimodalError as exc:
        fail_error(exc)
    except ValueError as exc:  # matplotlib: unknown image format and the like
        fail(f"--out {str(dest)!r}: {exc}")
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")
    typer.echo(f"saved {dest}")
