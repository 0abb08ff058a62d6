"""The CLI's Typer app, its shared options and the one mapping of errors to exit statuses.

The commands live in the modules beside this one (``run.py``: simulate, animate,
reproduce; ``sweep.py``, ``experiment.py``, ...), registered once in ``cli/__init__.py``.

Errors in the input exit with status 2 and a one-line message, no traceback.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated, NoReturn

import typer

from bimodal.errors import BimodalError
from bimodal.util.outputs import plain_json

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Simulate, analyse and show the bimodal mobility of a microgravity robot.")


def _print_version(value: bool) -> None:
    if value:
        from bimodal import __version__

        typer.echo(f"bimodal {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    ctx: typer.Context,
    version: Annotated[bool, typer.Option("--version", callback=_print_version, is_eager=True,
                                          help="print the version and exit")] = False,
) -> None:
    """Simulate, analyse and show the bimodal mobility of a microgravity robot."""
    # figures are files here, never windows: the shell (not the library) picks the backend
    os.environ.setdefault("MPLBACKEND", "Agg")
    from bimodal.util.outputs import track_inputs

    track_inputs()  # this command's inputs: none of its outputs may replace one
    ctx.call_on_close(lambda: track_inputs(False))


def fail(message: str, code: int = 2) -> NoReturn:
    """Print ``error: message`` on stderr and exit with ``code`` (2: bad input)."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def exit_code(exc: BaseException) -> int:
    """The CLI status of an error: its class's ``exit_code`` (:mod:`bimodal.errors`), else 1."""
    return int(getattr(exc, "exit_code", 1)) if isinstance(exc, BimodalError) else 1


def fail_error(exc: BaseException) -> NoReturn:
    """Exit with an error's one-line message and its status (:func:`exit_code`)."""
    fail(str(exc), exit_code(exc))


_clean = plain_json  # the package's one JSON cleaner (util/outputs.py)


def refuse_owned(set_: list[str] | None, owned: tuple[str, ...], command: str,
                 why: str) -> None:
    """Refuse a ``--set`` of a key ``command`` sets itself (``owned``: dotted keys, or
    ``section.*``), in one line saying ``why``: it was silently overwritten."""
    from bimodal.model.params import ConfigError

    for item in set_ or []:
        key = item.partition("=")[0].strip()
        if key in owned or f"{key.partition('.')[0]}.*" in owned:
            raise ConfigError(f"--set {item}: {command} sets {key} itself ({why})")


def _refuse_twice(cfg, set_: list[str], **options: object) -> None:
    """A short option and a ``--set`` of the field it sets are two answers to one question
    (the option used to win silently): refused in one line. ``--force`` sets command.F_Md
    through motor.m_e or command.omega_Md (``command.force_via``): a ``--set`` of the one it
    writes is a conflict, of the other the base it is computed from."""
    from bimodal.model.params import ConfigError

    named = {item.partition("=")[0].strip(): item for item in set_}
    via = "motor.m_e" if cfg.command.force_via == "m_e" else "command.omega_Md"
    keys = {"gravity": ("environment.gravity",), "torque": ("command.T_Md",),
            "force": ("command.F_Md", via), "duration": ("sim.duration",), "dt": ("sim.dt",),
            "motor": ("motor.model",)}
    for name, value in options.items():
        if value is None:
            continue
        for key in keys[name]:
            if key in named:
                raise ConfigError(f"--{name} {value} and --set {named[key]} both set {key}:"
                                  " give one of them")


def config_from_options(preset: str | None, config: Path | None, set_: list[str] | None, *,
                        gravity: str | None = None, torque: float | None = None,
                        force: float | None = None, duration: float | None = None,
                        dt: float | None = None, motor: str | None = None):
    """The configuration the shared options describe: preset, then file, then ``--set``,
    then the short options (gravity in G or a body name, T_Md, F_Md the preset's way, ...)."""
    from bimodal.model.config_io import build_config
    from bimodal.model.gravity import parse_gravity

    cfg = build_config(preset, config, set_ or [])
    _refuse_twice(cfg, set_ or [], gravity=gravity, torque=torque, force=force,
                  duration=duration, dt=dt, motor=motor)
    if gravity is not None:
        cfg = cfg.replace(**{"environment.gravity": parse_gravity(gravity)})
    if torque is not None:
        cfg = cfg.replace(**{"command.T_Md": torque})
    if force is not None:
        cfg = cfg.with_force(force)
    for key, value in (("sim.duration", duration), ("sim.dt", dt), ("motor.model", motor)):
        if value is not None:
            cfg = cfg.replace(**{key: value})
    if cfg.terrain.kind == "profile" and cfg.terrain.file:
        from bimodal.util.outputs import note_input

        # read when the run starts, after the outputs are checked: an input already
        note_input(cfg.terrain.file, "terrain.file")
    return cfg


def console() -> None:
    """The ``bimodal`` console script and ``python -m bimodal``: :func:`main`, then the
    interpreter's usual exit, without its last collection of object cycles.

    Once numba has loaded the core a process holds about 130,000 objects, and the
    shutdown's garbage collections over them were a quarter of a short command
    (``simulate --json``: 1.43 -> 1.10 s, issue 21). :func:`gc.freeze` takes them out of
    the collector: every thread is still joined, every atexit handler run and every object
    freed by its reference count (a file closed, a stream flushed); only cycles are left to
    the process's end. For a process that ends with the command: a program that runs the
    command line in its own process calls :func:`main`.
    """
    import gc

    try:
        main()
    finally:
        gc.freeze()


def main() -> None:
    """Entry point of the ``bimodal`` console script.

    Commands report bad input themselves (status 2). What still escapes them ends
    here as one line, never a traceback: bad input (2), a failed write (1), Ctrl-C
    (130), or an internal error (1; ``BIMODAL_DEBUG=1`` shows the traceback).
    """
    try:
        from bimodal.util import stopping

        # Ctrl-C, SIGTERM and SIGHUP stop the command once (a second one while the first is
        # handled, e.g. the partial run being saved, is only noted)
        stopping.install()
        import click

        try:
            app()
        except SystemExit as exc:
            # click turns Ctrl-C outside our handlers into "Aborted!" and status 1; the
            # shell convention (and the rest of this CLI) is 130
            if exc.code == 1 and isinstance(exc.__context__, click.Abort):
                typer.echo("interrupted", err=True)
                sys.exit(130)
            # typer turns a KeyboardInterrupt no command handled into a silent status 130
            stop = exc.__context__
            if exc.code == 130 and isinstance(getattr(stop, "__cause__", None),
                                              KeyboardInterrupt):
                typer.echo("interrupted", err=True)
            raise
    except BimodalError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(exit_code(exc))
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
    finally:
        # done: a stop signal during the interpreter's shutdown (the second of two Ctrl-C)
        # would otherwise kill it with SIGINT's default action and change the status
        if "bimodal.util.stopping" in sys.modules:
            sys.modules["bimodal.util.stopping"].quiet()
        # every KeyboardInterrupt was handled by now: one that passed through exec'd code
        # must not end 'python -m bimodal' by SIGINT (-2) in place of its status
        from bimodal.util.startup import forget_keyboard_interrupt

        forget_keyboard_interrupt()
