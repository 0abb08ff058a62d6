"""Sweep axes: parse ``name=values`` specifications and apply a cell's values to a config.

An axis is a configuration field named by its dotted key (``elastic.phi0``) or by
one of the short names of :data:`SHORT_NAMES`; its values are a list and/or
inclusive ranges ``start:stop:step``. The dimension of the result is named by
the short name when the key has one (``command.T_Md`` -> ``torque``), otherwise
by the dotted key, so ``--grid torque=...`` and ``--grid command.T_Md=...`` give
the same map.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import numbers
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from bimodal.model.params import SECTIONS, Config, ConfigError
from bimodal.model.vocabulary import AXIS_SHORT_NAMES

SHORT_NAMES = AXIS_SHORT_NAMES
"""Short axis names (:data:`~bimodal.model.vocabulary.AXIS_SHORT_NAMES`)."""

_KEY_TO_SHORT = {v: k for k, v in SHORT_NAMES.items()}

RANGE_DIGITS = 12
"""Range values ``start + i * step`` are rounded to this many significant digits, so
``0:0.03:0.0015`` gives 0.0045 and 0.03, not 0.0045000000000000005."""

MAX_CELLS = 10_000_000
"""A grid with more cells than this is refused (almost surely a typo in a step)."""


@dataclass(frozen=True)
class Axis:
    """One sweep dimension.

    Attributes
    ----------
    name : str
        Dimension name in the result (short name or dotted key).
    key : str
        Dotted config key, e.g. ``command.T_Md``.
    values : tuple
        The values, in the order given (numbers in the config's units, or strings).
    """

    name: str
    key: str
    values: tuple[Any, ...]
    labels: tuple[str, ...] = dataclasses.field(default=(), compare=False)
    """How each value was named when a name was given (gravity ``ryugu``); empty otherwise.
    Left out of :meth:`to_json`, so it does not change a sweep's fingerprint."""

    @property
    def size(self) -> int:
        return len(self.values)

    @property
    def units(self) -> str:
        """Units of the config field (``N`` for force)."""
        return field_meta(self.key).get("unit", "-")

    @property
    def long_name(self) -> str:
        if self.key == "command.F_Md":
            return "effective centrifugal force F_Md (set through command.force_via)"
        return field_meta(self.key).get("doc", self.key)

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "key": self.key, "values": list(self.values)}


def field_meta(key: str) -> dict[str, Any]:
    """Metadata of the config field ``key`` (kind, unit, doc); ``{}`` when it has none."""
    if key == "command.F_Md":
        return {"kind": "float", "unit": "N", "doc": "effective centrifugal force F_Md"}
    section, _, name = key.partition(".")
    sub = getattr(Config(), section)
    for f in dataclasses.fields(sub):
        if f.name == name:
            return dict(f.metadata)
    return {}


def canonical_key(name: str) -> str:
    """Dotted config key of an axis name; raises :class:`ConfigError` for unknown keys."""
    name = name.strip()
    key = SHORT_NAMES.get(name, name)
    if key == "command.F_Md":
        return key
    section, _, field_name = key.partition(".")
    if section not in SECTIONS or not field_name:
        raise ConfigError(f"grid axis {name!r} is not known: use {', '.join(SHORT_NAMES)} or a"
                          f" dotted config key (sections: {', '.join(SECTIONS)})")
    names = {f.name for f in dataclasses.fields(getattr(Config(), section))}
    if field_name not in names:
        raise ConfigError(f"grid axis {name!r} is not known: {section} has"
                          f" {', '.join(sorted(names))}")
    if key == "sim.duration":
        raise ConfigError("grid axis 'sim.duration' is not supported: the sweep sets each"
                          " cell's duration (see --duration, --cap, docs/sweeps.md)")
    if field_name == "roots":
        raise ConfigError("grid axis 'elastic.roots' is not supported: an axis must be a scalar"
                          " field")
    return key


def axis_name(key: str) -> str:
    """Dimension name for a dotted key: its short name if it has one."""
    return _KEY_TO_SHORT.get(key, key)


def _clean_number(v: float) -> float:
    return float(f"{v:.{RANGE_DIGITS}g}")


def parse_range(text: str) -> list[float]:
    """Inclusive range ``start:stop:step`` (step > 0 up, < 0 down); ``stop`` is included
    when it lies on the grid to within 1e-9 of a step."""
    parts = text.split(":")
    if len(parts) != 3:
        raise ConfigError(f"range {text!r} must look like start:stop:step")
    try:
        start, stop, step = (float(p) for p in parts)
    except ValueError:
        raise ConfigError(f"range {text!r}: start, stop and step must be numbers") from None
    if not all(math.isfinite(v) for v in (start, stop, step)):
        raise ConfigError(f"range {text!r}: start, stop and step must be finite")
    if start == stop:
        return [_clean_number(start)]
    if step == 0 or (stop - start) / step < 0:
        raise ConfigError(f"range {text!r}: the step must be non-zero and go from start"
                          " towards stop")
    count = (stop - start) / step + 1e-9
    if not count < MAX_CELLS:  # also catches inf (1e300 / 1e-300)
        raise ConfigError(f"range {text!r} has {count:.3g} values: too many (at most"
                          f" {MAX_CELLS}); check the step")
    n = math.floor(count) + 1
    # start + i*step, not a running sum, so errors do not accumulate along the axis
    return [_clean_number(start + i * step) for i in range(n)]


