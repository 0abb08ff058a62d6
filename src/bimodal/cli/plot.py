"""CLI command ``bimodal plot run`` (registered once by cli/__init__.py): time series of one run."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bimodal.errors import BimodalError

from .app import fail, fail_error
from .sweep import plot_app

DEFAULT_VARS = "x,y,theta,tip_y,N,omega_M"


@plot_app.command("run")
def plot_run_cmd(
    path: Annotated[Path, typer.Argument(help="a saved run: RUN.nc or RUN.csv")],
    out: Annotated[Path | None, typer.Option(help="image file (.png, .pdf, .svg); default RUN.png")] = None,
    vars_: Annotated[str, typer.Option("--vars", help="comma-separated variables, one panel each (see 'bimodal plot run --help')")] = DEFAULT_VARS,
    rod: Annotated[int | None, typer.Option(help="only this rod for per-rod variables (default: all, one colour each)")] = None,
    window: Annotated[bool, typer.Option(help="shade the steady analysis window")] = True,
    dpi: Annotated[int, typer.Option(help="resolution of raster images")] = 130,
) -> None:
    """Time series of one run, one panel per variable, the steady window shaded.

    Variables: x y theta vx vy omega theta_M omega_M F_Mx F_My T_react energy F_gx F_gy
    corner_contacts, and per rod root_x root_y tip_x tip_y dphi1 dphi2 N F_f contact
    slip_count air_time friction_work U. Lengths in mm, angles in deg, motor speed in Hz.
    """
    from bimodal.simulation.result import load_result

    dest = out if out is not None else path.with_suffix(".png")
    names = [v.strip() for v in vars_.split(",") if v.strip()]
    try:
        result = load_result(path)
    except BimodalError as exc:
        fail_error(exc)
    except (FileNotFoundError, ValueError, OSError, KeyError) as exc:
        fail(f"cannot read run {str(path)!r}: {exc}")
    try:
        fig = result.plot(names, rod=rod, shade_window=window)
        fig.savefig(dest, dpi=dpi)
    except BimodalError as exc:
        fail_error(exc)
    except ValueError as exc:  # matplotlib: unknown image format and the like
        fail(f"--out {str(dest)!r}: {exc}")
    finally:
        import matplotlib.pyplot as plt

        plt.close("all")
    typer.echo(f"saved {dest}")
