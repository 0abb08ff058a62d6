"""``python -m bimodal``: the command line."""

from bimodal.cli import console

console()
