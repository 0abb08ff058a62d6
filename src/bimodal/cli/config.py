"""CLI commands ``bimodal config show`` and ``bimodal config docs`` (registered once by
cli/__init__.py): the effective configuration as commented TOML, and the key reference."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from bimodal.errors import BimodalError

from .app import app, config_from_options, fail, fail_error

config_app = typer.Typer(add_completion=False, no_args_is_help=True,
                         help="See configurations: the effective TOML, the key reference.")
app.add_typer(config_app, name="config", rich_help_panel="Configuration")


@config_app.command("show")
def show(
    preset: Annotated[str | None, typer.Option(help="vibration (Sec. 3.1.1) or hopping (Sec. 4.2.1)")] = "vibration",
    config: Annotated[Path | None, typer.Option(help="TOML config file (applied over the preset)")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override, section.key=value (repeatable)")] = None,
    force: Annotated[float | None, typer.Option(help="F_Md in N, set as the preset's section does")] = None,
    torque: Annotated[float | None, typer.Option(help="T_Md in N m")] = None,
    gravity: Annotated[str | None, typer.Option(help="gravity in G (or a body name)")] = None,
    duration: Annotated[float | None, typer.Option(help="simulated time in s")] = None,
    dt: Annotated[float | None, typer.Option(help="time step in s")] = None,
    motor: Annotated[str | None, typer.Option(help="motor model: ideal or pid")] = None,
    out: Annotated[Path | None, typer.Option(help="write the TOML to this file instead of printing it")] = None,
) -> None:
    """Print the configuration a run with these options would use, as TOML with each
    key's unit and description; the output is a valid --config file."""
    from bimodal.model.config_doc import annotated_toml
    from bimodal.util.outputs import OutputError, check_output, write_text

    try:
        cfg = config_from_options(preset, config, set_, gravity=gravity, torque=torque,
                                  force=force, duration=duration, dt=dt, motor=motor)
        if out is not None:
            check_output(out, "--out", (".toml",))
    except BimodalError as exc:
        fail_error(exc)
    steps = [f"preset {preset}" if preset else "defaults"]
    if config is not None:
        steps.append(f"file {config}")
    steps += [f"--set {s}" for s in set_ or []]
    steps += [f"--{n} {v}" for n, v in (("force", force), ("torque", torque),
                                         ("gravity", gravity), ("duration", duration),
                                         ("dt", dt), ("motor", motor)) if v is not None]
    text = annotated_toml(cfg, [f"bimodal configuration: {', then '.join(steps)}"])
    if out is None:
        typer.echo(text, nl=False)
        return
    try:
        write_text(out, text)
    except OutputError as exc:
        fail(str(exc), code=1)
    typer.echo(f"saved {out}")


@config_app.command("docs")
def docs() -> None:
    """Print the reference of every key (unit, default, range, the paper's symbol) as
    Markdown: the text of docs/config.md."""
    from bimodal.model.config_doc import markdown

    typer.echo(markdown(), nl=False)
