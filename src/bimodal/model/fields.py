"""How a model parameter is declared and checked (the schema under :mod:`.params`).

A parameter is a dataclass field whose metadata says its kind (a number in a range, an
integer, a number or a keyword, a choice, a path) and its unit; :class:`_Validated` checks
every field against it when a section is made, so a bad value raises :class:`ConfigError`
naming the field, the value and the allowed range before any compiled code runs.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import field
from typing import Any

from bimodal.errors import ConfigError
from bimodal.model.gravity import SMALL_BODIES, parse_gravity

INF = math.inf


def _num(default: float, lo: float = -INF, hi: float = INF, *, lo_open: bool = False,
         hi_open: bool = False, unit: str = "-", doc: str = "") -> Any:
    return field(default=default, metadata={
        "kind": "float", "lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open,
        "unit": unit, "doc": doc})


def _int(default: int, lo: int, hi: int, *, doc: str = "") -> Any:
    return field(default=default, metadata={"kind": "int", "lo": lo, "hi": hi, "doc": doc})


def _num_or(keyword: str, lo: float = -INF, hi: float = INF, *, unit: str = "-",
            doc: str = "") -> Any:
    """A number, or the word ``keyword`` (its default): TOML has no null, and -1 was
    easy to misread. -1 is still accepted and read as ``keyword`` (older files)."""
    return field(default=keyword, metadata={
        "kind": "float_or", "keyword": keyword, "lo": lo, "hi": hi, "lo_open": False,
        "hi_open": False, "unit": unit, "doc": doc})


def _choice(default: str, choices: tuple[str, ...], *, doc: str = "") -> Any:
    return field(default=default, metadata={"kind": "choice", "choices": choices, "doc": doc})


def _text(default: str, *, doc: str = "") -> Any:
    return field(default=default, metadata={"kind": "str", "doc": doc})


def _range_text(m: dict) -> str:
    lo, hi = m["lo"], m["hi"]
    left = f"{'>' if m['lo_open'] else '>='} {lo:g}" if lo != -INF else ""
    right = f"{'<' if m['hi_open'] else '<='} {hi:g}" if hi != INF else ""
    if left and right:
        return f"must be {left} and {right}"
    return f"must be {left or right}" if (left or right) else "must be finite"


def _short(value: Any) -> str:
    """repr of a value, a huge integer abbreviated (the message stays one short line)."""
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:12]}...{text[-6:]} ({len(text)} characters)"


class _Validated:
    """Mixin: check each field against the metadata declared with it."""

    _section = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            m = f.metadata
            if not m:
                continue
            name = f"{self._section}.{f.name}"
            value = getattr(self, f.name)
            kind = m["kind"]
            if kind == "float_or":
                kw = m["keyword"]
                if value == kw or (not isinstance(value, bool) and value == -1):
                    object.__setattr__(self, f.name, kw)
                    continue
                if isinstance(value, bool) or not isinstance(value, numbers.Real):
                    raise ConfigError(f"{name} = {value!r} has the wrong type: expected a number"
                                      f" ({m['unit']}) or {kw!r}")
                kind = "float"
            if kind == "float" and m.get("bodies") and isinstance(value, str):
                try:  # a body's name, as on the command line
                    value = parse_gravity(value)
                except ConfigError:
                    raise ConfigError(f"{name} = {value!r} is not a number in G nor a known"
                                      f" body: choose one of {', '.join(SMALL_BODIES)}") from None
            if kind == "float":
                if isinstance(value, bool) or not isinstance(value, numbers.Real):
                    raise ConfigError(f"{name} = {value!r} has the wrong type: expected a number"
                                      f" ({m['unit']})")
                try:
                    value = float(value)
                except OverflowError:  # a 400-digit integer: no float holds it
                    raise ConfigError(f"{name} = {_short(value)} is out of range:"
                                      f" {_range_text(m)} ({m['unit']})") from None
                object.__setattr__(self, f.name, value)
                lo, hi = m["lo"], m["hi"]
                bad = (not math.isfinite(value)
                       or (value <= lo if m["lo_open"] else value < lo)
                       or (value >= hi if m["hi_open"] else value > hi))
                if bad:
                    raise ConfigError(f"{name} = {value!r} is out of range: {_range_text(m)}"
                                      f" ({m['unit']})")
            elif kind == "int":
                if isinstance(value, bool) or not isinstance(value, int):
                    raise ConfigError(f"{name} = {value!r} has the wrong type: expected an integer")
                if not m["lo"] <= value <= m["hi"]:
                    raise ConfigError(f"{name} = {_short(value)} is out of range: must be between"
                                      f" {m['lo']} and {m['hi']}")
            elif kind == "str" and not isinstance(value, str):
                raise ConfigError(f"{name} = {_short(value)} has the wrong type: expected a"
                                  " string (a file path)")
            elif kind == "choice" and value not in m["choices"]:
                raise ConfigError(f"{name} = {value!r} is not allowed: choose one of"
                                  f" {', '.join(m['choices'])}")