def parse_values(text: str, key: str) -> list[Any]:
    """Values of one axis from text: comma-separated items, each a value or a range.

    Numbers and strings are read as TOML literals (:func:`~bimodal.model.config_io.parse_value`);
    for gravity a small body's name (``ryugu``) is accepted too.
    """
    from bimodal.model.config_io import parse_value
    from bimodal.model.gravity import parse_gravity

    values: list[Any] = []
    for raw in text.split(","):
        item = raw.strip()
        if not item:
            raise ConfigError(f"grid values {text!r}: empty item")
        if ":" in item:
            values.extend(parse_range(item))
        elif key == "environment.gravity":
            values.append(parse_gravity(item))
        else:
            values.append(parse_value(item))
    return values


def _coerce(key: str, value: Any) -> Any:
    """Match a value to the field's kind: numbers stay numbers, integral floats become
    ints for integer fields; anything unusable raises :class:`ConfigError`."""
    meta = field_meta(key)
    kind = meta.get("kind")
    if isinstance(value, bool):
        raise ConfigError(f"grid axis {key}: value {value!r} is not allowed")
    if kind == "float_or" and value in (meta["keyword"], -1):
        return meta["keyword"]  # "auto" / "none" (-1 as in older configs)
    if kind in ("float", "float_or"):
        if (not isinstance(value, numbers.Real) or abs(value) > 1e300
                or not math.isfinite(value)):
            raise ConfigError(f"grid axis {key}: value {str(value)[:40]!r} is not a finite number"
                              f" ({meta.get('unit', '-')})")
        return float(value)
    if kind == "int":
        if isinstance(value, float) and value.is_integer():
            return int(value)
        if not isinstance(value, int):
            raise ConfigError(f"grid axis {key}: value {value!r} is not an integer")
        return value
    if kind == "choice":
        if not isinstance(value, str):
            raise ConfigError(f"grid axis {key}: value {value!r} is not a string")
        return value
    raise ConfigError(f"grid axis {key}: value {value!r} is not a scalar")


def make_axis(name: str, values: str | Sequence[Any]) -> Axis:
    """An :class:`Axis` from a name and its values (text as on the command line, or a
    sequence). Values must be distinct."""
    if not isinstance(name, str):
        raise TypeError(f"a grid axis name must be text (force, torque, gravity or a dotted"
                        f" config key), not {type(name).__name__}: {name!r}")
    if not isinstance(values, str) and (isinstance(values, Mapping | set | frozenset | bytes)
                                        or not (isinstance(values, Sequence)
                                                or hasattr(values, "__array__"))):
        raise TypeError(f"grid axis {name!r}: the values must be text such as '0:10:0.5' or a"
                        f" sequence such as [0.5, 1.0], not {type(values).__name__}")
    key = canonical_key(name)
    items = ([v.strip() for v in values.split(",")] if isinstance(values, str)
             else list(values))
    try:
        vals = parse_values(values, key) if isinstance(values, str) else list(values)
    except ConfigError as exc:
        # the axis is named, whatever part of its text is wrong
        raise ConfigError(f"grid axis {name!r}: {exc}") from None
    if not vals:
        raise ConfigError(f"grid axis {name!r} has no values")
    labels: tuple[str, ...] = ()
    if key == "environment.gravity":
        from bimodal.model.gravity import parse_gravity

        # body names become numbers in G; the names are kept as labels for plots
        named = {parse_gravity(v): str(v).strip().lower() for v in items
                 if isinstance(v, str) and ":" not in v and _is_name(v)}
        vals = [parse_gravity(v) if isinstance(v, str) else v for v in vals]
        if named:
            labels = tuple(named.get(v, f"{v:g}") for v in vals)
    vals = [_coerce(key, v) for v in vals]
    if len(set(vals)) != len(vals):
        dup = sorted({repr(v) for v in vals if vals.count(v) > 1})
        raise ConfigError(f"grid axis {name!r} repeats values: {', '.join(dup)}")
    return Axis(axis_name(key), key, tuple(vals), labels)


