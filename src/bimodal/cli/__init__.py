"""Command-line interface: a thin shell over the API, one small module per command group.

Layer 9 (top). :mod:`.app` holds the Typer app, the shared options and the one mapping of
errors to exit statuses; each command module registers its commands on import, here, once.
"""

try:
    # imported to register their commands, in the order of the help page's panels
    from . import run, sweep  # noqa: F401, I001  (run the model)
    from . import plot, view  # noqa: F401  (look at results)
    from . import examples, experiment  # noqa: F401  (the lab)
    from . import design, plan  # noqa: F401  (beyond the paper)
    from . import config, help  # noqa: F401  (configuration)
    from .app import app, console, exit_code, fail, fail_error, main
except KeyboardInterrupt:  # Ctrl-C while the command line starts: no traceback
    from bimodal.util.startup import interrupted

    interrupted()

__all__ = ["app", "console", "exit_code", "fail", "fail_error", "main"]
