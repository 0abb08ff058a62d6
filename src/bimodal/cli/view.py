"""CLI command ``bimodal view`` (registered once by cli/__init__.py): the browser viewer."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bimodal.errors import BimodalError

from .app import app, fail, fail_error


@app.command(rich_help_panel="Look at results")
def view(
    path: Annotated[Path, typer.Argument(metavar="FILE", help="a saved run (RUN.nc, RUN.csv) or a sweep map (MAP.nc, MAP.zarr)")],
    out: Annotated[Path | None, typer.Option(help="page to write (default: PATH with the suffix .html)")] = None,
    serve: Annotated[bool, typer.Option("--serve", help="also serve the page on http://127.0.0.1 (loopback only) until Ctrl-C")] = False,
    port: Annotated[int, typer.Option(help="port for --serve (0: any free port)")] = 0,
) -> None:
    """Write a self-contained HTML page that plays a run or explores a sweep map.

    The page needs no network and no server: open it in any browser. A run: the body,
    both rods in their deformed shape (magnified insets), contact states, the eccentric
    weight, the CoM trace, a time slider, play/pause and speed, a scale bar and linked
    time-series panels. A map: colours over two axes, click a cell to see its metrics.
    """
    from bimodal.apps.viewer import make_server, write_view
    from bimodal.apps.viewer import serve as serve_page

    if not 0 <= port <= 65535:
        fail(f"--port = {port} is out of range: must be between 0 and 65535")
    server = None
    if serve:  # the port first: a busy one is refused before the page is built
        try:
            server = make_server(out if out is not None else path.with_suffix(".html"), port)
        except BimodalError as exc:
            fail_error(exc)
    try:
        try:
            page = write_view(path, out)
        except BimodalError as exc:
            fail_error(exc)
        except (OSError, ValueError, KeyError) as exc:
            fail(f"cannot read {str(path)!r}: {exc}")
    except BaseException:
        if server is not None:
            server.server_close()
        raise
    typer.echo(f"saved {page}  (open it in a browser: {page.resolve().as_uri()})")
    if server is not None:
        serve_page(page, port, server)
