"""``python -m bimodal``: the command line."""

from .cli import main

main()
