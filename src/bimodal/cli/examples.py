"""CLI command ``bimodal example-data`` (registered once by cli/__init__.py)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import app, fail


@app.command("example-data")
def example_data(
    out: Annotated[Path, typer.Argument(help="folder to write into (created)")],
) -> None:
    """Write small SIMULATED sample inputs (a motion-capture CSV, a tracking video, a drop
    recording) so that compare, track and identify can be tried at once."""
    from bimodal.apps.example_data import write_example_data

    if out.exists() and not out.is_dir():
        fail(f"{str(out)!r} is a file: give a folder")
    try:
        files = write_example_data(out)
    except OSError as exc:
        fail(f"cannot write into {str(out)!r}: {exc}")
    for p in (files.mocap, files.config, files.video, files.drop, files.readme):
        typer.echo(f"saved {p}")
    typer.echo(f"(simulated, not measured) try: bimodal compare {files.mocap} --config {files.config}")
    typer.echo(f"more commands in {files.readme}")
