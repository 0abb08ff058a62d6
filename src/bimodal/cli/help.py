"""Help pages without type placeholders on flags.

Typer (0.2x with rich) prints a type for every option, so a flag reads ``--json <bool>``
and even ``--help <bool>``, as if it took a value. A flag takes none: its type column is
left empty. Imported by :mod:`bimodal.cli.app` only (the command line), never by the library.
"""

from __future__ import annotations

try:
    from typer.core import TyperOption
except ImportError:  # pragma: no cover - another Typer layout: nothing to tidy
    TyperOption = None

if TyperOption is not None and hasattr(TyperOption, "display_type_rich"):
    _display_type_rich = TyperOption.display_type_rich

    def _no_type_on_flags(self, ctx):
        if getattr(self, "is_flag", False) and not getattr(self, "count", False):
            return None
        return _display_type_rich(self, ctx)

    TyperOption.display_type_rich = _no_type_on_flags
