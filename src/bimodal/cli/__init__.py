"""Command-line interface: a thin shell over the API, one small module per command group.

Layer 9 (top). :mod:`.app` holds the Typer app, the shared options and the one mapping of
errors to exit statuses; each command module registers its commands on import, here, once.
"""

try:
    from . import (  # noqa: F401  (imported to register their commands)
        config,
        design,
        examples,
        experiment,
        help,
        plan,
        plot,
        run,
        sweep,
        view,
    )
    from .app import app, exit_code, fail, fail_error, main
except KeyboardInterrupt:  # Ctrl-C while the command line starts: no traceback
    from bimodal.util.startup import interrupted

    interrupted()

__all__ = ["app", "exit_code", "fail", "fail_error", "main"]