def _is_name(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return True
    return False


def parse_grid_option(text: str) -> tuple[str, str]:
    """Split one ``--grid NAME=VALUES`` option."""
    name, sep, values = text.partition("=")
    if not sep or not name.strip() or not values.strip():
        raise ConfigError(f"--grid {text!r} must look like NAME=start:stop:step or"
                          " NAME=v1,v2,...")
    return name.strip(), values.strip()


@dataclass(frozen=True)
class Grid:
    """The Cartesian product of the axes, cells numbered in C order (last axis fastest)."""

    axes: tuple[Axis, ...]

    @classmethod
    def from_mapping(cls, grid: Mapping[str, str | Sequence[Any]] | Grid) -> Grid:
        """Build from ``{axis name: values}`` (values a sequence or grid text)."""
        if isinstance(grid, Grid):
            return grid
        if not isinstance(grid, Mapping):
            raise TypeError(f"the grid must be a mapping of axis name to values, such as"
                            f" {{'force': '0:10:0.5', 'torque': [0.003, 0.006]}}, not"
                            f" {type(grid).__name__}")
        if not grid:
            raise ConfigError("the grid has no axes")
        axes = tuple(make_axis(n, v) for n, v in grid.items())
        keys = [a.key for a in axes]
        if len(set(keys)) != len(keys):
            raise ConfigError(f"the grid names the same config key twice: {', '.join(keys)}")
        g = cls(axes)
        if g.n_cells > MAX_CELLS:
            raise ConfigError(f"the grid has {g.n_cells} cells: more than {MAX_CELLS}")
        return g

    @classmethod
    def from_options(cls, options: Sequence[str]) -> Grid:
        """Build from ``--grid NAME=VALUES`` strings, in order."""
        pairs = [parse_grid_option(o) for o in options]
        names = [canonical_key(n) for n, _ in pairs]
        if len(set(names)) != len(names):
            raise ConfigError("the grid names the same axis twice")
        return cls.from_mapping(dict(pairs))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(a.size for a in self.axes)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.axes)

    @property
    def n_cells(self) -> int:
        return math.prod(self.shape)

    def indices(self) -> Iterator[tuple[int, ...]]:
        """Every cell's index tuple, in C order."""
        return itertools.product(*(range(n) for n in self.shape))

    def flat(self, index: tuple[int, ...]) -> int:
        """C-order flat number of a cell."""
        f = 0
        for i, n in zip(index, self.shape, strict=True):
            f = f * n + i
        return f

    def assignments(self, index: tuple[int, ...]) -> tuple[tuple[str, Any], ...]:
        """``(key, value)`` pairs of a cell, in axis order."""
        return tuple((a.key, a.values[i]) for a, i in zip(self.axes, index, strict=True))

    def to_json(self) -> list[dict[str, Any]]:
        return [a.to_json() for a in self.axes]


TERRAIN_AXIS_KIND: dict[str, str] = {
    "terrain.slope_deg": "slope",
    "terrain.rms": "rough",
    "terrain.correlation_length": "rough",
    "terrain.seed": "rough",
    "terrain.step_height": "step",
    "terrain.step_x": "step",
    "terrain.step_width": "step",
}
"""An axis over one of these keys on flat ground switches ``terrain.kind`` to the kind the
key belongs to (``--grid terrain.slope_deg=0:20:5`` sweeps slopes); a base that already
chose a kind keeps it."""


def apply_assignments(base: Config, assignments: Sequence[tuple[str, Any]]) -> Config:
    """The config of one cell: ``base`` with each value set, the force last.

    The force goes last because :meth:`~bimodal.model.params.Config.with_force` reads the
    eccentric mass or motor speed, which another axis may change. The other values are set
    in one :meth:`~bimodal.model.params.Config.replace` (one validation of the result, not
    one per axis: a map builds each cell's config several times).
    """
    changes: dict[str, Any] = {}
    kind = base.terrain.kind
    force = None
    for key, value in assignments:
        if key == "command.F_Md":
            force = value
            continue
        if key == "terrain.kind":
            kind = value
        elif key in TERRAIN_AXIS_KIND and kind == "flat":
            kind = changes["terrain.kind"] = TERRAIN_AXIS_KIND[key]
        changes[key] = value
    cfg = base.replace(**changes) if changes else base
    return cfg.with_force(force) if force is not None else cfg


CHECK_ALL_CELLS = 20000
"""Up to this many cells every cell's config is built before any runs (cross-field checks
of a combination); beyond it each axis value is checked on its own."""


def check_cells(base: Config, grid: Grid) -> dict[int, Config]:
    """Refuse a grid whose value makes a config the schema rejects, before any cell runs.

    A value out of its field's bounds (``--grid body.M=-1,1``) or not one of its choices
    (``motor.model=ideal,PID``) used to run and write error cells into the map. Each axis
    value is applied alone first (the message names the axis and the value); then, for grids
    up to :data:`CHECK_ALL_CELLS` cells, every combination (cross-field checks, such as a
    brake time before the start).

    Returns the configs it built, by cell number (empty when it checked axis values only),
    so the caller need not build them again.
    """
    for axis in grid.axes:
        for value in axis.values:
            try:
                apply_assignments(base, [(axis.key, value)])
            except ConfigError as exc:
                raise ConfigError(f"grid axis {axis.name}: the value {value!r} is refused:"
                                  f" {exc}") from None
    built: dict[int, Config] = {}
    if len(grid.axes) < 2 or grid.n_cells > CHECK_ALL_CELLS:
        return built
    for idx in grid.indices():
        pairs = grid.assignments(idx)
        try:
            built[grid.flat(idx)] = apply_assignments(base, pairs)
        except ConfigError as exc:
            cell = ", ".join(f"{k} = {v!r}" for k, v in pairs)
            raise ConfigError(f"grid cell ({cell}) is refused: {exc}") from None
    return built

