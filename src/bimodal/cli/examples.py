"""CLI command ``bimodal example-data`` (registered once by cli/__init__.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import app, fail


@app.command("example-data", rich_help_panel="The lab")
def example_data(
    out: Annotated[Path, typer.Argument(metavar="DIR", help="folder to write into (created)")],
) -> None:
    """Write small SIMULATED sample inputs to try compare, track and identify at once.

    A motion-capture CSV, a tracking video and a drop recording, all simulated."""
    from bimodal.apps.example_data import write_example_data
    from bimodal.errors import BimodalError
    from bimodal.util.outputs import OutputError, check_output, describe_os_error

    try:
        # before the work; first the name's length (a name too long made exists() raise)
        check_output(out, "OUT", directory=True)
    except BimodalError as exc:
        fail(str(exc))
    try:
        files = write_example_data(out)
    except OutputError as exc:
        fail(str(exc), code=1)
    except OSError as exc:
        fail(f"cannot write into {str(out)!r}: {describe_os_error(exc)}", code=1)
    for p in (files.mocap, files.config, files.video, files.drop, files.readme):
        typer.echo(f"saved {p}")
    typer.echo(f"(simulated, not measured) try: bimodal compare {files.mocap} --config {files.config}")
    typer.echo(f"more commands in {files.readme}")
